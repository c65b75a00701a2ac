// daemon/host/plugin_host_test.cc — the plugin host against real .so files
// (daemon/host/testdata/), copied into a private temp directory with the mode each test
// needs: loading, refusals (ABI major, writable files), routing, failures made from
// exceptions / deadlines / hangs / malformed results, authority checks (declared event
// types, own request ids), discarded late results, and the world pass-through. ABI 1.1
// (docs/plugins.md, "ABI 1.1"): a 1.0 binary still loads and runs, extensions by id,
// instances of one library, init/deinit order, and streaming waits (hrc.streaming/1).
#include "daemon/host/plugin_host.h"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace hrc::host {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

class RecordingSink final : public HostSink {
 public:
  RecordingSink() = default;
  RecordingSink(const RecordingSink&) = delete;
  RecordingSink& operator=(const RecordingSink&) = delete;

  void OnProposal(Proposal p) override {
    std::lock_guard<std::mutex> l(mu_);
    proposals.push_back(std::move(p));
    cv_.notify_all();
  }
  void OnCompletion(Completion c) override {
    std::lock_guard<std::mutex> l(mu_);
    completions.push_back(std::move(c));
    cv_.notify_all();
  }
  void OnHostNotice(Notice n) override {
    std::lock_guard<std::mutex> l(mu_);
    notices.push_back(std::move(n));
    cv_.notify_all();
  }
  VTime NowVtime() const override { return now; }

  // Waits (wall clock, bounded) until pred holds under the lock.
  bool WaitFor(const std::function<bool()>& pred, milliseconds timeout = milliseconds(5000)) {
    std::unique_lock<std::mutex> l(mu_);
    return cv_.wait_for(l, timeout, pred);
  }
  std::optional<Completion> CompletionFor(RequestId id) {
    std::optional<Completion> out;
    WaitFor([&] {
      for (const auto& c : completions) {
        if (c.request == id) {
          out = c;
          return true;
        }
      }
      return false;
    });
    return out;
  }
  std::optional<Notice> NoticeOf(NoticeKind k, milliseconds timeout = milliseconds(5000)) {
    std::optional<Notice> out;
    WaitFor(
        [&] {
          for (const auto& n : notices) {
            if (n.kind == k) {
              out = n;
              return true;
            }
          }
          return false;
        },
        timeout);
    return out;
  }
  size_t CompletionCount(RequestId id) {
    std::lock_guard<std::mutex> l(mu_);
    size_t n = 0;
    for (const auto& c : completions) n += c.request == id;
    return n;
  }

  std::atomic<VTime> now{0};
  // Guarded by mu_ (read them only after WaitFor or once the host is gone).
  std::vector<Proposal> proposals;
  std::vector<Completion> completions;
  std::vector<Notice> notices;

 private:
  std::mutex mu_;
  std::condition_variable cv_;
};

// A private directory (mode 0700) holding copies of the test plugins.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "hrc_host_test.XXXXXX").string();
    char* d = ::mkdtemp(tmpl.data());
    HRC_DEMAND(d != nullptr);
    path_ = d;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  fs::path Copy(const char* from, const std::string& name, mode_t mode) {
    fs::path to = path_ / name;
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
    HRC_DEMAND(::chmod(to.c_str(), mode) == 0);
    return to;
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Polls `pred` (wall clock, bounded) for state the sink is not told about.
bool Eventually(const std::function<bool()>& pred) {
  for (int i = 0; i < 5000; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(milliseconds(1));
  }
  return pred();
}

HostOptions Opts(const TempDir& dir) {
  HostOptions o;
  o.plugin_dirs.push_back(dir.path());
  o.workers = 3;
  return o;
}

ActionRequest Req(uint64_t seq, std::string action, nlohmann::json args = nlohmann::json::object(),
                  VTime deadline = kNoTime) {
  return ActionRequest{RequestId{seq, 0}, std::move(action), std::move(args), deadline};
}

std::string Sha256sum(const fs::path& file) {
  std::string cmd = "sha256sum '" + file.string() + "'";
  FILE* f = ::popen(cmd.c_str(), "r");
  HRC_DEMAND(f != nullptr);
  char buf[65] = {};
  size_t n = std::fread(buf, 1, 64, f);
  ::pclose(f);
  return std::string(buf, n);
}

// sha256sum of `bytes`, written to a file in `dir`.
std::string Sha256sumOf(const TempDir& dir, const std::string& bytes) {
  const fs::path f = dir.path() / "bytes.txt";
  std::ofstream(f, std::ios::binary) << bytes;
  return Sha256sum(f);
}

TEST(PluginHost, LoadsGoodPluginListsItAndRunsAnAction) {
  TempDir dir;
  fs::path file = dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();

  auto list = (*host)->List();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].id, "test.a");
  EXPECT_EQ(list[0].version, "1.2.3");
  EXPECT_EQ(list[0].kind, "hrc.perception/1");
  EXPECT_EQ(list[0].file, fs::absolute(file).string());
  EXPECT_EQ(list[0].sha256, Sha256sum(file));
  EXPECT_EQ(list[0].health, "ok");
  EXPECT_EQ(list[0].abi_major, 1u);
  EXPECT_NE(std::find(list[0].actions.begin(), list[0].actions.end(), "a.echo"),
            list[0].actions.end());
  EXPECT_EQ(list[0].event_types, std::vector<std::string>{"test.observed"});
  auto loaded = sink.NoticeOf(NoticeKind::kLoaded);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->detail["sha256"], Sha256sum(file));

  sink.now = 1234;
  ASSERT_TRUE((*host)->Dispatch(Req(10, "a.echo", {{"x", 1}})).ok());
  auto c = sink.CompletionFor({10, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kOk);
  EXPECT_EQ(c->source, "test.a");
  EXPECT_EQ(c->action, "a.echo");
  EXPECT_EQ(c->result, (nlohmann::json{{"x", 1}}));
  EXPECT_EQ(c->vtime, 1234);
  EXPECT_FALSE(c->by_host);
  EXPECT_EQ((*host)->pending(), 0u);
}

