// plugins/allocation/allocation_plugin_test.cc — loads hrc_allocation.so with dlopen, as
// the host does, through a fake host, and checks the descriptor and that the action's
// result equals the library's decision for the same request (and fails cleanly on bad
// args).
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <string>

#include "hrc/plugin.h"
#include "plugins/allocation/decide.h"
#include "plugins/allocation/test_util.h"

namespace hrc::alloc {
namespace {

struct Captured {
  int completions = 0;
  hrc_outcome outcome = -1;
  std::string json;
};

hrc_status Propose(void*, const char*, const char*, size_t, hrc_vtime) { return HRC_E_PERMISSION; }
hrc_status Complete(void* ctx, hrc_request_id, hrc_outcome o, const char* json, size_t len,
                    hrc_vtime) {
  auto* c = static_cast<Captured*>(ctx);
  ++c->completions;
  c->outcome = o;
  c->json.assign(json, len);
  return HRC_OK;
}
std::string g_config = "{}";  // what Config() hands the plugin
std::string g_log;            // what the plugin logged
void Log(void*, hrc_log_level, const char* m, size_t len) { g_log.append(m, len).append("\n"); }
const char* Config(void*, size_t* len) {
  *len = g_config.size();
  return g_config.c_str();
}
hrc_vtime Now(void*) { return 0; }
int IsCancelled(void*, hrc_request_id) { return 0; }
hrc_status FrameGet(void*, uint64_t, hrc_frame*) { return HRC_E_UNSUPPORTED; }
void FrameRelease(void*, uint64_t) {}

TEST(AllocationPlugin, LoadsAndAnswersLikeTheLibrary) {
  const std::string path = HRC_ALLOCATION_SO;  // set by CMakeLists.txt
  void* h = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(h, nullptr) << dlerror();
  using Entry = const hrc_plugin_descriptor* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(h, "hrc_plugin_entry"));
  ASSERT_NE(entry, nullptr);
  const hrc_plugin_descriptor* d = entry();
  EXPECT_EQ(d->abi_major, HRC_ABI_MAJOR);
  EXPECT_STREQ(d->kind, HRC_KIND_ALLOCATION);
  EXPECT_STREQ(d->actions[0], "allocation.allocate");
  EXPECT_STREQ(d->actions[1], "allocation.energy");
  EXPECT_EQ(d->actions[2], nullptr);

  Captured cap;
  hrc_host host{sizeof(hrc_host), &cap,     Propose,      Complete, Log, Config, Now,
                IsCancelled,      FrameGet, FrameRelease, nullptr};
  const hrc_plugin* p = d->create(&host);
  ASSERT_NE(p, nullptr);
  Instance inst = testing::TwoAgents(
      {testing::T("A", 2, 3), testing::T("B", 4, 2), testing::T("C", 3, -1, {0})});
  for (Policy pol : {Policy::kGreedy, Policy::kSequential, Policy::kPlanned}) {
    std::string args = ToJson(testing::StartRequest(inst, pol, 3)).dump();
    cap = {};
    ASSERT_EQ(p->start_action(p, hrc_request_id{7, 0, 0}, "allocation.allocate", args.data(),
                              args.size(), HRC_VTIME_NONE),
              HRC_OK);
    ASSERT_EQ(cap.completions, 1);
    EXPECT_EQ(cap.outcome, HRC_OUTCOME_OK);
    EXPECT_EQ(cap.json, DecideJson(nlohmann::json::parse(args))->dump());
  }
  cap = {};
  const std::string bad = R"({"version": 1, "policy": "greedy"})";
  p->start_action(p, hrc_request_id{8, 0, 0}, "allocation.allocate", bad.data(), bad.size(),
                  HRC_VTIME_NONE);
  EXPECT_EQ(cap.outcome, HRC_OUTCOME_FAILURE);
  EXPECT_NE(cap.json.find("now_s"), std::string::npos) << cap.json;
  cap = {};
  p->start_action(p, hrc_request_id{9, 0, 0}, "allocation.other", "{}", 2, HRC_VTIME_NONE);
  EXPECT_EQ(cap.outcome, HRC_OUTCOME_FAILURE);
  // allocation.energy needs the section (the calibration comes with the cell).
  cap = {};
  p->start_action(p, hrc_request_id{10, 0, 0}, "allocation.energy", "{}", 2, HRC_VTIME_NONE);
  EXPECT_EQ(cap.outcome, HRC_OUTCOME_FAILURE);
  EXPECT_NE(cap.json.find("config section"), std::string::npos) << cap.json;
  p->destroy(p);
  dlclose(h);
}

const hrc_plugin_descriptor* Descriptor(void** handle) {
  *handle = dlopen(HRC_ALLOCATION_SO, RTLD_NOW | RTLD_LOCAL);
  if (*handle == nullptr) return nullptr;
  using Entry = const hrc_plugin_descriptor* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(*handle, "hrc_plugin_entry"));
  return entry ? entry() : nullptr;
}

