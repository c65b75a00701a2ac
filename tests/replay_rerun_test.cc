// tests/replay_rerun_test.cc — replay's re-run through the ABI without a daemon
// (daemon/core/rerun.h, daemon/core/replay.h):
//  - FirstJsonDifference: the first differing JSON Pointer path, both values, presence;
//  - PluginRerunner on hand-made run starts naming the what-if plugin
//    (tests/replay/whatif_plugin.cc): it loads the recorded file when the hash matches,
//    re-sends a request and returns the plugin's answer; a differing hash is refused naming
//    both hashes and --plugin; a missing file names the plugin and --plugin; a what-if
//    file may differ; --plugin naming no re-runnable plugin is refused; a recorded route to
//    another plugin, a world, or an entry without `rerun` is not re-run;
//  - Replay() with that rerunner over a hand-built log: "same" for the recorded answer,
//    the first differing path for an altered one, and the fold itself still matches.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "daemon/core/events.h"
#include "daemon/core/replay.h"
#include "daemon/core/rerun.h"
#include "daemon/host/plugin_host.h"
#include "daemon/model/model.h"

namespace hrc::core {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A fresh /tmp/hrc_rerun_<pid>_<test> directory.
fs::path TestDir() {
  const auto dir =
      fs::temp_directory_path() / ("hrc_rerun_" + std::to_string(getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// ---------------------------------------------------------------- FirstJsonDifference

TEST(FirstJsonDifference, EqualValuesHaveNone) {
  const json a = {{"b", {1, 2, {{"c", "x"}}}}, {"a", nullptr}, {"n", 1.5}};
  EXPECT_FALSE(FirstJsonDifference(a, a).has_value());
  EXPECT_FALSE(FirstJsonDifference(json::object(), json::object()).has_value());
}

TEST(FirstJsonDifference, NamesTheFirstDifferingPathInKeyOrderWithBothValues) {
  const json rec = {{"answer", {{"starts", {{{"task", "T1"}}, {{"task", "T2"}}}}}}, {"zeta", 1}};
  json now = rec;
  now["answer"]["starts"][1]["task"] = "T9";
  now["zeta"] = 2;  // later in key order: not the first
  auto d = FirstJsonDifference(rec, now);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/answer/starts/1/task");
  EXPECT_EQ(d->recorded, "T2");
  EXPECT_EQ(d->rerun, "T9");
  EXPECT_TRUE(d->recorded_present && d->rerun_present);
}

TEST(FirstJsonDifference, AKeyOnOneSideOnlyIsAbsentOnTheOther) {
  auto d = FirstJsonDifference(json{{"agent", "robot"}, {"answer", 1}}, json{{"agent", "robot"}});
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/answer");
  EXPECT_TRUE(d->recorded_present);
  EXPECT_FALSE(d->rerun_present);
  EXPECT_EQ(d->recorded, 1);

  d = FirstJsonDifference(json{{"a", 1}}, json{{"a", 1}, {"b", 2}});
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/b");
  EXPECT_FALSE(d->recorded_present);
  EXPECT_EQ(d->rerun, 2);
}

TEST(FirstJsonDifference, ArraysByIndexThenLength) {
  auto d = FirstJsonDifference(json{{"x", {1, 2}}}, json{{"x", {1, 2, 3}}});
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/x/2");
  EXPECT_FALSE(d->recorded_present);
  EXPECT_EQ(d->rerun, 3);
}

TEST(FirstJsonDifference, TypeAndNumberKindDifferAndKeysAreEscaped) {
  // 1 and 1.0 encode differently in the log's canonical form: a difference.
  auto d = FirstJsonDifference(json{{"a/b~c", 1}}, json{{"a/b~c", 1.0}});
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/a~1b~0c");
  d = FirstJsonDifference(json{{"v", {1}}}, json{{"v", {{"0", 1}}}});
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "/v");  // an array against an object: the whole value
  d = FirstJsonDifference(json(3), json("3"));
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->path, "");
}

// ---------------------------------------------------------------- PluginRerunner

class RerunnerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TestDir();
    so_ = dir_ / "whatif.so";
    fs::copy_file(HRC_WHATIF_SO, so_);
    fs::permissions(so_, fs::perms(0755));
    auto sha = host::FileSha256(so_);
    ASSERT_TRUE(sha.ok()) << sha.status().ToString();
    sha_ = *sha;
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // A run start naming the what-if file as hrc.allocation.hfsm, with `rerun` and `routes`.
  RunStart Start(const std::string& sha,
                 const json& rerun = {"allocation.allocate", "allocation.energy"},
                 const json& routes = json::array(), const std::string& kind = "hrc.allocation/1") {
    RunStart rs;
    rs.config = {
        {"cell", {{"actions", routes}, {"plugins", {{"hrc.allocation.hfsm", json::object()}}}}},
        {"watchdog", {{"hang_ms", 5000}}}};
    json entry = {{"id", "hrc.allocation.hfsm"},
                  {"version", "0.1.0"},
                  {"kind", kind},
                  {"file", so_.string()},
                  {"sha256", sha}};
    if (!rerun.is_null()) entry["rerun"] = rerun;
    rs.plugins = json::array({entry});
    return rs;
  }

  fs::path dir_, so_;
  std::string sha_;
};

TEST_F(RerunnerTest, LoadsTheRecordedFileAndReRunsARequest) {
  PluginRerunner r({});
  ASSERT_TRUE(r.BeginRun(Start(sha_), 1).ok());
  ASSERT_EQ(r.plugins().size(), 1u);
  EXPECT_EQ(r.plugins()[0].file, so_.string());
  EXPECT_FALSE(r.plugins()[0].what_if);
  EXPECT_EQ(r.PluginFor("allocation.allocate"), std::optional<std::string>("hrc.allocation.hfsm"));
  EXPECT_EQ(r.PluginFor("speech.say"), std::nullopt);
  auto a = r.Rerun("hrc.allocation.hfsm",
                   {"3.0", "allocation.allocate", {{"agent", "robot"}}, 10'000'000'000, 5});
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->outcome, "ok");
  EXPECT_EQ(a->result, (json{{"agent", "robot"}}));
}

TEST_F(RerunnerTest, ADifferentFileAtTheRecordedPathIsRefusedNamingBothHashes) {
  const std::string recorded(64, 'a');
  PluginRerunner r({});
  Status st = r.BeginRun(Start(recorded), 7);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find(recorded), std::string::npos) << st.message();
  EXPECT_NE(st.message().find(sha_), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("seq 7"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("--plugin hrc.allocation.hfsm="), std::string::npos) << st.message();
  std::printf("refused: %s\n", st.ToString().c_str());
}

TEST_F(RerunnerTest, AMissingFileNamesThePluginAndTheWhatIfFlag) {
  fs::remove(so_);
  PluginRerunner r({});
  Status st = r.BeginRun(Start(sha_), 1);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find(so_.string()), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("--plugin hrc.allocation.hfsm=PATH"), std::string::npos)
      << st.message();
}

TEST_F(RerunnerTest, AWhatIfFileMayDifferAndIsReported) {
  const std::string recorded(64, 'b');
  PluginRerunner r({{{"hrc.allocation.hfsm", so_.string()}}, 0});
  ASSERT_TRUE(r.BeginRun(Start(recorded), 1).ok());
  ASSERT_EQ(r.loaded().size(), 1u);
  EXPECT_TRUE(r.loaded()[0].what_if);
  EXPECT_EQ(r.loaded()[0].sha256, sha_);
  EXPECT_EQ(r.loaded()[0].recorded_sha256, recorded);
}

TEST_F(RerunnerTest, PluginFlagNamingNoReRunnablePluginIsRefused) {
  PluginRerunner r({{{"hrc.speech.console", so_.string()}}, 0});
  Status st = r.BeginRun(Start(sha_), 1);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("--plugin hrc.speech.console="), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("hrc.allocation.hfsm"), std::string::npos) << st.message();
}

