# The cell on two real Franka arms: the franka driver instead of sim (docs/robot.md).
#   docker compose -f compose.yaml -f compose.franka.yaml up
# sim is moved into a profile nobody enables, so it does not start; franka runs on the
# host's network (libfranka's 1 kHz UDP stream to each control box, no NAT in between)
# and reaches the router through its published port on 127.0.0.1.
#
# Environment (shell or .env), beyond compose.yaml's:
#   FRANKA_LEFT / FRANKA_RIGHT  each arm's FCI address (default: franky-sim's 127.0.0.2 / .3)
#   FRANKA_MODEL                fr3 (default) or panda: kinematics and limits for ik and franka
#   FRANKA_REALTIME             enforce (default: a PREEMPT_RT host) or ignore

services:
  sim:
    profiles: [mujoco-sim]   # off: the arms are real

  ik:
    command: ["run", "ik", "--connect", "tcp/router:7447", "--cell", "${HANDOVER_CELL:-cell0}",
              "--set", "robot.model=${FRANKA_MODEL:-fr3}"]

  franka:
    image: ${HANDOVER_IMAGE:-handover:latest}
    restart: on-failure
    init: true
    network_mode: host
    depends_on:
      router:
        condition: service_healthy
    environment:
      HANDOVER_CELL: ${HANDOVER_CELL:-cell0}
    # libfranka's control thread asks for SCHED_FIFO priority and locked memory
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99
      memlock: -1
    command: ["run", "franka", "--connect", "tcp/127.0.0.1:${HANDOVER_PORT:-7447}",
              "--cell", "${HANDOVER_CELL:-cell0}",
              "--left", "${FRANKA_LEFT:-127.0.0.2}", "--right", "${FRANKA_RIGHT:-127.0.0.3}",
              "--set", "robot.model=${FRANKA_MODEL:-fr3}",
              "--set", "franka.realtime=${FRANKA_REALTIME:-enforce}"]
