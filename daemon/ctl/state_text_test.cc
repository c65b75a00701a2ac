// daemon/ctl/state_text_test.cc — the text forms hrcctl prints without --json.
#include "daemon/ctl/state_text.h"

#include <gtest/gtest.h>

#include <sstream>

namespace hrc::ctl {
namespace {

using nlohmann::json;

std::string StatusText(const json& s) {
  std::ostringstream out;
  PrintStatusText(s, out);
  return out.str();
}

TEST(StatusText, OneLinePerCameraWithItsRingAndDrops) {
  const json s = json::parse(R"({
    "protocol_version": 1, "durable_seq": 42, "queue_depth": 0, "degraded": null,
    "plugins": [{"id": "test.watcher", "health": "healthy", "hangs": 1,
                 "in_flight": {"count": 1, "oldest": "7.0", "oldest_age_ms": 12}}],
    "frames": {"mode": "realtime", "ring_slots": 6, "queue_depth": 3, "cameras": [
      {"id": "head", "producer": "sim.table", "width": 640, "height": 480,
       "streams": "rgb8+depth16", "published": 300, "slots_in_use": 2, "dropped": 5,
       "drops": {"test.watcher": {"queue_full": 4, "ring_reclaimed": 1}}}]},
    "server": {"clients": 2, "subscribers": 1}})");
  const std::string text = StatusText(s);
  EXPECT_NE(text.find("durable seq   42\n"), std::string::npos) << text;
  EXPECT_NE(text.find("degraded      no\n"), std::string::npos) << text;
  EXPECT_NE(text.find("plugin        test.watcher: healthy, 1 hangs, 1 in flight (oldest 7.0, "
                      "12 ms)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("camera        head (sim.table): 640x480 rgb8+depth16, 300 published, 2 "
                      "of 6 slots in use, 5 dropped (test.watcher: 4 queue_full) "
                      "(test.watcher: 1 ring_reclaimed)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("clients       2, subscribers 1\n"), std::string::npos) << text;
}

TEST(StatusText, AnOlderDaemonsStatusStillPrints) {
  // No frames, no plugins, no server: those lines are left out, missing fields print "-".
  const std::string text = StatusText(json{{"protocol_version", 1}});
  EXPECT_NE(text.find("protocol      1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("durable seq   -\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("camera"), std::string::npos) << text;
  EXPECT_EQ(text.find("plugin"), std::string::npos) << text;
}

}  // namespace
}  // namespace hrc::ctl
