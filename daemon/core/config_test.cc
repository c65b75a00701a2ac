// daemon/core/config_test.cc — hrcd.yaml and cell parsing: defaults, overrides,
// and errors that name file:line:field.
#include "daemon/core/config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace hrc::core {
namespace {
namespace fs = std::filesystem;

class ConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hrc_config_test_" + std::to_string(getpid()));
    fs::create_directories(dir_ / "cells");
    Write("model.yaml", "name: m\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& rel, const std::string& text) {
    std::ofstream(dir_ / rel) << text;
    return (dir_ / rel).string();
  }
  fs::path dir_;
};

TEST_F(ConfigTest, DefaultsAndRelativePaths) {
  Write("cells/c.yaml",
        "model: ../model.yaml\nactions:\n  perception.: sim.script\n  speech.say: speech\n"
        "plugins:\n  sim.script:\n    script: ../s.yaml\nworld: sim.script\n");
  std::string f = Write("hrcd.yaml", "data_dir: data\ncell: cells/c.yaml\n");
  Overrides o;
  o.config_file = f;
  auto c = LoadConfig(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->data_dir, (dir_ / "data").string());
  EXPECT_EQ(c->socket_path, (dir_ / "data" / "hrcd.sock").string());
  EXPECT_EQ(c->durability, Durability::kAlways);
  EXPECT_EQ(c->socket_mode, 0660u);
  EXPECT_EQ(c->queue_bound, 4096u);
  EXPECT_EQ(c->cell.model_text, "name: m\n");
  EXPECT_EQ(c->cell.world_plugins, std::vector<std::string>{"sim.script"});
  EXPECT_EQ(c->cell.RouteFor("perception.track_hands"), "sim.script");
  EXPECT_EQ(c->cell.RouteFor("speech.say"), "speech");
  EXPECT_FALSE(c->cell.RouteFor("motion.grasp").has_value());
  EXPECT_EQ(c->cell.plugin_config["sim.script"]["script"], "../s.yaml");
  EXPECT_EQ(c->cell.plugin_config["sim.script"]["cell_dir"], (dir_ / "cells").string());
  EXPECT_EQ(c->cell.seeds.at("world"), 1u);
  auto j = c->ToJson();
  EXPECT_EQ(j["durability"], "always");
  EXPECT_EQ(j["cell"]["worlds"], nlohmann::json::array({"sim.script"}));

  o.data_dir = (dir_ / "other").string();
  o.socket_path = (dir_ / "s.sock").string();
  auto c2 = LoadConfig(o);
  ASSERT_TRUE(c2.ok());
  EXPECT_EQ(c2->data_dir, (dir_ / "other").string());
  EXPECT_EQ(c2->socket_path, (dir_ / "s.sock").string());
}

