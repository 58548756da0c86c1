# The whole handover cell from one locally built image (no container registry):
#   make image          # once: base image, wheelhouse, `docker compose build`
#   docker compose up   # or docker-compose up
# router + sim + mocap + hsmm + grip + ik + recorder + viewer; handovers repeat until stopped.
# The bus is secured: each service logs in with its own identity (compose secrets from
# ./secrets, made by `make secrets`, which `make image` runs) and the router's access
# control lets it publish only its own keys (docs/security.md). External tools connect
# with `--connect tcp/127.0.0.1:7447 --credentials secrets/observer.cred`. See docs/docker.md.
#
# Environment (shell or a .env file next to this one):
#   HANDOVER_CELL  cell name (default cell0): keys are handover/<cell>/...
#   HANDOVER_PORT  host port of the router, on 127.0.0.1 only (default 7447)
#   HANDOVER_RUNS  host folder the recorder writes <cell>.mcap into (default ./runs)
#   HANDOVER_VIEWER_PORT host port of the live 3-D view, on 127.0.0.1 only (default 8080)
#   HANDOVER_IMAGE image name (default handover:latest)
#   HANDOVER_SECRETS host folder of the credentials (default ./secrets)

# Services run in client mode here: each container has its own loopback, so the
# default peer listener (tcp/127.0.0.1:0) could not be reached from the others (docs/topology.md).
x-service: &service
  image: ${HANDOVER_IMAGE:-handover:latest}
  build:                  # every service runs the same image; built once, then cached
    context: .
    dockerfile: Dockerfile
  restart: on-failure     # a crashed or killed service comes back by itself
  init: true
  networks: [cell]
  depends_on:
    router:
      condition: service_healthy
  environment:
    HANDOVER_CELL: ${HANDOVER_CELL:-cell0}

services:
  router:
    <<: *service
    command: ["run", "router", "--listen", "tcp/0.0.0.0:7447", "--users", "/run/secrets/users"]
    secrets: [users]
    depends_on: {}
    ports:
      - "127.0.0.1:${HANDOVER_PORT:-7447}:7447"
    healthcheck:
      # A TCP connect to the router's port: cheap, no zenoh session.
      test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 7447), 1).close()"]
      interval: 2s
      timeout: 2s
      retries: 15
      start_period: 2s

  sim:
    <<: *service
    command: ["run", "sim", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/sim"]
    secrets: [sim]

  mocap:
    <<: *service
    # Synthetic reactive receiver by default. For a live OptiTrack see docs/docker.md.
    command: ["run", "mocap", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/mocap"]
    secrets: [mocap]

  hsmm:
    <<: *service
    command: ["run", "hsmm", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/hsmm"]
    secrets: [hsmm]

  grip:
    <<: *service
    command: ["run", "grip", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/grip"]
    secrets: [grip]

  ik:
    <<: *service
    command: ["run", "ik", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/ik"]
    secrets: [ik]

  recorder:
    <<: *service
    command: ["run", "recorder", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/recorder", "--out", "/app/runs/${HANDOVER_CELL:-cell0}.mcap"]
    secrets: [recorder]
    # Starts as root only to adopt the owner of the mounted folder, then drops to it
    # (docker/entrypoint.sh): recordings belong to whoever owns ./runs on the host.
    user: root
    volumes:
      - "${HANDOVER_RUNS:-./runs}:/app/runs"

  viewer:
    <<: *service
    # The live 3-D view: http://127.0.0.1:${HANDOVER_VIEWER_PORT:-8080} on the host (docs/viewer.md).
    # Its identity may publish only its own stats and liveliness: it watches the cell.
    command: ["run", "viewer", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "bus.zenoh_config=zenoh/service.json5", "--credentials", "/run/secrets/viewer",
              "--host", "0.0.0.0", "--port", "8080"]
    secrets: [viewer]
    ports:
      - "127.0.0.1:${HANDOVER_VIEWER_PORT:-8080}:8080"

networks:
  cell: {}

# One file per identity, mounted only into its own service (at /run/secrets/<name>).
secrets:
  users: {file: "${HANDOVER_SECRETS:-./secrets}/users.txt"}
  sim: {file: "${HANDOVER_SECRETS:-./secrets}/sim.cred"}
  mocap: {file: "${HANDOVER_SECRETS:-./secrets}/mocap.cred"}
  hsmm: {file: "${HANDOVER_SECRETS:-./secrets}/hsmm.cred"}
  grip: {file: "${HANDOVER_SECRETS:-./secrets}/grip.cred"}
  ik: {file: "${HANDOVER_SECRETS:-./secrets}/ik.cred"}
  recorder: {file: "${HANDOVER_SECRETS:-./secrets}/recorder.cred"}
  viewer: {file: "${HANDOVER_SECRETS:-./secrets}/viewer.cred"}
