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
void Log(void*, hrc_log_level, const char*, size_t) {}
const char* Config(void*, size_t* len) {
  *len = 2;
  return "{}";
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
  EXPECT_EQ(d->actions[1], nullptr);

  Captured cap;
  hrc_host host{sizeof(hrc_host), &cap, Propose,     Complete, Log,
                Config,           Now,  IsCancelled, FrameGet, FrameRelease};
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
  p->destroy(p);
  dlclose(h);
}

}  // namespace
}  // namespace hrc::alloc
