# hrcd.yaml — the daemon's own config (docs: daemon/core/config.h lists every
# field with its default). Relative paths are relative to this file.
# This one runs the table cell with the script world from a build in build/;
# tests and scripts/demo-job override data_dir, socket and plugin dirs.
data_dir: ../build/hrcd-data      # Default: /var/lib/hrcd
socket:                           # docs/protocol.md "Limits and configuration"
  path: ../build/hrcd-data/hrcd.sock   # Default: <data_dir>/hrcd.sock
  mode: "0660"                    # Default: 0660
  max_line_bytes: 1048576         # longest request line. Default: 1048576 (1 MiB)
  max_depth: 64                   # deepest array/object nesting. Default: 64
  max_batch: 64                   # requests in one batch. Default: 64
  max_clients: 256                # connected clients. Default: 256
  reserved_clients: 8             # last slots of max_clients kept for control_uids. Default: 8
  max_inflight_per_client: 64     # lines of one connection being answered. Default: 64
  max_control_inflight_per_client: 8  # its control requests at the core at once. Default: 8
  max_control_inflight: 1024      # all control requests at the core (< queue.bound). Default: 1024
  subscriber_queue: 1024          # unwritten notifications before a drop. Default: 1024
  drop_grace_ms: 2000             # a dropped subscriber's time to read the notice. Default: 2000
  max_range_limit: 1000           # largest events.range limit. Default: 1000
  dedup_entries: 4096             # answered request_ids the server remembers. Default: 4096
  threads: 2                      # socket threads. Default: 2
  line_timeout_ms: 10000          # a line must end this soon after its first byte (0 = off). Default: 10000
  idle_timeout_ms: 300000         # close a connection idle this long (0 = never). Default: 300000
control_uids: []                  # Default: [] = the daemon's own uid and root
durability: always                # always | batch | none. Default: always
snapshot:
  every_events: 1000              # Default: 1000 (0 = never)
  every_seconds: 60               # Default: 60 (0 = never)
queue:
  bound: 4096                     # Default: 4096
  propose_deadline_ms: 2000       # Default: 2000
plugin_dirs:                      # Default: [<install prefix>/lib/hrcd/plugins], where plugins install
  - ../build/hrc-plugins          # where in-tree plugins are built (api/CMakeLists.txt)
watchdog:
  hang_ms: 5000                   # Default: 5000
  max_hangs: 3                    # Default: 3
frames:                           # camera frames (hrc.frames/1, docs/plugins.md "Frames")
  ring_slots: 4                   # frame slots per camera, 2..64. Default: 4
  queue_depth: 2                  # --realtime: untaken frames per subscriber before the oldest drops. Default: 2
log_level: info                   # Default: info
realtime: false                   # Default: false (virtual time runs ahead)
time_scale: 1                     # with realtime: virtual seconds per wall second. Default: 1
cell: cells/table_script.yaml     # required
