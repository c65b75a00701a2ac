// tests/plugins_speech_test.cc — plugins/speech through the real host: speech.say prints
// "[t=<virtual s>] robot says: <text>" to the configured file and completes at once at
// the same virtual time; a request without text is a failure, not a crash.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/host/plugin_host.h"

namespace hrc::host {
namespace {

class Sink final : public HostSink {
 public:
  void OnProposal(Proposal) override {}
  void OnCompletion(Completion c) override {
    std::lock_guard<std::mutex> l(mu_);
    completions.push_back(std::move(c));
    cv_.notify_all();
  }
  void OnHostNotice(Notice) override {}
  VTime NowVtime() const override { return now; }
  bool Wait(size_t n) {
    std::unique_lock<std::mutex> l(mu_);
    return cv_.wait_for(l, std::chrono::seconds(5), [&] { return completions.size() >= n; });
  }
  std::atomic<VTime> now{0};
  std::vector<Completion> completions;  // guarded by mu_; read after Wait

 private:
  std::mutex mu_;
  std::condition_variable cv_;
};

TEST(SpeechPlugin, SaysWithVirtualTimeAndCompletesAtIt) {
  char tmpl[] = "/tmp/hrc_speech_test.XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::filesystem::path dir = tmpl;
  const std::filesystem::path out = dir / "said.txt";

  Sink sink;
  HostOptions o;
  o.plugin_files.push_back(HRC_SPEECH_SO);
  o.plugin_config["hrc.speech.console"] = {{"output", out.string()}};
  {
    auto host = PluginHost::Create(o, &sink);
    ASSERT_TRUE(host.ok()) << host.status().ToString();
    ASSERT_EQ((*host)->List().at(0).kind, "hrc.speech/1");
    sink.now = 3'250'000'000;  // 3.25 s
    ASSERT_TRUE(
        (*host)
            ->Dispatch({{5, 1}, "speech.say", {{"text", "Please hold the leg."}}, 4'000'000'000})
            .ok());
    ASSERT_TRUE(sink.Wait(1));
    ASSERT_TRUE((*host)->Dispatch({{6, 0}, "speech.say", {{"txt", 1}}, kNoTime}).ok());
    ASSERT_TRUE(sink.Wait(2));
    // The message's own virtual time, when given, wins over the current one.
    ASSERT_TRUE(
        (*host)
            ->Dispatch(
                {{7, 0}, "speech.say", {{"text", "Done."}, {"vtime", 61'005'000'000}}, kNoTime})
            .ok());
    ASSERT_TRUE(sink.Wait(3));
  }
  ASSERT_EQ(sink.completions.size(), 3u);
  EXPECT_EQ(sink.completions[2].vtime, 61'005'000'000);
  const Completion& c = sink.completions[0];
  EXPECT_EQ(c.request, (RequestId{5, 1}));
  EXPECT_EQ(c.outcome, Outcome::kOk);
  EXPECT_EQ(c.vtime, 3'250'000'000);
  EXPECT_EQ(c.source, "hrc.speech.console");
  EXPECT_EQ(sink.completions[1].outcome, Outcome::kFailure);
  EXPECT_NE(sink.completions[1].result["error"].get<std::string>().find("text"), std::string::npos);

  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(),
            "[t=3.250s] robot says: Please hold the leg.\n[t=61.005s] robot says: Done.\n");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hrc::host
