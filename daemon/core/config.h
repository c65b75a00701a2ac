// daemon/core/config.h — hrcd.yaml and the cell file, parsed and validated.
//
// The daemon reads two YAML files: the daemon config (where the data lives, the
// socket, durability, limits, plugin directories) and the cell file it names
// (the task model, which plugin answers which action, each plugin's config
// section, the world plugin, the seeds). Every field's default is written where
// it is declared. Errors name file:line:field and say how to fix it.
// The whole config in effect is written as JSON into the run-start record
// (docs/events.md), so replay never reads today's files.
//
// Thread: plain values; parse on any thread, then treat as immutable.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cell/cell.h"
#include "daemon/rpc/server.h"
#include "hrc/status.hpp"

namespace hrc::core {

// "<CMAKE_INSTALL_PREFIX>/lib/hrcd/plugins": the default plugin directory, the same path
// hrc_add_plugin installs to (api/cmake/hrcPlugin.cmake; docs/plugins.md).
std::string DefaultPluginDir();

// One action-routing rule of the cell: an action name, or a prefix ending in
// '.' or '*' ("perception." and "perception.*" both match "perception.track_hands"),
// answered by the plugin with id `plugin`. The longest matching rule wins.
struct Route {
  std::string match;   // exact name, or prefix ending in '.' / '*'
  std::string plugin;  // plugin id (descriptor id), e.g. "sim.script"
};

// `record_frames:` in the cell: camera frames recorded into <data_dir>/frames, a store log
// of its own (docs/log-format.md, "Frame segments"; daemon/frames/recorder.h). Default: off.
//   record_frames: {cameras: [head], every: 2, max_bytes: 2 GiB}
// (`record_frames: true` records every camera with the defaults; `false` or `enabled: false`
// leaves it off.)
struct FrameRecordingConfig {
  bool enabled = false;
  // `cameras`: the camera ids to record. Default: [] = every camera.
  std::vector<std::string> cameras;
  // `every`: record camera frames 1, 1+N, 1+2N, ... of each camera. Default: 1; 1..1000000.
  uint64_t every = 1;
  // `max_bytes`: the run's cap on recorded frame bytes (bytes, or "512 MiB", "2 GiB"); past
  // it recording stops for the run, said once in the log and daemon.status. Default: 1 GiB
  // (about 700 frames of 640x480 RGB-D); 1 MiB..1 PiB.
  uint64_t max_bytes = uint64_t{1} << 30;
};

struct CellConfig {
  std::string file;        // absolute path of the cell file
  std::string name;        // Default: the file's stem
  std::string model_path;  // absolute; required (`model:` relative to the cell file)
  std::string model_text;  // the model file's bytes, read at load time
  std::vector<Route> routes;  // `actions:`; Default: none (every action unrouted)
  // `plugins:` plugin id -> its config section (any YAML, as JSON). Each section
  // gets "cell_dir" (the cell file's directory) added, so a plugin resolves
  // relative paths in it. Default: empty.
  std::map<std::string, nlohmann::json> plugin_config;
  // `worlds:` ids of the hrc.world/1 plugins that own virtual time, in the order the core
  // calls them (deliver, advance, the idle notice: docs/architecture.md "The world
  // protocol"); `world: ID` is the one-world spelling, `worlds: [ID]`. Giving both is an
  // error. Default: none (no world: virtual time follows the wall clock).
  std::vector<std::string> world_plugins;
  // `seeds:` name -> seed, recorded in the run start. Default: {"world": 1}.
  std::map<std::string, uint64_t> seeds;
  // `record_frames:` (above). Default: off.
  FrameRecordingConfig record_frames;
  // `description:` the cell description (cell/cell.h, docs/cell.md: agents, objects, tasks,
  // robots, scene, cameras), loaded once with the cell file. Its canonical JSON is
  // recorded in the run start (config.cell.description, with description_sha256) and
  // served to plugins through hrc.cell/1 (docs/plugins.md). Default: empty (no section).
  hrc::cell::Description description;
  std::string description_json;  // hrc::cell::CanonicalJson(description)
  // description_json, or the canonical JSON of `description` when it was set without it.
  std::string DescriptionJson() const;

