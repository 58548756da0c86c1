# handover configuration. Every entry can be overridden with `--set KEY=VALUE`
# (dotted key, YAML value); `--connect` and `--cell` (or HANDOVER_CONNECT,
# HANDOVER_CELL) override bus.connect and cell. HANDOVER_CONFIG names another file.

cell: cell0

bus:
  connect: [tcp/127.0.0.1:7447]
  zenoh_config: zenoh/service.json5   # relative to this folder
  stats_period_s: 1.0                 # handover/<cell>/stats/<service> period
  max_age_s: 1.0                      # older messages are dropped as stale (0 disables)
  inbox_depth: 64                     # newest messages kept per service
  connect_wait_s: 30.0                # services wait this long for the router at start

router:
  listen: tcp/127.0.0.1:7447
  zenoh_config: zenoh/router.json5