TEST(AllocationPlugin, ShortArgsWithTheCellFromItsConfigSection) {
  void* h = nullptr;
  const hrc_plugin_descriptor* d = Descriptor(&h);
  ASSERT_NE(d, nullptr) << dlerror();
  Captured cap;
  hrc_host host{sizeof(hrc_host), &cap,     Propose,      Complete, Log, Config, Now,
                IsCancelled,      FrameGet, FrameRelease, nullptr};
  // As the daemon passes it: config_dir relative to cell_dir.
  g_config = nlohmann::json({{"cell_dir", testing::ConfigDir() + "/cells"},
                             {"config_dir", ".."},
                             {"cell", "crusher"},
                             {"policy", "greedy"},
                             {"e_limit", 0.4},
                             {"seed", 1}})
                 .dump();
  const hrc_plugin* p = d->create(&host);
  ASSERT_NE(p, nullptr) << g_log;
  nlohmann::json args = {{"agent", "human"}, {"now", 0}};
  for (const char* g : {"status", "by", "started", "ended"}) args[g] = nlohmann::json::object();
  for (int i = 1; i <= 28; ++i) {
    std::string t = "T" + std::to_string(i);
    args["status"]["status_" + t] = "pending";
    args["by"]["by_" + t] = "none";
    args["started"]["started_" + t] = 0;
    args["ended"]["ended_" + t] = 0;
  }
  std::string a = args.dump();
  ASSERT_EQ(p->start_action(p, hrc_request_id{3, 0, 0}, "allocation.allocate", a.data(), a.size(),
                            HRC_VTIME_NONE),
            HRC_OK);
  ASSERT_EQ(cap.outcome, HRC_OUTCOME_OK) << cap.json;
  auto res = nlohmann::json::parse(cap.json);
  EXPECT_EQ(res["agent"], "human");
  EXPECT_TRUE(res["decision"] == "start" || res["decision"] == "wait") << res["decision"];
  EXPECT_EQ(res["answer"], *DecideJson(res["request"]));
  // The full form still answers with the bare decision.
  std::string full =
      ToJson(testing::StartRequest(testing::TwoAgents({testing::T("A", 2, 3)}), Policy::kGreedy))
          .dump();
  cap = {};
  p->start_action(p, hrc_request_id{4, 0, 0}, "allocation.allocate", full.data(), full.size(),
                  HRC_VTIME_NONE);
  EXPECT_EQ(cap.outcome, HRC_OUTCOME_OK);
  EXPECT_EQ(cap.json, DecideJson(nlohmann::json::parse(full))->dump());
  // allocation.energy: Eq. 4 of a sample; every joint at its REBA edge gives 0.5.
  const std::string edges =
      R"({"trunk": 60, "neck": 20, "shoulder_left": 90, "shoulder_right": 90,
          "elbow_left": 100, "elbow_right": 100, "wrist_left": 15, "wrist_right": 15})";
  cap = {};
  p->start_action(p, hrc_request_id{5, 0, 0}, "allocation.energy", edges.data(), edges.size(),
                  HRC_VTIME_NONE);
  ASSERT_EQ(cap.outcome, HRC_OUTCOME_OK) << cap.json;
  auto e = nlohmann::json::parse(cap.json);
  EXPECT_EQ(e["energy_uj"], 500000);
  EXPECT_NEAR(e["energy"].get<double>(), 0.5, 1e-12);
  const std::string no_neck = R"({"trunk": 60})";
  cap = {};
  p->start_action(p, hrc_request_id{6, 0, 0}, "allocation.energy", no_neck.data(), no_neck.size(),
                  HRC_VTIME_NONE);
  EXPECT_EQ(cap.outcome, HRC_OUTCOME_FAILURE);
  EXPECT_NE(cap.json.find("field 'elbow_left': missing"), std::string::npos) << cap.json;
  p->destroy(p);
  g_config = "{}";
  dlclose(h);
}

TEST(AllocationPlugin, BadConfigSectionFailsCreationNamingTheField) {
  void* h = nullptr;
  const hrc_plugin_descriptor* d = Descriptor(&h);
  ASSERT_NE(d, nullptr) << dlerror();
  Captured cap;
  hrc_host host{sizeof(hrc_host), &cap,     Propose,      Complete, Log, Config, Now,
                IsCancelled,      FrameGet, FrameRelease, nullptr};
  g_log.clear();
  g_config = nlohmann::json(
                 {{"config_dir", testing::ConfigDir()}, {"cell", "crusher"}, {"policy", "gredy"}})
                 .dump();
  EXPECT_EQ(d->create(&host), nullptr);
  EXPECT_NE(g_log.find("'policy'"), std::string::npos) << g_log;
  g_log.clear();
  g_config = nlohmann::json({{"cell_dir", "/nonexistent/cells"}, {"cell", "crusher"}}).dump();
  EXPECT_EQ(d->create(&host), nullptr);
  EXPECT_NE(g_log.find("/nonexistent"), std::string::npos) << g_log;
  EXPECT_NE(g_log.find("config_dir"), std::string::npos) << g_log;
  g_config = "{}";
  dlclose(h);
}

}  // namespace
}  // namespace hrc::alloc
