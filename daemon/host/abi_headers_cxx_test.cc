// daemon/host/abi_headers_cxx_test.cc — hrc/plugin.h and the SDK hrc/plugin.hpp compile
// as C++17 and C++20 (built once per standard), and the SDK's generated entry and
// trampolines behave: descriptor fields, completions, exceptions turned into a logged
// HRC_E_INTERNAL, world hooks only for "hrc.world/1", JSON string escaping.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "abi_golden_offsets.h"  // every field's offset, fixed (api/abi_golden_offsets.h)
#include "hrc/plugin.h"
#include "hrc/plugin.hpp"

namespace {

struct Seen {
  hrc_request_id id;
  hrc_outcome outcome;
  std::string json;
};
std::vector<Seen> g_seen;
std::vector<std::string> g_logs;

hrc_status Complete(void*, hrc_request_id id, hrc_outcome o, const char* j, size_t n, hrc_vtime) {
  g_seen.push_back({id, o, std::string(j, n)});
  return HRC_OK;
}
void Log(void*, hrc_log_level, const char* m, size_t n) { g_logs.emplace_back(m, n); }
hrc_vtime Now(void*) { return 5; }
const char* Config(void*, size_t* n) {
  *n = 2;
  return "{}";
}

hrc_host FakeHost() {
  hrc_host h{};
  h.size = sizeof h;
  h.complete = &Complete;
  h.log = &Log;
  h.now_vtime = &Now;
  h.config = &Config;
  return h;
}

class Sdk final : public hrc::sdk::Plugin {
 public:
  using Plugin::Plugin;
  void StartAction(const hrc::sdk::Request& r) override {
    if (r.action == "sdk.throw") throw std::runtime_error("boom");
    if (r.action == "sdk.throw_int") throw 7;
    host().Complete(r.id, HRC_OUTCOME_OK, r.args, host().Now());
  }
};

constexpr const char* kActions[] = {"sdk.echo", "sdk.throw", "sdk.throw_int", nullptr};

}  // namespace

HRC_PLUGIN(Sdk, "test.sdk", "2.0.1", HRC_KIND_ALLOCATION, nullptr, kActions, "sdk test")

namespace {

TEST(AbiHeaders, DescriptorFromMacro) {
  const hrc_plugin_descriptor* d = hrc_plugin_entry();
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d, hrc_plugin_entry());
  EXPECT_EQ(d->size, sizeof(hrc_plugin_descriptor));
  EXPECT_EQ(d->abi_major, 1u);
  EXPECT_EQ(d->abi_minor, static_cast<uint32_t>(HRC_ABI_MINOR));
  EXPECT_STREQ(d->id, "test.sdk");
  EXPECT_STREQ(d->version, "2.0.1");
  EXPECT_STREQ(d->kind, "hrc.allocation/1");
  EXPECT_EQ(d->event_types, nullptr);
  EXPECT_STREQ(d->actions[1], "sdk.throw");
}

TEST(AbiHeaders, TrampolinesCompleteAndCatch) {
  g_seen.clear();
  hrc_host h = FakeHost();
  const hrc_plugin* p = hrc_plugin_entry()->create(&h);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->world, nullptr);  // not a world plugin
  EXPECT_EQ(p->start_action(p, {1, 0, 0}, "sdk.echo", "{\"a\":1}", 7, HRC_VTIME_NONE), HRC_OK);
  // An exception is an error status, not an answer: logged with its what(), no completion
  // (the host fails the request with that line and counts it; issue 9, defect 11).
  g_logs.clear();
  EXPECT_EQ(p->start_action(p, {2, 0, 0}, "sdk.throw", "{}", 2, HRC_VTIME_NONE), HRC_E_INTERNAL);
  EXPECT_EQ(p->start_action(p, {3, 1, 0}, "sdk.throw_int", nullptr, 0, HRC_VTIME_NONE),
            HRC_E_INTERNAL);
  ASSERT_EQ(g_seen.size(), 1u);
  EXPECT_EQ(g_seen[0].outcome, HRC_OUTCOME_OK);
  EXPECT_EQ(g_seen[0].json, "{\"a\":1}");
  ASSERT_EQ(g_logs.size(), 2u);
  EXPECT_EQ(g_logs[0], "exception in StartAction (request 2.0, action sdk.throw): boom");
  EXPECT_EQ(g_logs[1],
            "exception in StartAction (request 3.1, action sdk.throw_int): non-standard exception");
  p->destroy(p);
}

