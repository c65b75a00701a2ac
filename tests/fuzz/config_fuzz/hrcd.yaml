# hrcd.yaml — the daemon's own config (docs: daemon/core/config.h lists every
# field with its default). Relative paths are relative to this file.
# This one runs the table cell with the script world from a build in build/;
# tests and scripts/demo-job override data_dir, socket and plugin dirs.
data_dir: ../build/hrcd-data      # Default: /var/lib/hrcd
socket:
  path: ../build/hrcd-data/hrcd.sock   # Default: <data_dir>/hrcd.sock
  mode: "0660"                    # Default: 0660
control_uids: []                  # Default: [] = the daemon's own uid and root
durability: always                # always | batch | none. Default: always
snapshot:
  every_events: 1000              # Default: 1000 (0 = never)
  every_seconds: 60               # Default: 60 (0 = never)
queue:
  bound: 4096                     # Default: 4096
  propose_deadline_ms: 2000       # Default: 2000
plugin_dirs:                      # Default: [/usr/lib/hrcd/plugins]
  - ../build/hrc-plugins          # where in-tree plugins are built (api/CMakeLists.txt)
watchdog:
  hang_ms: 5000                   # Default: 5000
  max_hangs: 3                    # Default: 3
log_level: info                   # Default: info
realtime: false                   # Default: false (virtual time runs ahead)
time_scale: 1                     # with realtime: virtual seconds per wall second. Default: 1
cell: cells/table_script.yaml     # required
