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
  EXPECT_EQ(c->cell.world_plugin, "sim.script");
  EXPECT_EQ(c->cell.RouteFor("perception.track_hands"), "sim.script");
  EXPECT_EQ(c->cell.RouteFor("speech.say"), "speech");
  EXPECT_FALSE(c->cell.RouteFor("motion.grasp").has_value());
  EXPECT_EQ(c->cell.plugin_config["sim.script"]["script"], "../s.yaml");
  EXPECT_EQ(c->cell.plugin_config["sim.script"]["cell_dir"], (dir_ / "cells").string());
  EXPECT_EQ(c->cell.seeds.at("world"), 1u);
  auto j = c->ToJson();
  EXPECT_EQ(j["durability"], "always");
  EXPECT_EQ(j["cell"]["world"], "sim.script");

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
  EXPECT_NE(r.status().message().find(":3: snapshot.every_event: unknown field"),
            std::string::npos)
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
  EXPECT_EQ(c->cell.world_plugin, "sim.script");
  EXPECT_FALSE(c->cell.model_text.empty());
}

}  // namespace
}  // namespace hrc::core