TEST_F(RerunnerTest, OnlyWhatTheRunRecordedAsReRunnableAndRoutedIsReRun) {
  {  // a recorded rule sends allocation.energy elsewhere: not this plugin's request
    PluginRerunner r({});
    ASSERT_TRUE(
        r.BeginRun(
             Start(sha_, {"allocation.allocate", "allocation.energy"},
                   json::array({{{"match", "allocation.energy"}, {"plugin", "other.plugin"}}})),
             1)
            .ok());
    EXPECT_EQ(r.PluginFor("allocation.energy"), std::nullopt);
    EXPECT_EQ(r.PluginFor("allocation.allocate"),
              std::optional<std::string>("hrc.allocation.hfsm"));
  }
  {  // only the declared actions
    PluginRerunner r({});
    ASSERT_TRUE(r.BeginRun(Start(sha_, {"allocation.energy"}), 1).ok());
    EXPECT_EQ(r.PluginFor("allocation.allocate"), std::nullopt);
  }
  {  // an entry without `rerun` (or a log older than hrc.replay/1), and a world: nothing
    PluginRerunner r({});
    ASSERT_TRUE(r.BeginRun(Start(sha_, json()), 1).ok());
    EXPECT_TRUE(r.plugins().empty());
    EXPECT_EQ(r.PluginFor("allocation.allocate"), std::nullopt);
    ASSERT_TRUE(
        r.BeginRun(Start(sha_, {"allocation.allocate"}, json::array(), "hrc.world/1"), 1).ok());
    EXPECT_TRUE(r.plugins().empty());
  }
}

// ---------------------------------------------------------------- Replay with the rerunner

