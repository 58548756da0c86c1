# The handover cell's one image: every service (router, mocap, hsmm, baseline, grip,
# ik, sim, recorder) and the `handover` command line. Built with no container
# registry and no network inside the build:
#   make image      # = docker/build-base.sh + docker/wheelhouse.sh + compose build
# See docs/docker.md.
ARG BASE_IMAGE=handover-base:bookworm

# --- dependencies: a virtual environment filled from the host-built wheelhouse ---
FROM ${BASE_IMAGE} AS deps
# Debian bookworm's Python 3.11 (docker/build-base.sh puts it into the base image;
# this only reaches for apt when some other base lacks it).
RUN command -v python3 >/dev/null && python3 -c 'import venv, ensurepip' \
    || (apt-get update && apt-get install -y --no-install-recommends python3 python3-venv \
        && rm -rf /var/lib/apt/lists/*)
COPY docker/wheels/ /wheels/
RUN python3 -m venv /opt/venv \
 && /opt/venv/bin/pip install --no-cache-dir --no-index --find-links /wheels /wheels/*.whl
# Slimming (PRUNE=0 keeps everything): the services need only the Panda from
# example-robot-data (shared/robot/assets.py) and no C++ headers or CMake files of
# the cmeel packages (PlaCo, Pinocchio, Boost): about 0.6 GB less.
ARG PRUNE=1
RUN if [ "$PRUNE" = 1 ]; then \
      prefix=/opt/venv/lib/python3.11/site-packages/cmeel.prefix \
      && find "$prefix/share/example-robot-data/robots" -mindepth 1 -maxdepth 1 \
              ! -name panda_description -exec rm -rf {} + \
      && rm -rf "$prefix/include" "$prefix/share/cmake" "$prefix/share/doc" "$prefix/share/man" \
      && test -f "$prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"; \
    fi

# --- the runtime image ---
FROM ${BASE_IMAGE}
RUN command -v python3 >/dev/null \
    || (apt-get update && apt-get install -y --no-install-recommends python3 python3-venv \
        && rm -rf /var/lib/apt/lists/*)
# setpriv (util-linux, in every Debian) lets the entrypoint drop root; see entrypoint.sh.
RUN groupadd --system --gid 10001 handover \
 && useradd --system --uid 10001 --gid handover --home-dir /home/handover --create-home \
        --shell /usr/sbin/nologin handover
COPY --from=deps /opt/venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    MPLBACKEND=Agg \
    HANDOVER_DATA_DIR=/app/runs

WORKDIR /app
# The repository layout is kept (config/ and models/ sit next to shared/, which is
# how the code finds them), so the project is installed editable from /app.
COPY pyproject.toml README.md ./
COPY config/ config/
COPY models/ models/
COPY shared/ shared/
COPY services/ services/
COPY docker/entrypoint.sh /usr/local/bin/handover-entrypoint
RUN pip install --no-cache-dir --no-index --no-deps --no-build-isolation --editable /app >/dev/null \
 && rm -rf /app/build \
 && mkdir -p /app/runs /app/models/robot/generated \
 && chown -R handover:handover /app/runs /app/models/robot/generated \
 && chmod 0755 /usr/local/bin/handover-entrypoint

USER handover
# Generate the bimanual robot model (from the installed example-robot-data) once at
# build time; the folder stays writable for other mounts chosen at run time.
# Matplotlib's font cache is built here too, not by every service at start.
RUN python -c "from shared.robot import bimanual_urdf; print(bimanual_urdf())" \
 && python -c "import matplotlib.font_manager" \
 && handover --help >/dev/null

EXPOSE 7447
ENTRYPOINT ["handover-entrypoint"]
CMD ["--help"]