TEST(PluginHost, RefusesAnotherAbiMajorNamingFileAndBothVersions) {
  TempDir dir;
  fs::path file = dir.Copy(HRC_TP_ABI2, "future.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_FALSE(host.ok());
  const std::string m = host.status().message();
  EXPECT_EQ(host.status().code(), Code::kFailedPrecondition);
  EXPECT_NE(m.find(fs::absolute(file).string()), std::string::npos) << m;
  EXPECT_NE(m.find("ABI 2.3"), std::string::npos) << m;
  EXPECT_NE(m.find("ABI " + std::to_string(HRC_ABI_MAJOR) + "." + std::to_string(HRC_ABI_MINOR)),
            std::string::npos)
      << m;
}

TEST(PluginHost, RefusesFilesWritableByOthersOrGroup) {
  for (mode_t mode : {mode_t{0777}, mode_t{0666}, mode_t{0775}}) {
    TempDir dir;
    fs::path file = dir.Copy(HRC_TP_A, "a.so", mode);
    RecordingSink sink;
    auto host = PluginHost::Create(Opts(dir), &sink);
    ASSERT_FALSE(host.ok()) << std::oct << mode;
    const std::string m = host.status().message();
    char want[8];
    std::snprintf(want, sizeof want, "%04o", static_cast<unsigned>(mode));
    EXPECT_NE(m.find(file.string()), std::string::npos) << m;
    EXPECT_NE(m.find(want), std::string::npos) << m;
    EXPECT_NE(m.find("chmod go-w"), std::string::npos) << m;
    EXPECT_TRUE(sink.notices.empty());  // nothing was loaded
  }
}

TEST(PluginHost, RoutesByLongestPrefixAndRefusesAmbiguity) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  dir.Copy(HRC_TP_B, "b.so", 0755);
  {
    RecordingSink sink;
    auto host = PluginHost::Create(Opts(dir), &sink);
    ASSERT_FALSE(host.ok());  // both offer common.ping and no route names one
    EXPECT_NE(host.status().message().find("common.ping"), std::string::npos);
  }
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.routes = {{"common.", "test.a"}, {"common.ping", "test.b"}, {"b.*", "test.b"}};
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  EXPECT_EQ(*(*host)->Route("common.ping"), "test.b");  // exact beats prefix
  EXPECT_EQ(*(*host)->Route("a.echo"), "test.a");
  EXPECT_EQ(*(*host)->Route("b.echo"), "test.b");
  EXPECT_EQ((*host)->Route("nobody.offers").status().code(), Code::kNotFound);
  ASSERT_TRUE((*host)->Dispatch(Req(1, "common.ping")).ok());
  EXPECT_EQ(sink.CompletionFor({1, 0})->source, "test.b");
  EXPECT_EQ((*host)->Dispatch(Req(2, "nobody.offers")).code(), Code::kNotFound);
  EXPECT_EQ((*host)->Dispatch(Req(1, "a.echo")).code(), Code::kInvalidArgument);  // reused id

  HostOptions bad = Opts(dir);
  bad.routes = {{"common.ping", "test.missing"}};
  EXPECT_EQ(PluginHost::Create(bad, &sink).status().code(), Code::kNotFound);
}