constexpr const char* kModel = R"(version: 1
model: rerun_replay
domains:
  decision: [start, wait, none]
actions:
  allocation.allocate:
    class: allocation
    deadline: 10s
initial: asking
states:
  - id: asking
    entry:
      - invoke: allocation.allocate
        args: {agent: robot}
        on_failure: {target: done}
        on_timeout: {target: done}
    transitions:
      - on: allocation.allocate
        target: done
  - id: done
    final: true
)";

// run_start, its step (the allocate request 1.0), the plugin's answer `result`, its step.
std::vector<store::Record> Log(const RunStart& start, const json& result) {
  auto m = model::LoadModelText(kModel, "rerun_replay");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  std::vector<store::Record> out;
  RunStart rs = start;
  rs.model_text = kModel;
  rs.vtime = 0;
  model::State st = model::InitialState(**m);
  model::StepResult scratch;
  auto add = [&](uint16_t type, const json& payload) {
    store::Record r;
    r.seq = out.size() + 1;
    r.type = type;
    r.payload = Encode(payload);
    out.push_back(r);
  };
  add(rt::kRunStart, ToJson(rs));
  add(rt::kStep, ToJson(Fold(**m, &st, StartInput(1, 0), &scratch)));
  InputEvent e;
  e.type = rt::kActionResult;
  e.vtime = 0;
  e.source = "hrc.allocation.hfsm";
  e.request = {1, 0};  // the run start (seq 1) issued it
  e.outcome = "ok";
  e.result = result;
  add(rt::kActionResult, ToJson(e));
  add(rt::kStep, ToJson(Fold(**m, &st, ToModelInput(e, 3), &scratch)));
  return out;
}

Result<ReplayReport> ReplayRecords(const std::vector<store::Record>& recs, Rerunner* rr) {
  size_t i = 0;
  ReplayOptions o;
  o.pure_reruns.clear();
  o.rerunner = rr;
  return Replay(
      [&](store::Record* r) -> Result<bool> {
        if (i == recs.size()) return false;
        *r = recs[i++];
        return true;
      },
      o);
}

TEST_F(RerunnerTest, ReplaySaysSameForTheRecordedAnswerAndNamesTheFirstDifference) {
  const auto recs = Log(Start(sha_), {{"agent", "robot"}});
  ASSERT_EQ(recs.size(), 4u);
  {
    PluginRerunner r({});
    auto rep = ReplayRecords(recs, &r);
    ASSERT_TRUE(rep.ok()) << rep.status().ToString();
    EXPECT_FALSE(rep->divergence.has_value()) << rep->divergence->message;
    ASSERT_EQ(rep->reruns.size(), 1u);
    EXPECT_TRUE(rep->reruns[0].same) << rep->reruns[0].message;
    EXPECT_EQ(rep->reruns[0].seq, 3u);
    EXPECT_EQ(rep->reruns[0].request, "1.0");
    EXPECT_EQ(rep->rerun_differences, 0u);
  }
  // The recorded answer altered: the fold still matches (it folds what was recorded), the
  // re-run differs at the altered path.
  const auto altered = Log(Start(sha_), {{"agent", "robot"}, {"answer", {{"task", "T3"}}}});
  PluginRerunner r({});
  auto rep = ReplayRecords(altered, &r);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  EXPECT_FALSE(rep->divergence.has_value());
  ASSERT_EQ(rep->reruns.size(), 1u);
  const RerunCheck& c = rep->reruns[0];
  EXPECT_FALSE(c.same);
  EXPECT_EQ(c.seq, 3u);
  EXPECT_EQ(c.difference.path, "/result/answer");
  EXPECT_EQ(c.difference.recorded, (json{{"task", "T3"}}));
  EXPECT_FALSE(c.difference.rerun_present);
  EXPECT_EQ(rep->rerun_differences, 1u);
  EXPECT_NE(c.message.find("seq 3"), std::string::npos) << c.message;
  std::printf("%s\n", c.message.c_str());
}

TEST_F(RerunnerTest, ADifferentOutcomeIsTheFirstDifference) {
  // The same file, created with config {"fail": true}: it fails every request.
  RunStart rs = Start(sha_);
  rs.config["cell"]["plugins"]["hrc.allocation.hfsm"] = {{"fail", true}};
  PluginRerunner r({});
  auto rep = ReplayRecords(Log(rs, {{"agent", "robot"}}), &r);
  ASSERT_TRUE(rep.ok()) << rep.status().ToString();
  ASSERT_EQ(rep->reruns.size(), 1u);
  EXPECT_EQ(rep->reruns[0].difference.path, "/outcome");
  EXPECT_EQ(rep->reruns[0].difference.recorded, "ok");
  EXPECT_EQ(rep->reruns[0].difference.rerun, "failure");
}

}  // namespace
}  // namespace hrc::core
