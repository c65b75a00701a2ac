// daemon/core/rerun.h — replay's re-run of pure plugins through the ABI
// (docs/architecture.md, "Restart and replay"; docs/plugins.md, "Re-runnable actions").
//
// PluginRerunner is the Rerunner of daemon/core/replay.h that `hrcctl replay` uses. At
// each run start it takes the plugins the run recorded as re-runnable (`rerun` of each
// entry of the run start's `plugins`: the actions the instance declared through the
// plugin extension hrc.replay/1), checks each library file's SHA-256 against the recorded
// one, and loads those files through the real plugin host (daemon/host/plugin_host.h) in
// replay mode: no world, no clock — the host's now_vtime is the virtual time of the step
// that issued the request being re-run —, each instance created with its recorded config
// section and served the run's recorded cell description through hrc.cell/1
// (daemon/core/cell_record.h: a plugin that takes its cell from there reads no cell file).
// Rerun() re-sends one recorded request (its recorded id, args and deadline) and waits for
// its one completion; the replay diffs it with the recorded action_result.
//
// A what-if (`--plugin ID=PATH`) loads another build of instance ID's library for every
// run instead; its hash may differ (it is reported, not refused). Without one, a file
// whose hash differs from the recorded one, or that is gone, fails BeginRun naming the
// plugin, the file and both hashes.
//
// Thread: one thread calls BeginRun/PluginFor/Rerun; the host's threads report back
// through a private sink.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/core/replay.h"
#include "daemon/host/plugin_host.h"

namespace hrc::core {

struct PluginRerunOptions {
  // Instance id -> another build of its library (a what-if). Default: none.
  std::map<std::string, std::string> plugin_files;
  // Wall-clock limit for one re-run answer; 0: the run's recorded watchdog.hang_ms.
  int64_t answer_timeout_ms = 0;
};

// A plugin loaded for the current run.
struct RerunPlugin {
  std::string id;                    // instance id, as recorded
  std::string file;                  // the file loaded (the recorded one, or the what-if's)
  std::string sha256;                // of that file
  std::string recorded_sha256;       // what the run start recorded
  bool what_if = false;              // given with --plugin
  std::vector<std::string> actions;  // re-runnable actions, as recorded
};

class PluginRerunner final : public Rerunner {
 public:
  explicit PluginRerunner(PluginRerunOptions options);
  ~PluginRerunner() override;
  PluginRerunner(const PluginRerunner&) = delete;
  PluginRerunner& operator=(const PluginRerunner&) = delete;

  Status BeginRun(const RunStart& run_start, uint64_t seq) override;
  std::optional<std::string> PluginFor(const std::string& action) const override;
  Result<RerunAnswer> Rerun(const std::string& plugin, const RerunRequest& request) override;

  // What BeginRun loaded for the current run (empty: nothing re-runnable).
  const std::vector<RerunPlugin>& plugins() const { return plugins_; }
  // Every (plugin id, file) loaded over the whole replay, one entry per run and plugin.
  const std::vector<RerunPlugin>& loaded() const { return loaded_; }

  class Impl;

 private:
  PluginRerunOptions options_;
  std::unique_ptr<Impl> impl_;
  std::vector<RerunPlugin> plugins_;
  std::vector<RerunPlugin> loaded_;
};

// What instance `p` declares re-runnable through its plugin extension hrc.replay/1, for
// the run start's `rerun`: only actions it offers, each once, in its order; none for a
// world or an instance without the extension (or whose struct is too short). [thread-safe]
std::vector<std::string> DeclaredRerunActions(const host::PluginHost& h, const host::PluginInfo& p);

// The re-runnable actions of one run-start plugin entry ({id, ..., rerun: [...]}); empty
// when it declared none (or the log is older than hrc.replay/1).
std::vector<std::string> RecordedRerunActions(const nlohmann::json& plugin_entry);

}  // namespace hrc::core