TEST(PluginHost, ThrowingActionBecomesFailureCompletion) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  EXPECT_EQ((*host)->List()[0].health, "ok");
  ASSERT_TRUE((*host)->Dispatch(Req(3, "a.throw")).ok());
  auto c = sink.CompletionFor({3, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kFailure);
  EXPECT_EQ(c->action, "a.throw");
  // Issue 9, defect 11: the failure names the plugin, the action, the request and what().
  const std::string e = c->result["error"].get<std::string>();
  EXPECT_NE(e.find("test.a"), std::string::npos) << e;
  EXPECT_NE(e.find("a.throw"), std::string::npos) << e;
  EXPECT_NE(e.find("3.0"), std::string::npos) << e;
  EXPECT_NE(e.find("boom from a"), std::string::npos) << e;
  EXPECT_EQ(sink.CompletionCount({3, 0}), 1u);
  // ... and counts in the plugin's health.
  auto info = (*host)->List()[0];
  EXPECT_EQ(info.health, "degraded");
  EXPECT_EQ(info.failures, 1);
  EXPECT_EQ(info.errors, 1);
  EXPECT_EQ(info.ToJson()["health"], "degraded");
  EXPECT_EQ(info.ToJson()["errors"], 1);
}

TEST(PluginHost, PluginReportedFailuresAreCountedButLeaveHealthOk) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(3, "a.fail")).ok());
  auto c = sink.CompletionFor({3, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kFailure);
  EXPECT_FALSE(c->by_host);
  auto info = (*host)->List()[0];
  EXPECT_EQ(info.failures, 1);
  EXPECT_EQ(info.errors, 0);
  EXPECT_EQ(info.health, "ok");  // an answer "it failed" is not a broken plugin
}

// Issue 9, defect 12: a request the plugin accepted and never answers is reported by the
// watchdog as a hang (it stays pending), shows in the plugin's in-flight list, counts
// towards disabling, and a late answer is still taken.
TEST(PluginHost, WatchdogReportsAnAcceptedRequestThatIsNeverAnswered) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.hang_timeout = milliseconds(100);
  o.watchdog_period = milliseconds(10);
  o.max_hangs = 2;
  o.routes["a."] = "test.a";
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(30, "a.never", {}, 5000)).ok());
  auto hang = sink.NoticeOf(NoticeKind::kHang);
  ASSERT_TRUE(hang);
  EXPECT_EQ(hang->plugin_id, "test.a");
  EXPECT_EQ(hang->request, (RequestId{30, 0}));
  EXPECT_EQ(hang->detail["action"], "a.never");
  EXPECT_STREQ(NoticeKindName(NoticeKind::kHang), "hang");
  EXPECT_EQ((*host)->pending(), 1u);  // not failed: its virtual deadline still applies
  EXPECT_EQ((*host)->starts_in_flight(), 0u);
  auto info = (*host)->List()[0];
  EXPECT_EQ(info.health, "unhealthy");
  EXPECT_EQ(info.hangs, 1);
  EXPECT_EQ(info.in_flight, 1u);
  EXPECT_EQ(info.in_flight_hung, 1u);
  EXPECT_EQ(info.in_flight_oldest, "30.0");
  ASSERT_EQ(info.in_flight_requests.size(), 1u);
  EXPECT_EQ(info.in_flight_requests[0]["id"], "30.0");
  EXPECT_EQ(info.in_flight_requests[0]["action"], "a.never");
  EXPECT_EQ(info.in_flight_requests[0]["hung"], true);
  EXPECT_EQ(info.in_flight_requests[0]["deadline_vtime_ns"], 5000);
  EXPECT_EQ(info.routes, std::vector<std::string>{"a."});
  EXPECT_NE(std::find(info.serves.begin(), info.serves.end(), "a.never"), info.serves.end());
  EXPECT_EQ(info.ToJson()["in_flight"]["count"], 1);
  EXPECT_EQ(sink.CompletionCount({30, 0}), 0u);

  // A second one disables the plugin (max_hangs 2).
  ASSERT_TRUE((*host)->Dispatch(Req(31, "a.never")).ok());
  ASSERT_TRUE(sink.NoticeOf(NoticeKind::kDisabled));
  EXPECT_EQ((*host)->List()[0].health, "disabled");
  EXPECT_EQ((*host)->List()[0].hangs, 2);
  // The deadline still fails it in virtual time, once.
  EXPECT_EQ((*host)->ExpireDeadlines(5000), 1u);
  auto c = sink.CompletionFor({30, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kTimeout);
  EXPECT_EQ((*host)->List()[0].in_flight, 1u);  // 31.0, no deadline
}

