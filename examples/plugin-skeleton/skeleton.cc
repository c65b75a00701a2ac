// examples/plugin-skeleton/skeleton.cc — the smallest useful hrcd plugin.
//
// It offers one action, `skeleton.echo`, which answers at once with its arguments and the
// greeting from its config section, and it may propose one event type,
// `skeleton.noticed` (unused here, shown for the descriptor). Everything a plugin needs
// comes from <hrc/plugin.hpp>; no hrcd header, no C++ type crosses into the daemon.
#include <hrc/plugin.hpp>
#include <string>

namespace {

class Skeleton final : public hrc::sdk::Plugin {
 public:
  // Runs on the core thread when hrcd loads the plugin. Read config here; throw to refuse
  // (the SDK logs the message and the daemon reports the plugin as failed to create).
  explicit Skeleton(const hrc_host* h) : Plugin(h), config_(host().Config()) {}

  // Runs on a worker thread, possibly concurrently with itself. Must return quickly:
  // long work goes to your own thread, which calls host().Complete later.
  void StartAction(const hrc::sdk::Request& r) override {
    if (r.action != "skeleton.echo") {
      host().Fail(r.id, "skeleton does not offer " + std::string(r.action), host().Now());
      return;
    }
    // The args are a JSON object; embed them verbatim in the result object.
    std::string result = "{\"echo\":" + std::string(r.args) + ",\"config\":" + config_ + "}";
    host().Complete(r.id, HRC_OUTCOME_OK, result, host().Now());
  }

 private:
  const std::string config_;  // this plugin's config section, a JSON object
};

constexpr const char* kEvents[] = {"skeleton.noticed", nullptr};
constexpr const char* kActions[] = {"skeleton.echo", nullptr};

}  // namespace

// id, version, kind, proposable event types, actions, one-line description.
HRC_PLUGIN(Skeleton, "example.skeleton", "0.1.0", HRC_KIND_SPEECH, kEvents, kActions,
           "answers skeleton.echo with its arguments")