// ABI 1.1 in the SDK: the macro fills the appended descriptor fields (no Init/Deinit on
// this class: NULL; one instance), the instance offers hrc.clock/1 and NULL for an unknown
// id, and Host's 1.1 calls read nothing past a 1.0 host's size.
TEST(AbiHeaders, Abi11FieldsAndExtensions) {
  const hrc_plugin_descriptor* d = hrc_plugin_entry();
  EXPECT_EQ(d->init, nullptr);
  EXPECT_EQ(d->deinit, nullptr);
  EXPECT_EQ(d->max_instances, 1u);
  hrc_host h = FakeHost();
  const hrc_plugin* p = d->create(&h);
  ASSERT_NE(p, nullptr);
  ASSERT_GE(p->size, offsetof(hrc_plugin, get_extension) + sizeof(void*));
  ASSERT_NE(p->get_extension, nullptr);
  const auto* clock = static_cast<const hrc_plugin_clock*>(p->get_extension(p, HRC_EXT_CLOCK));
  ASSERT_NE(clock, nullptr);
  EXPECT_EQ(clock->size, sizeof(hrc_plugin_clock));
  clock->advanced(p, 10);  // the default Advanced: nothing
  EXPECT_EQ(p->get_extension(p, "hrc.clock/2"), nullptr);
  EXPECT_EQ(p->get_extension(p, "no.such/1"), nullptr);
  // A 1.0 host: 80 bytes, so get_extension (at 80) is not there, whatever follows.
  hrc_host old = FakeHost();
  old.size = HRC_GOLDEN_V1_0_HOST_SIZE;
  old.get_extension = [](void*, const char*) -> const void* {
    return reinterpret_cast<const void*>(1);
  };
  hrc::sdk::Host sdk_old(&old);
  EXPECT_EQ(sdk_old.RawExtension(HRC_EXT_HOST_INFO), nullptr);
  EXPECT_EQ(sdk_old.Info(), nullptr);
  EXPECT_EQ(sdk_old.Wait({1, 0, 0}), HRC_E_UNSUPPORTED);
  p->destroy(p);
}

// hrc.frames/1 in the SDK: Host::Frames() needs the whole table, HeldFrame takes (next),
// maps (frame_get) and releases exactly once (also when moved), gives back a frame it
// could not map, and the SDK instance offers hrc.frames-sink/1 calling FramesReady.
struct FakeFrames {
  static inline std::vector<std::string> calls;
  static inline uint8_t rgb[2 * 2 * 3] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  static inline uint16_t depth[4] = {100, 200, 300, 400};
  static hrc_status Next(void*, const char* cam, uint64_t* id) {
    calls.push_back(std::string("next ") + cam);
    if (std::string(cam) != "head") return HRC_E_NOT_FOUND;
    *id = 77;
    return HRC_OK;
  }
  static hrc_status Get(void*, uint64_t id, hrc_frame* out) {
    calls.push_back("get " + std::to_string(id));
    if (id != 77 || out->size < sizeof(hrc_frame)) return HRC_E_NOT_FOUND;
    out->frame_id = id;
    out->width = out->height = 2;
    out->rgb = rgb;
    out->depth = depth;
    out->rgb_stride = 6;
    out->depth_stride = 4;
    return HRC_OK;
  }
  static void Release(void*, uint64_t id) { calls.push_back("release " + std::to_string(id)); }
};
const void* FramesExt(void*, const char* id) {
  static hrc_host_frames f = [] {
    hrc_host_frames t{};
    t.size = sizeof t;
    t.next = &FakeFrames::Next;
    t.frame_get = &FakeFrames::Get;
    t.frame_release = &FakeFrames::Release;
    return t;
  }();
  return std::string(id) == HRC_EXT_FRAMES ? &f : nullptr;
}

TEST(AbiHeaders, HeldFrameTakesMapsAndReleasesOnce) {
  hrc_host h = FakeHost();
  h.get_extension = &FramesExt;
  hrc::sdk::Host sdk(&h);
  ASSERT_NE(sdk.Frames(), nullptr);
  FakeFrames::calls.clear();
  {
    hrc::sdk::HeldFrame f = hrc::sdk::HeldFrame::Next(sdk, "head");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->frame_id, 77u);
    EXPECT_EQ(f.Rgb(1, 1)[2], 12);
    EXPECT_EQ(f.DepthMm(1, 0), 200);
    hrc::sdk::HeldFrame g = std::move(f);
    EXPECT_FALSE(f);
    EXPECT_TRUE(g);
  }
  EXPECT_EQ(FakeFrames::calls, (std::vector<std::string>{"next head", "get 77", "release 77"}));
  FakeFrames::calls.clear();
  hrc::sdk::HeldFrame none = hrc::sdk::HeldFrame::Next(sdk, "wrist");
  EXPECT_FALSE(none);
  EXPECT_EQ(none.status(), HRC_E_NOT_FOUND);
  hrc::sdk::HeldFrame bad = hrc::sdk::HeldFrame::Get(sdk, 5);  // not ours: given back
  EXPECT_FALSE(bad);
  EXPECT_EQ(FakeFrames::calls, (std::vector<std::string>{"next wrist", "get 5", "release 5"}));
  // A host without the table (or a too-small one): no frames.
  hrc_host plain = FakeHost();
  EXPECT_EQ(hrc::sdk::Host(&plain).Frames(), nullptr);
  EXPECT_EQ(hrc::sdk::HeldFrame::Next(hrc::sdk::Host(&plain), "head").status(), HRC_E_UNSUPPORTED);
  // The SDK instance offers the frames sink.
  const hrc_plugin* p = hrc_plugin_entry()->create(&h);
  ASSERT_NE(p, nullptr);
  const auto* sinkx =
      static_cast<const hrc_plugin_frames_sink*>(p->get_extension(p, HRC_EXT_FRAMES_SINK));
  ASSERT_NE(sinkx, nullptr);
  EXPECT_EQ(sinkx->size, sizeof(hrc_plugin_frames_sink));
  sinkx->frames_ready(p, "head");  // the default FramesReady: nothing
  p->destroy(p);
}

TEST(AbiHeaders, JsonStringEscapes) {
  EXPECT_EQ(hrc::sdk::Host::JsonString("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  EXPECT_EQ(hrc::sdk::Host::JsonString("h\xc3\xa9"), "\"h\xc3\xa9\"");
}

}  // namespace