TEST(PluginHost, MissedDeadlineFailsAndLateResultIsDiscarded) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(4, "a.never", {}, 1000)).ok());
  ASSERT_TRUE(Eventually([&] { return (*host)->starts_in_flight() == 0; }));
  EXPECT_EQ((*host)->NextDeadline(), 1000);
  EXPECT_EQ((*host)->ExpireDeadlines(999), 0u);
  EXPECT_EQ((*host)->pending(), 1u);
  EXPECT_EQ((*host)->ExpireDeadlines(1000), 1u);
  auto c = sink.CompletionFor({4, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kTimeout);
  EXPECT_TRUE(c->by_host);
  EXPECT_EQ(c->vtime, 1000);
  EXPECT_NE(c->result["error"].get<std::string>().find("deadline"), std::string::npos);
  EXPECT_EQ((*host)->NextDeadline(), kNoTime);

  // The plugin answers late: discarded, reported, and the plugin is told NOT_FOUND.
  ASSERT_TRUE((*host)->Dispatch(Req(5, "a.flush")).ok());
  auto f = sink.CompletionFor({5, 0});
  ASSERT_TRUE(f);
  EXPECT_EQ(f->result["rcs"], (nlohmann::json{HRC_E_NOT_FOUND}));
  auto d = sink.NoticeOf(NoticeKind::kDiscarded);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->request, (RequestId{4, 0}));
  EXPECT_EQ(d->detail["reason"], "expired");
  EXPECT_EQ(sink.CompletionCount({4, 0}), 1u);  // exactly one completion
  EXPECT_EQ((*host)->FailRequest({4, 0}, Outcome::kTimeout, "again", 0).code(), Code::kNotFound);
}

TEST(PluginHost, UnknownRequestIdResultIsDiscardedAndReported) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(6, "a.complete_id", {{"seq", 999}, {"index", 3}})).ok());
  auto c = sink.CompletionFor({6, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->result["rc"], HRC_E_NOT_FOUND);
  auto d = sink.NoticeOf(NoticeKind::kDiscarded);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->request, (RequestId{999, 3}));
  EXPECT_EQ(d->detail["reason"], "unknown");
  EXPECT_NE(d->message.find("999.3"), std::string::npos);
  EXPECT_EQ(sink.CompletionCount({999, 3}), 0u);
}

TEST(PluginHost, ResultForAnotherPluginsRequestIsRefused) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  dir.Copy(HRC_TP_B, "b.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.routes = {{"common.ping", "test.a"}};
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  ASSERT_TRUE((*host)->Dispatch(Req(7, "b.never")).ok());
  ASSERT_TRUE((*host)->Dispatch(Req(8, "a.complete_id", {{"seq", 7}, {"index", 0}})).ok());
  auto c = sink.CompletionFor({8, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->result["rc"], HRC_E_PERMISSION);
  auto r = sink.NoticeOf(NoticeKind::kRefused);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->plugin_id, "test.a");
  EXPECT_EQ(r->detail["owner"], "test.b");
  EXPECT_EQ(sink.CompletionCount({7, 0}), 0u);  // b's request is still b's, still pending
  EXPECT_EQ((*host)->pending(), 1u);
}

TEST(PluginHost, UndeclaredEventTypeIsRefusedAndSourceIsStamped) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(9, "a.propose", {{"type", "test.other"}})).ok());
  EXPECT_EQ(sink.CompletionFor({9, 0})->result["rc"], HRC_E_PERMISSION);
  auto r = sink.NoticeOf(NoticeKind::kRefused);
  ASSERT_TRUE(r);
  EXPECT_NE(r->message.find("test.other"), std::string::npos);

  ASSERT_TRUE(
      (*host)->Dispatch(Req(10, "a.propose", {{"type", "test.observed"}, {"raw", "[1,2"}})).ok());
  EXPECT_EQ(sink.CompletionFor({10, 0})->result["rc"], HRC_E_INVALID_ARGUMENT);

  ASSERT_TRUE((*host)
                  ->Dispatch(Req(
                      11, "a.propose",
                      {{"type", "test.observed"}, {"payload", {{"hand", "left"}}}, {"vtime", 77}}))
                  .ok());
  EXPECT_EQ(sink.CompletionFor({11, 0})->result["rc"], HRC_OK);
  ASSERT_EQ(sink.proposals.size(), 1u);
  EXPECT_EQ(sink.proposals[0].source, "test.a");
  EXPECT_EQ(sink.proposals[0].event_type, "test.observed");
  EXPECT_EQ(sink.proposals[0].payload, (nlohmann::json{{"hand", "left"}}));
  EXPECT_EQ(sink.proposals[0].vtime, 77);
}

TEST(PluginHost, MalformedResultBecomesFailure) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok());
  ASSERT_TRUE((*host)->Dispatch(Req(12, "a.bad_json")).ok());
  auto c = sink.CompletionFor({12, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kFailure);
  EXPECT_TRUE(c->by_host);
  EXPECT_NE(c->result["error"].get<std::string>().find("malformed"), std::string::npos);
  EXPECT_TRUE(sink.NoticeOf(NoticeKind::kMalformed));
}

