# handover configuration. Every entry can be overridden with `--set KEY=VALUE`
# (dotted key, YAML value); `--connect` and `--cell` (or HANDOVER_CONNECT,
# HANDOVER_CELL) override bus.connect and cell. HANDOVER_CONFIG names another file.

cell: cell0

bus:
  connect: [tcp/127.0.0.1:7447]
  zenoh_config: zenoh/service-peer.json5   # relative to this folder; zenoh/service.json5: client mode (docs/topology.md)
  stats_period_s: 1.0                 # handover/<cell>/stats/<service> period
  max_age_s: 1.0                      # older messages are dropped as stale (0 disables)
  inbox_depth: 64                     # newest messages kept per service
  connect_wait_s: 30.0                # services wait this long for the router at start
  credentials: null                   # user:password file for a secured router (docs/security.md)
  zenoh_runtime: one-thread           # Zenoh's threads per process: one-thread, or zenoh-default (six; docs/latency.md)

router:
  listen: tcp/127.0.0.1:7447
  zenoh_config: zenoh/router.json5    # the open router (no users_file)
  users_file: null                    # user:password dictionary: secures the router (--users)
  secured_zenoh_config: zenoh/router-secured.json5   # its login and access control, with users_file
  mesh: []               # other routers to link with, e.g. [tcp/10.0.0.2:7447]: one router per host (docs/topology.md)

control:
  rate_hz: 120.0         # mocap frames, plans, IK commands and sim state per second (OptiTrack's rate)
  catch_up_s: 0.02       # a sim or mocap source held up this long still runs every tick (late_ticks); longer skips (overruns)

robot:                   # the bimanual mount; IK and simulator build the same model from it
  base_height_m: 1.45    # arms hang from a shoulder bar at this height
  base_spacing_m: 0.5    # distance between the two arm bases along y
  base_x_m: 0.0
  left_base_rpy_rad: [3.141592653589793, 0.35, 0.0]  # hung (roll pi), tilted 0.35 rad away from the receiver
  collision: primitive   # primitive (spheres/cylinders) or mesh
  model: panda           # panda or fr3: the arms' joint limits (shared/robot/franka_limits.py)

grip:                    # the grip-width QP (robot world frame, metres)
  left_lower_m: [0.15, -0.35, 0.3]
  left_upper_m: [0.9, 0.8, 1.6]
  right_lower_m: [0.15, -0.8, 0.3]
  right_upper_m: [0.9, 0.35, 1.6]
  step_max_m: 0.03       # largest change of any hand coordinate per cycle
  z_min_m: 0.5           # both hands stay above this height
  max_rotation_rad: 0.2  # largest turn of the grip vector per cycle
  solver: CLARABEL       # or OSQP
  closed_form_fast_path: true
  direct_solve: true     # CLARABEL: solve the compiled problem's canonical data directly (cvxpy's answer, ~10x faster)

ik:                      # PlaCo whole-body IK
  position_weight: 100.0
  orientation_weight: 0.1
  posture_weight: 0.0001
  regularization_weight: 0.001
  hold_orientation_weight: 30.0   # keep the hands' relative orientation while holding
  hold_position_weight: 1000.0    # and their relative position
  hold_level_weight: 10.0         # and each finger axis in its world direction (object level)
  max_tracking_error_rad: 0.15    # command never further than this from the measured q
  self_collisions: true
  self_collision_margin_m: 0.02   # arms never closer than this
  self_collision_trigger_m: 0.08
  velocity_scale: 1.0             # fraction of the URDF velocity limits
  reach_tol_m: 0.001

gripper:                 # when the robot lets go
  closed_m: 0.0
  open_m: 0.08
  confirm_s: 0.3                  # receiver must hold with both hands this long
  require_transfer_phase: true    # and the planner must believe reach is over

hsmm:                    # the learned controller
  model: models/hsmm/default.npz   # relative to the repository root
  max_speed_mps: 1.2
  transfer_coupling_s: 0.15        # transfer state pulls the hands to the receiver's in this time (null: off)
  giver_height_m: null             # stature the robot stands in for: sets the meeting height (null: the model's, 1.82 m)

baseline:                # the paper's comparison controller
  speed_limit_mps: 0.5
  standoff_m: 0.15

planning:                # bounds both planners put on the planned hands (shared/planning/limits.py);
                         # they also brake before grip's workspace boxes at max_accel_mps2
  plan_lead_m: 0.05      # planned hands stay this close to the measured ones (docs/learning.md: why 5 cm)
  max_accel_mps2: 4.0    # largest change of a hand's planned velocity per second (null: none)
  approach_time_s: 0.1   # the object closes on the receiver's hands no faster than gap / this (null: none)
  hand_contact_offset_m: 0.045   # receiver hand's tracked point to its touching surface (sim palm)
  object_clearance_m: 0.08       # a held object's back face stays this far in front of the arms (x = 0)

safety:                  # what the services do when an input goes silent (shared/bus/watchdog.py)
  input_stale_s: 1.0     # mocap/receiver or robot/state silent this long: planners stop, ik holds,
                         # event/input_stale names the input (event/input_resumed when it is back)

sim:                     # the MuJoCo cell (see docs/sim.md for every gain)
  timestep_s: 0.001      # physics and the arms' jerk-limited joint generator at 1 kHz, as on a Franka (docs/sim.md)
  attach_distance_m: 0.01
  drop_height_m: 0.2

episode:                 # how the simulated cell runs handovers
  objects: [clothes, book, stool]   # handed over in turn: the study objects; any of docs/sim.md
  timeout_s: 40.0
  clear_distance_m: 0.2  # success once the receiver holds it this far from the robot's hands

mocap:                   # where the receiver's hands come from
  source: synthetic      # synthetic | replay | natnet
  varied: true           # a new seeded synthetic person every handover
  seed: 0
  receiver_height_m: null   # fix the synthetic receiver's height [m]
  demo: null             # dataset CSV take for source=replay
  clock: null            # sim: a frame per robot/state at its simulated time; wall: by the wall clock; null: sim but for natnet
  natnet:                # live OptiTrack (docs/mocap.md)
    server_address: 127.0.0.1
    local_address: 0.0.0.0
    multicast: true
    stale_after_s: 0.2

franka:                  # the real-arm driver, `handover run franka` (docs/robot.md); robot.model picks the limits
  left_host: 127.0.0.2   # each arm's FCI address (--left / --right); these two are franky-sim's
  right_host: 127.0.0.3
  realtime: ignore       # enforce on a PREEMPT_RT kernel (a real cell), ignore elsewhere
  rate_hz: 120.0         # joint velocity stream per arm
  motion_duration_s: 0.05  # each streamed velocity lapses after this (the robot's own dead-man)
  limiter:
    velocity_scale: 0.5      # fraction of the model's joint velocity limits
    acceleration_scale: 0.5  # and of its acceleration limits
    gain_per_s: 20.0         # position correction toward the reference
    watchdog_s: 0.2          # no command this long: smooth stop and hold (event/franka_stream)
  gripper:
    speed_mps: 0.05
    force_n: 40.0
  reconnect_min_s: 0.2   # a lost arm is retried after this, doubling
  reconnect_max_s: 5.0   # up to this
  arm_tolerance_rad: 0.01  # at the holding posture within this before a handover starts
  receiver_touch_m: 0.06   # a mocap hand this close to the object's box holds it

viewer:                  # the live 3-D web view (handover run viewer, docs/viewer.md)
  host: 127.0.0.1        # this machine only; 0.0.0.0 serves the page to the network
  port: 8080
  update_hz: 25.0        # scene updates per second sent to the browsers
