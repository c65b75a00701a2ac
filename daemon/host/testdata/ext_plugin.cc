// daemon/host/testdata/ext_plugin.cc — an ABI 1.1 plugin (library id test.ext, up to 4
// instances) for the tests of extensions, instances, init/deinit and streaming actions
// (docs/plugins.md, "ABI 1.1", "Streaming actions"). Actions:
//   ext.who          ok {"instance", "library", "config"}: who the host says it is
//   ext.host_ext     ok {"info", "streaming", "unknown"}: which host extensions are there
//   ext.cell         ok {"offered", "description", "sha256"}: what hrc.cell/1 serves
//   perception.watch_ticks {ticks: N}
//                    waits on the world (hrc.streaming/1, until none) and answers ok
//                    {"ticks": N, "at": t} at the N-th frame time it hears of: an advance
//                    to a multiple of `period_ns` (config; default 33,333,333 ns, a 30 Hz
//                    camera), so other advances (a deadline timer) do not count
//   perception.wait_until {until: T}
//                    waits until virtual time T and answers ok {"at": t}
// It offers the extension "test.ext-hello/1" (a struct with magic 0x1234) and, through
// the SDK, hrc.clock/1. With HRC_TEST_EXT_TRACE set to a file, it appends one line per
// init / create / destroy / deinit, so a test can check their order.
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "hrc/plugin.hpp"

namespace {

struct Hello {
  size_t size;
  uint32_t magic;
};
const Hello kHello = {sizeof(Hello), 0x1234};

void Trace(const std::string& line) {
  const char* f = std::getenv("HRC_TEST_EXT_TRACE");
  if (f == nullptr || *f == '\0') return;
  if (FILE* out = std::fopen(f, "a")) {
    std::fprintf(out, "%s\n", line.c_str());
    std::fclose(out);
  }
}

struct IdLess {
  bool operator()(const hrc_request_id& x, const hrc_request_id& y) const {
    return x.seq != y.seq ? x.seq < y.seq : x.index < y.index;
  }
};

class Ext final : public hrc::sdk::Plugin {
 public:
  static constexpr uint32_t kMaxInstances = 4;
  static hrc_status Init(const char* path) {
    Trace(std::string("init ") + (path ? path : "(null)"));
    return HRC_OK;
  }
  static void Deinit() { Trace("deinit"); }

  explicit Ext(const hrc_host* h)
      : Plugin(h),
        period_(nlohmann::json::parse(host().Config()).value("period_ns", int64_t{33333333})) {
    Trace("create " + Id());
  }
  ~Ext() override { Trace("destroy " + Id()); }

  void StartAction(const hrc::sdk::Request& r) override {
    const auto args = nlohmann::json::parse(r.args);
    const auto& h = host();
    if (r.action == "ext.who") {
      const hrc_host_info* i = h.Info();
      nlohmann::json j{{"instance", i ? i->instance_id : ""},
                       {"library", i ? i->library_id : ""},
                       {"config", nlohmann::json::parse(h.Config())}};
      h.Complete(r.id, HRC_OUTCOME_OK, j.dump(), h.Now());
    } else if (r.action == "ext.cell") {
      std::string_view desc;
      const bool offered = h.CellDescription(&desc);
      const auto* c = h.Extension<hrc_host_cell>(HRC_EXT_CELL);
      nlohmann::json j{{"offered", offered},
                       {"description", offered ? nlohmann::json::parse(desc) : nlohmann::json()},
                       {"sha256", c != nullptr ? c->sha256(h.ctx()) : ""}};
      h.Complete(r.id, HRC_OUTCOME_OK, j.dump(), h.Now());
    } else if (r.action == "ext.host_ext") {
      nlohmann::json j{{"info", h.RawExtension(HRC_EXT_HOST_INFO) != nullptr},
                       {"streaming", h.RawExtension(HRC_EXT_STREAMING) != nullptr},
                       {"unknown", h.RawExtension("hrc.no-such-thing/1") != nullptr},
                       {"streaming_2", h.RawExtension("hrc.streaming/2") != nullptr}};
      h.Complete(r.id, HRC_OUTCOME_OK, j.dump(), h.Now());
    } else if (r.action == "perception.watch_ticks") {
      const int n = args.value("ticks", 1);
      {
        std::lock_guard<std::mutex> l(mu_);
        watch_[r.id] = Watch{n, n};
      }
      hrc_status s = h.Wait(r.id);
      if (s != HRC_OK) h.Fail(r.id, "wait returned " + std::to_string(s), h.Now());
    } else if (r.action == "perception.wait_until") {
      {
        std::lock_guard<std::mutex> l(mu_);
        until_[r.id] = args.at("until").get<hrc_vtime>();
      }
      hrc_status s = h.Wait(r.id, args.at("until").get<hrc_vtime>());
      if (s != HRC_OK) h.Fail(r.id, "wait returned " + std::to_string(s), h.Now());
    } else {
      h.Fail(r.id, "unknown action " + std::string(r.action), h.Now());
    }
  }

  void Cancel(hrc_request_id id) override {
    std::lock_guard<std::mutex> l(mu_);
    watch_.erase(id);
    until_.erase(id);
  }

  // Called by the host once per advance of virtual time while a wait of ours is over.
  void Advanced(hrc_vtime t) override {
    std::lock_guard<std::mutex> l(mu_);
    const auto& h = host();
    const bool frame = period_ > 0 && t % period_ == 0;
    for (auto it = watch_.begin(); it != watch_.end();) {
      if (frame) --it->second.left;
      if (it->second.left <= 0) {
        nlohmann::json j{{"ticks", it->second.ticks}, {"at", t}};
        h.Complete(it->first, HRC_OUTCOME_OK, j.dump(), t);
        it = watch_.erase(it);
      } else {
        h.Wait(it->first);
        ++it;
      }
    }
    for (auto it = until_.begin(); it != until_.end();) {
      if (t >= it->second) {
        h.Complete(it->first, HRC_OUTCOME_OK, nlohmann::json{{"at", t}}.dump(), t);
        it = until_.erase(it);
      } else {
        ++it;
      }
    }
  }

  const void* Extension(std::string_view id) override {
    return id == "test.ext-hello/1" ? &kHello : nullptr;
  }

 private:
  std::string Id() const {
    const hrc_host_info* i = host().Info();
    return i ? i->instance_id : "?";
  }
  struct Watch {
    int ticks;
    int left;
  };
  const int64_t period_;
  std::mutex mu_;
  std::map<hrc_request_id, Watch, IdLess> watch_;      // guarded by mu_
  std::map<hrc_request_id, hrc_vtime, IdLess> until_;  // guarded by mu_
};

constexpr const char* kActions[] = {"ext.who", "ext.host_ext", "ext.cell", "perception.watch_ticks",
                                    "perception.wait_until", nullptr};

}  // namespace

HRC_PLUGIN(Ext, "test.ext", "1.1.0", HRC_KIND_PERCEPTION, nullptr, kActions,
           "ABI 1.1 extensions, instances and streaming for the host's tests")