  // The plugin id routed for `action`, or nullopt.
  std::optional<std::string> RouteFor(const std::string& action) const;
};

enum class Durability { kAlways, kBatch, kNone };
std::string DurabilityName(Durability d);

struct DaemonConfig {
  std::string file;  // absolute path of hrcd.yaml ("" when built from defaults)
  std::string data_dir = "/var/lib/hrcd";  // `data_dir`. Default: /var/lib/hrcd
  std::string socket_path;                 // `socket.path`. Default: <data_dir>/hrcd.sock
  uint32_t socket_mode = 0660;             // `socket.mode` (octal string or int). Default: 0660
  // The other fields of `socket:` (max_line_bytes, max_depth, max_batch, max_clients,
  // reserved_clients, max_inflight_per_client, max_control_inflight_per_client,
  // max_control_inflight, subscriber_queue, drop_grace_ms, max_range_limit, dedup_entries,
  // threads, line_timeout_ms, idle_timeout_ms), with rpc::ServerOptions' defaults
  // (daemon/rpc/server.h, docs/protocol.md "Limits and configuration"). Its path, mode and
  // allowed_uids are not read from here: socket_path, socket_mode and control_uids are.
  rpc::ServerOptions socket_options;
  // `control_uids`: uids allowed to call control methods. Default: empty, which
  // means only the daemon's own uid (and root).
  std::vector<uint32_t> control_uids;
  Durability durability = Durability::kAlways;  // `durability`: always|batch|none. Default: always
  uint64_t snapshot_every_events = 1000;   // `snapshot.every_events`. Default: 1000 (0 = never)
  uint64_t snapshot_every_seconds = 60;    // `snapshot.every_seconds`. Default: 60 (0 = never)
  uint64_t queue_bound = 4096;             // `queue.bound`: max queued proposals. Default: 4096
  uint64_t propose_deadline_ms = 2000;     // `queue.propose_deadline_ms`. Default: 2000
  // `plugin_dirs`: directories searched for plugin .so files, relative to this
  // file. Default: [DefaultPluginDir()] = ["<install prefix>/lib/hrcd/plugins"]
  // ("/usr/lib/hrcd/plugins" for a /usr install), where hrc_add_plugin installs plugins.
  std::vector<std::string> plugin_dirs = {DefaultPluginDir()};
  uint64_t watchdog_hang_ms = 5000;  // `watchdog.hang_ms`. Default: 5000
  uint32_t watchdog_max_hangs = 3;   // `watchdog.max_hangs`: then stop dispatching. Default: 3
  // `frames.ring_slots`: frame slots per camera ring, 2..64. Default: 4
  uint32_t frames_ring_slots = 4;
  // `frames.queue_depth`: under realtime, untaken frames kept per subscriber before the
  // oldest is dropped, 1..ring_slots. Default: 2
  uint32_t frames_queue_depth = 2;
  std::string log_level = "info";    // `log_level`: trace|debug|info|warn|error. Default: info
  std::string cell_file;             // `cell`: the cell file, relative to this file. Required
  // `realtime`: virtual time follows the wall clock (demonstrations). Default: false
  // (a world plugin's virtual time runs as fast as the cell can go).
  bool realtime = false;
  // `time_scale`: with realtime, virtual seconds per wall second (10 = ten times faster
  // than life; demonstrations and tests that must act while a cell runs). Default: 1
  uint64_t time_scale = 1;

  CellConfig cell;  // parsed from cell_file

  // The whole config in effect, for the run-start record. Canonical (key-sorted).
  nlohmann::json ToJson() const;
};

// Command-line overrides, applied after the file is read.
struct Overrides {
  std::optional<std::string> config_file;  // --config
  std::optional<std::string> data_dir;     // --data-dir
  std::optional<std::string> socket_path;  // --socket
  std::optional<std::string> cell_file;    // --cell
  std::optional<bool> realtime;            // --realtime
  std::optional<uint64_t> time_scale;      // --time-scale
  std::optional<std::string> log_level;    // --log-level
  std::vector<std::string> plugin_dirs;    // --plugin-dir (repeatable): replaces plugin_dirs
};

// Finds the config file: --config, else $HRCD_CONFIG, else /etc/hrcd/hrcd.yaml,
// else ./config/hrcd.yaml. NotFound names every place it looked.
Result<std::string> LocateConfig(const Overrides& o);

// Parses hrcd.yaml text (`file` names it in errors and anchors relative paths).
Result<DaemonConfig> ParseDaemonConfig(const std::string& text, const std::string& file);
// Parses a cell file's text and reads the model file it names.
Result<CellConfig> ParseCellConfig(const std::string& text, const std::string& file);

// LocateConfig + read + parse + overrides + parse the cell. Does not load the model.
Result<DaemonConfig> LoadConfig(const Overrides& o);

// Reads a whole file; NotFound / InvalidArgument name the path.
Result<std::string> ReadFile(const std::string& path);

}  // namespace hrc::core
