// daemon/host/testdata/faulty_plugin.cc — `test.faulty`, a plugin that misbehaves the way a
// new plugin author's might, for the hrcd scenarios of tests/plugin_faults_e2e_test.cc
// (issue 9, defects 11 and 12). It offers speech.say and motion.hold_tabletop (the table
// model's actions; the cell routes the one a test wants to it) and answers every request
// as its config section's `mode` says:
//   ok     complete ok {"said": text}
//   throw  throw std::runtime_error("faulty plugin threw on <action>") from StartAction
//   fail   complete with a failure {"error": "faulty plugin refused <action>"}
//   never  accept the request and never answer it (cancel is honoured: nothing to stop)
// With no section (another cell's daemon loads it too) it fails every request, saying so.
#include <stdexcept>
#include <string>

#include "hrc/plugin.hpp"

namespace {

std::string ModeOf(std::string_view config) {
  // The section is tiny and written by the tests: {"mode":"never"}. A substring match is
  // enough and keeps this plugin free of a JSON library.
  for (const char* m : {"ok", "throw", "fail", "never"}) {
    if (config.find(std::string("\"mode\":\"") + m + "\"") != std::string_view::npos) return m;
  }
  return "";
}

class Faulty final : public hrc::sdk::Plugin {
 public:
  explicit Faulty(const hrc_host* h) : Plugin(h), mode_(ModeOf(host().Config())) {}

  void StartAction(const hrc::sdk::Request& r) override {
    const std::string action(r.action);
    if (mode_ == "ok") {
      host().Complete(r.id, HRC_OUTCOME_OK, "{\"said\":" + std::string(r.args) + "}", host().Now());
    } else if (mode_ == "throw") {
      throw std::runtime_error("faulty plugin threw on " + action);
    } else if (mode_ == "fail") {
      host().Fail(r.id, "faulty plugin refused " + action, host().Now());
    } else if (mode_ == "never") {
      // accepted; no answer ever comes
    } else {
      host().Fail(r.id,
                  "test.faulty is not configured in this cell (plugins: test.faulty: "
                  "{mode: ok|throw|fail|never})",
                  host().Now());
    }
  }

 private:
  const std::string mode_;
};

constexpr const char* kActions[] = {"speech.say", "motion.hold_tabletop", nullptr};

}  // namespace

HRC_PLUGIN(Faulty, "test.faulty", "0.1.0", HRC_KIND_SPEECH, nullptr, kActions,
           "misbehaves on request (mode ok|throw|fail|never) for hrcd's fault scenarios")