TEST(PluginHost, WatchdogMarksHungPluginAndStopsDispatchAfterMaxHangs) {
  TempDir dir;
  dir.Copy(HRC_TP_A, "a.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.hang_timeout = milliseconds(100);
  o.watchdog_period = milliseconds(10);
  o.max_hangs = 2;
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok());

  ASSERT_TRUE((*host)->Dispatch(Req(20, "a.hang")).ok());
  auto c1 = sink.CompletionFor({20, 0});
  ASSERT_TRUE(c1);
  EXPECT_EQ(c1->outcome, Outcome::kFailure);
  EXPECT_TRUE(c1->by_host);
  EXPECT_NE(c1->result["error"].get<std::string>().find("hung"), std::string::npos);
  ASSERT_TRUE(sink.NoticeOf(NoticeKind::kUnhealthy));
  EXPECT_EQ((*host)->List()[0].health, "unhealthy");
  EXPECT_EQ((*host)->List()[0].hangs, 1);
  EXPECT_EQ((*host)->starts_in_flight(), 0u);  // a hung start no longer blocks quiescence

  // Still dispatched to while unhealthy.
  ASSERT_TRUE((*host)->Dispatch(Req(21, "a.echo")).ok());
  EXPECT_EQ(sink.CompletionFor({21, 0})->outcome, Outcome::kOk);

  ASSERT_TRUE((*host)->Dispatch(Req(22, "a.hang")).ok());
  auto dis = sink.NoticeOf(NoticeKind::kDisabled);
  ASSERT_TRUE(dis);
  EXPECT_EQ(dis->plugin_id, "test.a");
  ASSERT_TRUE(sink.CompletionFor({22, 0}));
  EXPECT_EQ((*host)->List()[0].health, "disabled");

  // Disabled: an action that would succeed now fails at once, made by the host.
  ASSERT_TRUE((*host)->Dispatch(Req(23, "a.echo")).ok());
  auto c3 = sink.CompletionFor({23, 0});
  ASSERT_TRUE(c3);
  EXPECT_EQ(c3->outcome, Outcome::kFailure);
  EXPECT_TRUE(c3->by_host);
  EXPECT_NE(c3->result["error"].get<std::string>().find("disabled"), std::string::npos);
}