TEST_F(ConfigTest, ErrorsNameFileLineField) {
  std::string f = Write("bad.yaml", "data_dir: d\nqueue:\n  bound: lots\n");
  auto r = ParseDaemonConfig("data_dir: d\nqueue:\n  bound: lots\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(f + ":3: queue.bound"), std::string::npos)
      << r.status().message();
  r = ParseDaemonConfig("durability: sometimes\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":1: durability"), std::string::npos);
  r = ParseDaemonConfig("\nsnapshot:\n  every_event: 3\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":3: snapshot.every_event: unknown field"), std::string::npos)
      << r.status().message();
  r = ParseDaemonConfig("socket: {mode: 999}\n", f);
  ASSERT_FALSE(r.ok());
  r = ParseDaemonConfig("a: [\n", f);
  ASSERT_FALSE(r.ok());

  auto cell = ParseCellConfig("model: missing.yaml\n", (dir_ / "cells/x.yaml").string());
  ASSERT_FALSE(cell.ok());
  EXPECT_NE(cell.status().message().find("x.yaml:1: model"), std::string::npos)
      << cell.status().message();
  cell = ParseCellConfig("actions: {}\n", (dir_ / "cells/x.yaml").string());
  ASSERT_FALSE(cell.ok());
  EXPECT_NE(cell.status().message().find("model"), std::string::npos);
  cell = ParseCellConfig("model: ../model.yaml\nseeds: {world: -1}\n",
                         (dir_ / "cells/x.yaml").string());
  ASSERT_FALSE(cell.ok());
  EXPECT_NE(cell.status().message().find(":2: seeds.world"), std::string::npos)
      << cell.status().message();
}

// Issue 10, item 4: several worlds per cell. `worlds: [a, b]` keeps the listed order (the
// order the core calls them in) and is recorded; `world: a` still means `worlds: [a]`; both,
// a repeated id, or a non-list are refused naming file:line and the field.
TEST_F(ConfigTest, SeveralWorldsInListedOrder) {
  const std::string f = (dir_ / "cells/w.yaml").string();
  auto c = ParseCellConfig("model: ../model.yaml\nworlds: [sim.script, test.ticker]\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->world_plugins, (std::vector<std::string>{"sim.script", "test.ticker"}));
  c = ParseCellConfig("model: ../model.yaml\nworlds:\n  - test.ticker\n  - sim.script\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->world_plugins, (std::vector<std::string>{"test.ticker", "sim.script"}));
  DaemonConfig d;
  d.cell = *c;
  EXPECT_EQ(d.ToJson()["cell"]["worlds"], nlohmann::json::array({"test.ticker", "sim.script"}));

  c = ParseCellConfig("model: ../model.yaml\nworld: sim.script\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->world_plugins, std::vector<std::string>{"sim.script"});
  c = ParseCellConfig("model: ../model.yaml\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->world_plugins.empty());
  EXPECT_EQ(DaemonConfig{}.ToJson()["cell"]["worlds"], nlohmann::json::array());

  c = ParseCellConfig("model: ../model.yaml\nworld: sim.script\nworlds: [test.ticker]\n", f);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(f + ":3: worlds: give either `world: ID`"), std::string::npos)
      << c.status().message();
  EXPECT_NE(c.status().message().find("line 2"), std::string::npos) << c.status().message();
  c = ParseCellConfig("model: ../model.yaml\nworlds: [a, b, a]\n", f);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(f + ":2: worlds[2]: 'a' is listed twice"), std::string::npos)
      << c.status().message();
  c = ParseCellConfig("model: ../model.yaml\nworlds: sim.script\n", f);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(f + ":2: worlds: expected a list"), std::string::npos)
      << c.status().message();
  c = ParseCellConfig("model: ../model.yaml\nworlds: [[a]]\n", f);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(":2: worlds[0]: expected a plugin id"), std::string::npos)
      << c.status().message();
}

TEST_F(ConfigTest, TimeScale) {
  std::string f = Write("t.yaml", "time_scale: 50\nrealtime: true\n");
  auto r = ParseDaemonConfig("time_scale: 50\nrealtime: true\n", f);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->time_scale, 50u);
  EXPECT_TRUE(r->realtime);
  EXPECT_EQ(r->ToJson()["time_scale"], 50);
  EXPECT_EQ(ParseDaemonConfig("realtime: true\n", f)->time_scale, 1u);  // the default
  r = ParseDaemonConfig("\ntime_scale: 0\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":2: time_scale: must be 1..1000000"), std::string::npos)
      << r.status().message();
  r = ParseDaemonConfig("time_scale: fast\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("time_scale"), std::string::npos);
}

TEST_F(ConfigTest, FramesSection) {
  std::string f = Write("fr.yaml", "");
  auto r = ParseDaemonConfig("frames:\n  ring_slots: 8\n  queue_depth: 3\n", f);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->frames_ring_slots, 8u);
  EXPECT_EQ(r->frames_queue_depth, 3u);
  EXPECT_EQ(r->ToJson()["frames"], (nlohmann::json{{"ring_slots", 8}, {"queue_depth", 3}}));
  auto d = ParseDaemonConfig("log_level: info\n", f);  // the defaults
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->frames_ring_slots, 4u);
  EXPECT_EQ(d->frames_queue_depth, 2u);
  r = ParseDaemonConfig("frames:\n  ring_slots: 1\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":2: frames.ring_slots: must be 2..64"), std::string::npos)
      << r.status().message();
  r = ParseDaemonConfig("frames:\n  ring_slots: 4\n  queue_depth: 5\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(":3: frames.queue_depth: must be 1..ring_slots (4)"),
            std::string::npos)
      << r.status().message();
  r = ParseDaemonConfig("frames:\n  slots: 4\n", f);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("frames.slots"), std::string::npos) << r.status().message();
}

TEST_F(ConfigTest, LocateOrder) {
  Overrides o;
  o.config_file = "/nonexistent/x.yaml";
  EXPECT_EQ(*LocateConfig(o), "/nonexistent/x.yaml");
  Overrides none;
  setenv("HRCD_CONFIG", "/from/env.yaml", 1);
  EXPECT_EQ(*LocateConfig(none), "/from/env.yaml");
  unsetenv("HRCD_CONFIG");
}

TEST(ConfigRepo, ShippedConfigParses) {
  const char* src = std::getenv("HRC_SOURCE_DIR");
  if (src == nullptr) GTEST_SKIP() << "HRC_SOURCE_DIR not set";
  Overrides o;
  o.config_file = std::string(src) + "/config/hrcd.yaml";
  auto c = LoadConfig(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->cell.world_plugins, std::vector<std::string>{"sim.script"});
  EXPECT_FALSE(c->cell.model_text.empty());
}

// Issue 9, defect 5: every socket field docs/protocol.md lists is accepted (it once refused
// `max_clients` as unknown), range-checked with file:line, and written back by ToJson for the
// run-start record.
TEST_F(ConfigTest, EverySocketFieldParsesAndIsRecorded) {
  Write("cells/c.yaml", "model: ../model.yaml\n");
  const std::string text =
      "cell: cells/c.yaml\n"
      "socket:\n"
      "  path: s.sock\n"
      "  mode: \"0600\"\n"
      "  max_line_bytes: 65536\n"
      "  max_depth: 32\n"
      "  max_batch: 16\n"
      "  max_clients: 512\n"
      "  reserved_clients: 16\n"
      "  max_inflight_per_client: 32\n"
      "  max_control_inflight_per_client: 4\n"
      "  max_control_inflight: 2048\n"
      "  subscriber_queue: 4096\n"
      "  drop_grace_ms: 500\n"
      "  max_range_limit: 500\n"
      "  dedup_entries: 10000\n"
      "  threads: 4\n"
      "  line_timeout_ms: 5000\n"
      "  idle_timeout_ms: 0\n";
  Overrides o;
  o.config_file = Write("hrcd.yaml", text);
  auto c = LoadConfig(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  const rpc::ServerOptions& so = c->socket_options;
  EXPECT_EQ(so.max_line_bytes, 65536u);
  EXPECT_EQ(so.max_depth, 32u);
  EXPECT_EQ(so.max_batch, 16u);
  EXPECT_EQ(so.max_clients, 512u);
  EXPECT_EQ(so.reserved_clients, 16u);
  EXPECT_EQ(so.max_inflight_per_client, 32u);
  EXPECT_EQ(so.max_control_inflight_per_client, 4u);
  EXPECT_EQ(so.max_control_inflight, 2048u);
  EXPECT_EQ(so.subscriber_queue, 4096u);
  EXPECT_EQ(so.drop_grace_ms, 500);
  EXPECT_EQ(so.max_range_limit, 500u);
  EXPECT_EQ(so.dedup_entries, 10000u);
  EXPECT_EQ(so.threads, 4);
  EXPECT_EQ(so.line_timeout_ms, 5000);
  EXPECT_EQ(so.idle_timeout_ms, 0);
  EXPECT_EQ(c->socket_mode, 0600u);
  auto j = c->ToJson()["socket"];
  EXPECT_EQ(j["max_clients"], 512);
  EXPECT_EQ(j["reserved_clients"], 16);
  EXPECT_EQ(j["max_control_inflight"], 2048);
  EXPECT_EQ(j["line_timeout_ms"], 5000);
  EXPECT_EQ(j["idle_timeout_ms"], 0);
  EXPECT_EQ(j["threads"], 4);
  EXPECT_EQ(j.size(), 17u);  // path, mode and the 15 limits

  // Defaults: exactly rpc::ServerOptions', and recorded too.
  o.config_file = Write("plain.yaml", "cell: cells/c.yaml\n");
  auto d = LoadConfig(o);
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  const rpc::ServerOptions defaults;
  EXPECT_EQ(d->socket_options.max_clients, defaults.max_clients);
  EXPECT_EQ(d->socket_options.reserved_clients, defaults.reserved_clients);
  EXPECT_EQ(d->socket_options.line_timeout_ms, defaults.line_timeout_ms);
  EXPECT_EQ(d->socket_options.idle_timeout_ms, defaults.idle_timeout_ms);
  EXPECT_EQ(d->ToJson()["socket"]["max_clients"], 256);
  EXPECT_EQ(d->socket_options.max_control_inflight, defaults.max_control_inflight);

  // A small queue.bound without max_control_inflight: half of it, not an error.
  o.config_file = Write("small.yaml", "cell: cells/c.yaml\nqueue:\n  bound: 512\n");
  auto small = LoadConfig(o);
  ASSERT_TRUE(small.ok()) << small.status().ToString();
  EXPECT_EQ(small->socket_options.max_control_inflight, 256u);
  EXPECT_EQ(small->ToJson()["socket"]["max_control_inflight"], 256);
}

TEST_F(ConfigTest, SocketFieldErrorsNameFileLineAndRange) {
  struct Case {
    std::string yaml;
    std::string says;
  } cases[] = {
      {"socket:\n  max_clients: 0\n", ":2: socket.max_clients: must be 1..65536, got 0"},
      {"socket:\n  max_clients: lots\n", ":2: socket.max_clients: expected a non-negative"},
      {"socket:\n  threads: 1000\n", ":2: socket.threads: must be 1..64"},
      {"socket:\n  max_clients: 8\n  reserved_clients: 8\n",
       ":3: socket.reserved_clients: 8 must be below socket.max_clients (8)"},
      {"socket:\n  max_control_inflight: 5000\n",
       ":2: socket.max_control_inflight: 5000 must be below queue.bound (4096)"},
      {"queue:\n  bound: 512\nsocket:\n  max_control_inflight: 512\n",
       ":4: socket.max_control_inflight: 512 must be below queue.bound (512)"},
      {"socket:\n  max_inflight_per_client: 4\n  max_control_inflight_per_client: 8\n",
       ":3: socket.max_control_inflight_per_client: 8 must not exceed"},
      {"socket:\n  max_client: 5\n", ":2: socket.max_client: unknown field (known: "},
      {"socket:\n  line_timeout_ms: -1\n", ":2: socket.line_timeout_ms: expected a non-negative"},
  };
  for (const Case& c : cases) {
    std::string f = Write("bad.yaml", c.yaml);
    auto r = ParseDaemonConfig(c.yaml, f);
    ASSERT_FALSE(r.ok()) << c.yaml;
    EXPECT_NE(r.status().message().find(f + c.says), std::string::npos)
        << r.status().message() << "\n  expected: " << c.says;
  }
}

// Issue 10, item 2: `record_frames:` in the cell (docs/log-format.md, "Frame segments"). Off
// by default; a map turns it on with defaults for what it leaves out; sizes take KiB..TiB;
// every field's error names file:line and the field; ToJson records it in the run start.
TEST_F(ConfigTest, RecordFramesSection) {
  const std::string f = (dir_ / "cells/r.yaml").string();
  auto c = ParseCellConfig("model: ../model.yaml\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(c->record_frames.enabled);
  c = ParseCellConfig(
      "model: ../model.yaml\nrecord_frames:\n  cameras: [head, side]\n  every: 3\n"
      "  max_bytes: 2 GiB\n",
      f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->record_frames.enabled);
  EXPECT_EQ(c->record_frames.cameras, (std::vector<std::string>{"head", "side"}));
  EXPECT_EQ(c->record_frames.every, 3u);
  EXPECT_EQ(c->record_frames.max_bytes, uint64_t{2} << 30);
  DaemonConfig d;
  d.cell = *c;
  EXPECT_EQ(d.ToJson()["cell"]["record_frames"],
            (nlohmann::json{{"enabled", true},
                            {"cameras", {"head", "side"}},
                            {"every", 3},
                            {"max_bytes", uint64_t{2} << 30}}));
  c = ParseCellConfig("model: ../model.yaml\nrecord_frames: true\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(c->record_frames.enabled);
  EXPECT_TRUE(c->record_frames.cameras.empty());
  EXPECT_EQ(c->record_frames.every, 1u);
  EXPECT_EQ(c->record_frames.max_bytes, uint64_t{1} << 30);
  c = ParseCellConfig("model: ../model.yaml\nrecord_frames: {max_bytes: 5000000}\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->record_frames.max_bytes, 5000000u);
  c = ParseCellConfig("model: ../model.yaml\nrecord_frames: {enabled: false, every: 2}\n", f);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(c->record_frames.enabled);

  struct Case {
    std::string yaml;
    std::string says;
  } cases[] = {
      {"record_frames:\n  every: 0\n", ":3: record_frames.every: must be 1..1000000"},
      {"record_frames:\n  every: often\n", ":3: record_frames.every: expected a non-negative"},
      {"record_frames:\n  max_bytes: 2 GB\n",
       ":3: record_frames.max_bytes: expected a size in bytes, or with KiB"},
      {"record_frames:\n  max_bytes: 1000\n",
       ":3: record_frames.max_bytes: must be 1 MiB..1024 TiB"},
      {"record_frames:\n  max_bytes: 2048 TiB\n", ":3: record_frames.max_bytes: must be 1 MiB"},
      {"record_frames:\n  cameras: head\n", ":3: record_frames.cameras: expected a list"},
      {"record_frames:\n  cameras: [head, 'a b']\n",
       ":3: record_frames.cameras[1]: expected a camera id"},
      {"record_frames:\n  cameras: [head, head]\n",
       ":3: record_frames.cameras[1]: 'head' is listed twice"},
      {"record_frames:\n  camera: [head]\n", ":3: record_frames.camera: unknown field (known: "},
      {"record_frames: sometimes\n", ":2: record_frames: expected true or false"},
      {"record_frames: [head]\n", ":2: record_frames: expected a map"},
  };
  for (const Case& k : cases) {
    auto r = ParseCellConfig("model: ../model.yaml\n" + k.yaml, f);
    ASSERT_FALSE(r.ok()) << k.yaml;
    EXPECT_NE(r.status().message().find(f + k.says), std::string::npos)
        << r.status().message() << "\n  expected: " << k.says;
  }
}

}  // namespace
}  // namespace hrc::core
