#!/usr/bin/env bash
# Build the local base image (handover-base:bookworm) from Debian's packages,
# with no container registry: debootstrap a minimal Debian bookworm root file
# system and `docker import` it. Idempotent: does nothing when the image exists
# (FORCE=1 rebuilds it).
#
# The Debian mirror is read from this host's apt configuration
# (/etc/apt/sources.list and /etc/apt/sources.list.d/*), never hard-coded;
# MIRROR=URL overrides it.
#
# The image carries python3 and python3-venv (the Python that the wheelhouse
# from docker/wheelhouse.sh is built for) and ca-certificates, so building the
# project's image needs no network inside a container.
set -euo pipefail

IMAGE="${BASE_IMAGE:-handover-base:bookworm}"
SUITE="${SUITE:-bookworm}"
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOTFS="${ROOTFS:-$HERE/rootfs}"
INCLUDE="${INCLUDE:-python3,python3-venv,ca-certificates}"

log() { printf 'build-base: %s\n' "$*" >&2; }

if [ "${FORCE:-0}" != 1 ] && docker image inspect "$IMAGE" >/dev/null 2>&1; then
  log "$IMAGE already exists; skipping (FORCE=1 rebuilds)"
  exit 0
fi

if [ "$(id -u)" != 0 ]; then
  log "debootstrap needs root; run as root (or with sudo)"
  exit 1
fi

# The first 'deb' source serving $SUITE itself (not -updates/-security), in either
# the one-line format or the deb822 (.sources) format. Prints "URI [KEYRING]".
host_mirror() {
  local f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
    [ -f "$f" ] || continue
    awk -v suite="$SUITE" '
      /^[[:space:]]*#/ { next }
      $1 == "deb" {
        i = 2; keyring = ""
        if ($i ~ /^\[/) {                    # [ signed-by=... arch=... ]
          while (i <= NF) {
            if ($i ~ /signed-by=/) { k = $i; sub(/.*signed-by=/, "", k); sub(/\].*/, "", k); keyring = k }
            if ($i ~ /\]$/) { i++; break }
            i++
          }
        }
        if ($(i + 1) == suite) { print $i, keyring; exit }
      }' "$f"
  done
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    awk -v suite="$SUITE" '
      function flush() {
        if (types ~ /(^| )deb( |$)/ && enabled != "no") {
          n = split(suites, s, " ")
          for (j = 1; j <= n; j++) if (s[j] == suite) { split(uris, u, " "); print u[1], keyring; found = 1; exit }
        }
        types = uris = suites = keyring = ""; enabled = "yes"
      }
      BEGIN { enabled = "yes" }
      /^[[:space:]]*#/ { next }
      /^[[:space:]]*$/ { flush(); next }
      {
        key = tolower($1); sub(/:$/, "", key); $1 = ""; sub(/^ +/, "")
        if (key == "types") types = $0
        else if (key == "uris") uris = $0
        else if (key == "suites") suites = $0
        else if (key == "signed-by") keyring = $0
        else if (key == "enabled") enabled = tolower($0)
      }
      END { if (!found) flush() }' "$f"
  done
}

if [ -n "${MIRROR:-}" ]; then
  KEYRING="${KEYRING:-}"
else
  read -r MIRROR KEYRING < <(host_mirror | head -n 1) || true
fi
if [ -z "${MIRROR:-}" ]; then
  log "no apt source for '$SUITE' found in /etc/apt/sources.list{,.d/*}; set MIRROR=URL"
  exit 1
fi

if ! command -v debootstrap >/dev/null; then
  log "installing debootstrap"
  apt-get install -y -qq debootstrap >/dev/null || { apt-get update -qq && apt-get install -y -qq debootstrap >/dev/null; }
fi

keyring_args=()
if [ -n "${KEYRING:-}" ] && [ -f "$KEYRING" ]; then
  keyring_args=(--keyring="$KEYRING")
fi

log "debootstrap $SUITE (minbase + $INCLUDE) into $ROOTFS from the host's apt mirror"
start=$(date +%s)
rm -rf "$ROOTFS"
mkdir -p "$ROOTFS"
trap 'rm -rf "$ROOTFS"' EXIT
debootstrap --variant=minbase --include="$INCLUDE" "${keyring_args[@]}" \
  "$SUITE" "$ROOTFS" "$MIRROR" >"$HERE/.debootstrap.log" 2>&1 || {
  log "debootstrap failed; last lines of $HERE/.debootstrap.log:"
  tail -n 20 "$HERE/.debootstrap.log" >&2
  exit 1
}

# Slim it down: package caches, docs, man pages, locales other than C.
chroot "$ROOTFS" apt-get clean
rm -rf "$ROOTFS"/var/lib/apt/lists/* "$ROOTFS"/var/cache/apt/*.bin \
       "$ROOTFS"/usr/share/doc/* "$ROOTFS"/usr/share/man/* "$ROOTFS"/usr/share/info/* \
       "$ROOTFS"/var/log/*.log "$ROOTFS"/tmp/* "$ROOTFS"/root/.cache
find "$ROOTFS"/usr/share/locale -mindepth 1 -maxdepth 1 ! -name 'locale.alias' -exec rm -rf {} + 2>/dev/null || true

log "docker import -> $IMAGE"
tar --numeric-owner -C "$ROOTFS" -c . | docker import \
  --change 'ENV LANG=C.UTF-8' \
  --change 'CMD ["/bin/bash"]' \
  - "$IMAGE" >/dev/null
rm -f "$HERE/.debootstrap.log"
log "built $IMAGE in $(( $(date +%s) - start )) s"
