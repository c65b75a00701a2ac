// daemon/host/testdata/test_plugin.cc — a misbehaving-on-request plugin for
// plugin_host_test. Built twice (TP_PREFIX "a" → id test.a, "b" → test.b) so tests can
// check that one plugin cannot answer the other's requests. Actions <P>.<verb>:
//   echo         complete ok with the arguments
//   throw        throw std::runtime_error (the SDK logs it and returns HRC_E_INTERNAL)
//   fail         complete with HRC_OUTCOME_FAILURE {"error": "asked to fail"}
//   never        remember the request and never answer it
//   flush        answer every remembered request (late), then itself: {"rcs": [...]}
//   complete_id  answer request {seq, index} (not its own), then itself: {"rc": n}
//   hang         block in start_action until cancelled or 5 s pass
//   bad_json     complete with bytes that are not JSON
//   propose      propose event args.type with args.payload (or raw bytes args.raw),
//                then complete itself: {"rc": n}
//   common.ping  offered by both builds (routing tests)
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "hrc/plugin.hpp"

#ifndef TP_PREFIX
#error "TP_PREFIX must be defined"
#endif

namespace {

struct IdLess {
  bool operator()(const hrc_request_id& x, const hrc_request_id& y) const {
    return x.seq != y.seq ? x.seq < y.seq : x.index < y.index;
  }
};

class TestPlugin final : public hrc::sdk::Plugin {
 public:
  using Plugin::Plugin;

  void StartAction(const hrc::sdk::Request& r) override {
    const std::string verb(r.action.substr(r.action.find('.') + 1));
    const auto args = nlohmann::json::parse(r.args);
    const auto& h = host();
    if (verb == "echo" || verb == "ping") {
      h.Complete(r.id, HRC_OUTCOME_OK, r.args, h.Now());
    } else if (verb == "fail") {
      h.Fail(r.id, "asked to fail", h.Now());
    } else if (verb == "throw") {
      throw std::runtime_error("boom from " TP_PREFIX);
    } else if (verb == "never") {
      std::lock_guard<std::mutex> l(mu_);
      remembered_.push_back(r.id);
    } else if (verb == "flush") {
      std::vector<hrc_request_id> ids;
      {
        std::lock_guard<std::mutex> l(mu_);
        ids.swap(remembered_);
      }
      nlohmann::json rcs = nlohmann::json::array();
      for (const auto& id : ids)
        rcs.push_back(h.Complete(id, HRC_OUTCOME_OK, "{\"late\":true}", h.Now()));
      h.Complete(r.id, HRC_OUTCOME_OK, nlohmann::json{{"rcs", rcs}}.dump(), h.Now());
    } else if (verb == "complete_id") {
      hrc_request_id other{args.at("seq").get<uint64_t>(), args.at("index").get<uint32_t>(), 0};
      int rc = h.Complete(other, HRC_OUTCOME_OK, "{}", h.Now());
      h.Complete(r.id, HRC_OUTCOME_OK, nlohmann::json{{"rc", rc}}.dump(), h.Now());
    } else if (verb == "hang") {
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::seconds(5), [&] { return cancelled_.count(r.id) != 0; });
    } else if (verb == "bad_json") {
      h.Complete(r.id, HRC_OUTCOME_OK, "{not json", h.Now());
    } else if (verb == "propose") {
      std::string type = args.at("type").get<std::string>();
      std::string bytes = args.contains("raw")
                              ? args["raw"].get<std::string>()
                              : args.value("payload", nlohmann::json::object()).dump();
      int rc = h.Propose(type.c_str(), bytes, args.value("vtime", int64_t{0}));
      h.Complete(r.id, HRC_OUTCOME_OK, nlohmann::json{{"rc", rc}}.dump(), h.Now());
    } else {
      h.Fail(r.id, "unknown verb " + verb, h.Now());
    }
  }

  void Cancel(hrc_request_id id) override {
    std::lock_guard<std::mutex> l(mu_);
    cancelled_.insert(id);
    cv_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<hrc_request_id> remembered_;      // guarded by mu_
  std::set<hrc_request_id, IdLess> cancelled_;  // guarded by mu_
};

constexpr const char* kEvents[] = {"test.observed", nullptr};
constexpr const char* kActions[] = {TP_PREFIX ".echo",
                                    TP_PREFIX ".throw",
                                    TP_PREFIX ".fail",
                                    TP_PREFIX ".never",
                                    TP_PREFIX ".flush",
                                    TP_PREFIX ".complete_id",
                                    TP_PREFIX ".hang",
                                    TP_PREFIX ".bad_json",
                                    TP_PREFIX ".propose",
                                    "common.ping",
                                    nullptr};

}  // namespace

HRC_PLUGIN(TestPlugin, "test." TP_PREFIX, "1.2.3", HRC_KIND_PERCEPTION, kEvents, kActions,
           "plugin_host_test's configurable test plugin")