// Every hook of a world, its start_action and its destroy run on the world's own thread
// (named "w:" + its id), never on the caller's: the caller waits, so what the hook proposed
// is queued when the call returns (docs/architecture.md, "Threads of hrcd").
TEST(PluginHost, WorldHooksRunOnTheWorldsOwnThread) {
  TempDir dir;
  dir.Copy(HRC_TP_WORLD, "world.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  ASSERT_EQ((*host)->Worlds(), std::vector<std::string>{"test.world"});
  EXPECT_EQ((*host)->Deliver("no.such", {}).code(), Code::kNotFound);

  ASSERT_TRUE((*host)->Resume("test.world", 100, nlohmann::json::array({1, 2, 3})).ok());
  sink.now = 100;
  ASSERT_TRUE((*host)->Dispatch(Req(30, "w.wait", {{"delay", 400}})).ok());
  // Synchronous start: scheduled already, nothing in flight, nothing answered yet.
  EXPECT_EQ((*host)->starts_in_flight(), 0u);
  EXPECT_EQ(sink.CompletionCount({30, 0}), 0u);
  ASSERT_TRUE((*host)->Deliver("test.world", {{"tick_at", 300}}).ok());
  EXPECT_EQ(*(*host)->NextTime("test.world"), std::optional<VTime>(300));
  ASSERT_TRUE((*host)->Advance("test.world", 300).ok());
  ASSERT_EQ(sink.proposals.size(), 1u);
  EXPECT_EQ(sink.proposals[0].event_type, "test.tick");
  EXPECT_EQ(sink.proposals[0].vtime, 300);
  EXPECT_EQ(sink.proposals[0].source, "test.world");
  EXPECT_EQ(*(*host)->NextTime("test.world"), std::optional<VTime>(500));
  ASSERT_TRUE((*host)->Advance("test.world", 500).ok());
  EXPECT_EQ(sink.CompletionFor({30, 0})->vtime, 500);
  EXPECT_EQ(*(*host)->NextTime("test.world"), std::optional<VTime>());

  ASSERT_TRUE((*host)->Dispatch(Req(31, "w.state")).ok());
  auto s = sink.CompletionFor({31, 0});
  ASSERT_TRUE(s);
  EXPECT_EQ(s->result["delivered"], 1);
  EXPECT_EQ(s->result["resumed_last"], 100);
  EXPECT_EQ(s->result["resumed_events"], 3);
  char caller[16] = {0};
  pthread_getname_np(pthread_self(), caller, sizeof caller);
  ASSERT_NE(std::string(caller), "w:test.world");
  const nlohmann::json want = {{"advance", "w:test.world"},
                               {"deliver", "w:test.world"},
                               {"next_time", "w:test.world"},
                               {"resume", "w:test.world"},
                               {"start_action", "w:test.world"}};
  EXPECT_EQ(s->result["threads"], want);
}

// The worlds of one cell step at once: AdvanceWorlds calls every world's advance, each on
// its own thread, and returns when all have returned. Two instances of the test world meet
// inside advance only if both are in it together (one after the other, the first waits
// 10 s in vain and says met = false).
TEST(PluginHost, WorldsAdvanceInParallel) {
  TempDir dir;
  dir.Copy(HRC_TP_WORLD, "world.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.plugin_config["w.one"] = {{"instance_of", "test.world"}};
  o.plugin_config["w.two"] = {{"instance_of", "test.world"}};
  o.routes = {{"w.state", "w.one"}, {"w.wait", "w.one"}};
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  const std::vector<std::string> worlds{"w.one", "w.two"};
  ASSERT_EQ((*host)->Worlds(), worlds);
  ASSERT_TRUE((*host)->DeliverWorlds(worlds, {{"rendezvous", 2}, {"tick_at", 50}}).ok());
  ASSERT_TRUE((*host)->AdvanceWorlds(worlds, 50).ok());
  // Both proposed before AdvanceWorlds returned.
  ASSERT_EQ(sink.proposals.size(), 2u);
  for (const std::string& w : worlds) {
    EXPECT_EQ(std::count_if(sink.proposals.begin(), sink.proposals.end(),
                            [&](const auto& p) { return p.source == w; }),
              1)
        << w;
  }
  sink.now = 50;
  ASSERT_TRUE((*host)->Dispatch(Req(40, "w.state")).ok());
  auto s = sink.CompletionFor({40, 0});
  ASSERT_TRUE(s);
  EXPECT_EQ(s->source, "w.one");
  EXPECT_EQ(s->result["met"], true);
  EXPECT_EQ(s->result["threads"]["advance"], "w:w.one");
}

// ABI 1.1 keeps 1.0 binaries: a plugin whose structs have the frozen 1.0 sizes (48-byte
// instance, 72-byte descriptor, each followed by a poison pointer where 1.1 appended
// fields) loads, reports ABI 1.0, runs an action, and is never asked for an extension.
TEST(PluginHost, Abi10BinaryLoadsAndRunsUnderAbi11) {
  TempDir dir;
  dir.Copy(HRC_TP_ABI10, "v10.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  auto list = (*host)->List();
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(list[0].id, "test.v10");
  EXPECT_EQ(list[0].abi_major, 1u);
  EXPECT_EQ(list[0].abi_minor, 0u);
  EXPECT_EQ(list[0].ToJson()["abi"], "1.0");
  sink.now = 77;
  ASSERT_TRUE((*host)->Dispatch(Req(1, "v10.echo", {{"k", "v"}})).ok());
  auto c = sink.CompletionFor({1, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kOk);
  EXPECT_EQ(c->result, (nlohmann::json{{"k", "v"}}));
  EXPECT_EQ(c->vtime, 77);
  // The host hands it a 1.1 hrc_host (a 1.0 reader reads only its first 80 bytes).
  ASSERT_TRUE((*host)->Dispatch(Req(2, "v10.size")).ok());
  auto s = sink.CompletionFor({2, 0});
  ASSERT_TRUE(s);
  EXPECT_EQ(s->result["host_size"], sizeof(hrc_host));
  // Its instance ends before get_extension: the host must not read the poison there.
  EXPECT_EQ((*host)->PluginExtension("test.v10", HRC_EXT_CLOCK), nullptr);
}

// A 1.0 descriptor makes one instance (its max_instances is not there to read: the poison
// after it says 7).
TEST(PluginHost, Abi10LibraryRefusesTwoInstances) {
  TempDir dir;
  dir.Copy(HRC_TP_ABI10, "v10.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.plugin_config["v.one"] = {{"instance_of", "test.v10"}};
  o.plugin_config["v.two"] = {{"instance_of", "test.v10"}};
  auto host = PluginHost::Create(o, &sink);
  ASSERT_FALSE(host.ok());
  const std::string m = host.status().message();
  EXPECT_NE(m.find("at most 1 instance"), std::string::npos) << m;
  EXPECT_NE(m.find("v.one, v.two"), std::string::npos) << m;
  // One renamed instance of a 1.0 library is fine.
  o.plugin_config.erase("v.two");
  auto one = PluginHost::Create(o, &sink);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  ASSERT_EQ((*one)->List().size(), 1u);
  EXPECT_EQ((*one)->List()[0].id, "v.one");
  EXPECT_EQ((*one)->List()[0].instance_of, "test.v10");
}

// Extensions are found by id with a revision; an unknown id (or revision) is NULL, on both
// sides.
TEST(PluginHost, ExtensionsByIdAndNullForUnknown) {
  TempDir dir;
  dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  ASSERT_EQ((*host)->List()[0].abi_minor, 1u);
  struct Hello {
    size_t size;
    uint32_t magic;
  };
  const auto* hello =
      static_cast<const Hello*>((*host)->PluginExtension("test.ext", "test.ext-hello/1"));
  ASSERT_NE(hello, nullptr);
  EXPECT_EQ(hello->magic, 0x1234u);
  EXPECT_EQ((*host)->PluginExtension("test.ext", "test.ext-hello/2"), nullptr);
  EXPECT_EQ((*host)->PluginExtension("test.ext", "no.such/1"), nullptr);
  EXPECT_NE((*host)->PluginExtension("test.ext", HRC_EXT_CLOCK), nullptr);  // from the SDK
  EXPECT_EQ((*host)->PluginExtension("no.such.plugin", HRC_EXT_CLOCK), nullptr);
  // The plugin asks the host.
  ASSERT_TRUE((*host)->Dispatch(Req(1, "ext.host_ext")).ok());
  auto c = sink.CompletionFor({1, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->result,
            (nlohmann::json{
                {"info", true}, {"streaming", true}, {"unknown", false}, {"streaming_2", false}}));
}

// hrc.cell/1 serves HostOptions::cell_json and its SHA-256 to every instance; a host
// given no description offers no hrc.cell/1 (the plugin then behaves as under an older
// host, docs/plugins.md "The cell description").
TEST(PluginHost, CellExtensionServesTheGivenDescription) {
  TempDir dir;
  dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  {
    RecordingSink sink;
    HostOptions o = Opts(dir);
    o.cell_json = R"({"name":"t","tasks":[]})";
    auto host = PluginHost::Create(o, &sink);
    ASSERT_TRUE(host.ok()) << host.status().ToString();
    ASSERT_TRUE((*host)->Dispatch(Req(1, "ext.cell")).ok());
    auto c = sink.CompletionFor({1, 0});
    ASSERT_TRUE(c);
    EXPECT_EQ(c->result["offered"], true);
    EXPECT_EQ(c->result["description"], nlohmann::json::parse(o.cell_json));
    EXPECT_EQ(c->result["sha256"], Sha256sumOf(dir, o.cell_json));
  }
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  ASSERT_TRUE((*host)->Dispatch(Req(1, "ext.cell")).ok());
  auto c = sink.CompletionFor({1, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->result["offered"], false);
  EXPECT_EQ(c->result["sha256"], "");
}

// Two instances of one library with their own ids and config sections answer their own
// actions; init runs once before the first create, deinit once after the last destroy.
TEST(PluginHost, TwoInstancesOfOneLibraryAndInitDeinitOrder) {
  TempDir dir;
  fs::path so = dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  const fs::path trace = dir.path() / "trace.txt";
  ::setenv("HRC_TEST_EXT_TRACE", trace.c_str(), 1);
  {
    RecordingSink sink;
    HostOptions o = Opts(dir);
    o.plugin_config["camera.left"] = {{"instance_of", "test.ext"}, {"side", "left"}};
    o.plugin_config["camera.right"] = {{"instance_of", "test.ext"}, {"side", "right"}};
    o.routes["ext.who"] = "camera.right";
    o.routes["ext."] = "camera.left";
    o.routes["perception."] = "camera.left";
    auto host = PluginHost::Create(o, &sink);
    ASSERT_TRUE(host.ok()) << host.status().ToString();
    auto list = (*host)->List();
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0].id, "camera.left");
    EXPECT_EQ(list[1].id, "camera.right");
    EXPECT_EQ(list[0].instance_of, "test.ext");
    EXPECT_EQ(list[1].ToJson()["instance_of"], "test.ext");
    EXPECT_EQ(list[0].sha256, list[1].sha256);
    ASSERT_TRUE((*host)->Dispatch(Req(1, "ext.who")).ok());
    auto c = sink.CompletionFor({1, 0});
    ASSERT_TRUE(c);
    EXPECT_EQ(c->source, "camera.right");
    EXPECT_EQ(c->result["instance"], "camera.right");
    EXPECT_EQ(c->result["library"], "test.ext");
    EXPECT_EQ(c->result["config"], (nlohmann::json{{"side", "right"}}));  // instance_of removed
    // The other instance, by another route, answers with its own section.
    auto* h = host->get();
    ASSERT_TRUE(h->Route("ext.host_ext").ok());
    EXPECT_EQ(*h->Route("ext.host_ext"), "camera.left");
  }
  ::unsetenv("HRC_TEST_EXT_TRACE");
  std::ifstream in(trace);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), "init " + fs::absolute(so).string() +
                          "\ncreate camera.left\ncreate camera.right\ndestroy camera.right\n"
                          "destroy camera.left\ndeinit\n");
}

TEST(PluginHost, InstanceOfAnUnknownLibraryOrTooManyIsRefused) {
  TempDir dir;
  dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.plugin_config["cam"] = {{"instance_of", "test.nope"}};
  auto h = PluginHost::Create(o, &sink);
  ASSERT_FALSE(h.ok());
  EXPECT_NE(h.status().message().find("config section of plugin 'cam': instance_of \"test.nope\""),
            std::string::npos)
      << h.status().ToString();
  o.plugin_config.clear();
  for (int i = 0; i < 5; ++i)
    o.plugin_config["c" + std::to_string(i)] = {{"instance_of", "test.ext"}};
  auto v = PluginHost::Validate(o);
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.status().message().find("at most 4 instance"), std::string::npos)
      << v.status().ToString();
}

// hrc.streaming/1: a request that waits on the world is not waited for; each advance
// calls the plugin's hrc.clock/1 once and the request is in flight again until it waits
// again or completes. A wait until T is a wake time. A waiting request past its deadline
// is ended at the advance (deadline_expired) and the plugin cancelled.
TEST(PluginHost, StreamingWaitAdvanceAndDeadline) {
  TempDir dir;
  dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  RecordingSink sink;
  HostOptions o = Opts(dir);
  o.plugin_config["test.ext"] = {{"period_ns", 50}};  // frames at multiples of 50
  auto host = PluginHost::Create(o, &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  PluginHost& h = **host;
  ASSERT_TRUE(h.Dispatch(Req(1, "perception.watch_ticks", {{"ticks", 3}})).ok());
  ASSERT_TRUE(Eventually([&] { return h.Waiting() == std::vector<RequestId>{{1, 0}}; }));
  EXPECT_EQ(h.NextWake(), kNoTime);  // waits on the world, not on a time
  ASSERT_TRUE(h.Dispatch(Req(2, "perception.wait_until", {{"until", 250}})).ok());
  ASSERT_TRUE(
      h.Dispatch(Req(3, "perception.watch_ticks", {{"ticks", 100}}, /*deadline=*/150)).ok());
  ASSERT_TRUE(Eventually([&] { return h.Waiting().size() == 3; }));
  EXPECT_EQ(h.NextWake(), 250);

  sink.now = 100;
  EXPECT_EQ(h.AdvanceClock(100), 1u);  // one instance called
  // watch_ticks waited again (2 left); wait_until 250 is still waiting, untouched.
  EXPECT_EQ(h.Waiting().size(), 3u);
  EXPECT_EQ(sink.CompletionCount({1, 0}), 0u);

  sink.now = 200;
  EXPECT_EQ(h.AdvanceClock(200), 1u);
  auto late = sink.CompletionFor({3, 0});
  ASSERT_TRUE(late);  // deadline 150 passed while it waited
  EXPECT_EQ(late->outcome, Outcome::kTimeout);
  EXPECT_TRUE(late->deadline_expired);
  EXPECT_EQ(late->vtime, 150);
  EXPECT_EQ(h.Waiting(), (std::vector<RequestId>{{1, 0}, {2, 0}}));

  sink.now = 250;
  EXPECT_EQ(h.AdvanceClock(250), 1u);
  auto done = sink.CompletionFor({1, 0});
  ASSERT_TRUE(done);
  EXPECT_EQ(done->result, (nlohmann::json{{"ticks", 3}, {"at", 250}}));
  auto until = sink.CompletionFor({2, 0});
  ASSERT_TRUE(until);
  EXPECT_EQ(until->result["at"], 250);
  EXPECT_TRUE(h.Waiting().empty());
  EXPECT_EQ(h.pending(), 0u);
  EXPECT_EQ(h.AdvanceClock(300), 0u);  // nobody waits: nobody is called
}

TEST(PluginHost, StreamingWaitRefusals) {
  TempDir dir;
  dir.Copy(HRC_TP_EXT, "ext.so", 0755);
  RecordingSink sink;
  auto host = PluginHost::Create(Opts(dir), &sink);
  ASSERT_TRUE(host.ok()) << host.status().ToString();
  sink.now = 500;
  // until not later than now: HRC_E_INVALID_ARGUMENT, which the test plugin turns into a
  // failure naming the code.
  ASSERT_TRUE((*host)->Dispatch(Req(1, "perception.wait_until", {{"until", 500}})).ok());
  auto c = sink.CompletionFor({1, 0});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->outcome, Outcome::kFailure);
  EXPECT_EQ(c->result["error"], "wait returned " + std::to_string(HRC_E_INVALID_ARGUMENT));
  EXPECT_TRUE((*host)->Waiting().empty());
}

}  // namespace
}  // namespace hrc::host
