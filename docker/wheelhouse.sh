#!/usr/bin/env bash
# Fill docker/wheels/ (git-ignored) with wheels for the project's runtime
# dependencies, so the image installs them with `pip install --no-index` and no
# container ever talks to a package index.
#
# Runs on the host with the host's Python (it must be the same minor version as
# the image's, 3.11 on Debian bookworm). When the project's virtual environment
# exists (.venv, or VENV=...), its installed versions are used as constraints so
# the image runs exactly what the tests ran; otherwise pyproject.toml's ranges
# are resolved afresh. Re-running reuses what is already in docker/wheels/.
set -euo pipefail

HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/.." && pwd)"
OUT="${WHEELS:-$HERE/wheels}"
VENV="${VENV:-$ROOT/.venv}"
PYTHON="${PYTHON:-}"
if [ -z "$PYTHON" ]; then
  if [ -x "$VENV/bin/python" ]; then PYTHON="$VENV/bin/python"; else PYTHON=python3; fi
fi

log() { printf 'wheelhouse: %s\n' "$*" >&2; }

minor=$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
if [ "$minor" != 3.11 ]; then
  log "warning: host Python is $minor; the image's Debian bookworm Python is 3.11, its wheels may not install"
fi

mkdir -p "$OUT"
constraints=()
if [ -x "$VENV/bin/python" ]; then
  "$VENV/bin/python" -m pip freeze --exclude-editable --all 2>/dev/null \
    | grep -v -E "^(-e |#|handover[-_ =@]|pip==|setuptools==|wheel==)" >"$OUT/constraints.txt" || true
  constraints=(-c "$OUT/constraints.txt")
  log "pinning to the versions installed in $VENV ($(wc -l <"$OUT/constraints.txt") packages)"
fi

# The project's runtime dependencies (its [dev] extra is not needed in the image)
# plus the build backend for the in-image editable install of the project itself.
# native/ (the compiled planner step, on no index) is built here, with the host's cargo,
# so the image build needs no Rust; its wheel is rebuilt every run (its version does not
# change when its code does).
start=$(date +%s)
rm -f "$OUT"/handover_native-*.whl
"$PYTHON" -m pip wheel --quiet --find-links "$OUT" --wheel-dir "$OUT" "${constraints[@]}" \
  "$ROOT" "$ROOT/native" "setuptools>=68" wheel
# The image installs the project from its copied source (editable, so that the
# repository layout - config/, models/ next to shared/ - is kept); drop its wheel.
rm -f "$OUT"/handover-*.whl
log "$(ls "$OUT"/*.whl | wc -l) wheels, $(du -sh "$OUT" | cut -f1) in $OUT ($(( $(date +%s) - start )) s)"
