// plugins/speech/speech_plugin.cc — the console speech plugin ("hrc.speech/1").
//
// Action `speech.say {text, vtime?}`: prints one line "[t=<virtual seconds>] robot says: <text>"
// and completes at once with the same virtual time, so speaking never moves virtual
// time (docs/architecture.md, world protocol: speech.say is answered at once). The message itself
// is already in the derived record; this completion is an ordinary action result.
// A text-to-speech back end comes later.
//
// Config section (cell config, plugin id "hrc.speech.console"):
//   output: "stdout" (default) | "stderr" | a file path, opened for append
//   prefix: text before each line. Default: "".
#include <cinttypes>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "hrc/plugin.hpp"

namespace {

class Speech final : public hrc::sdk::Plugin {
 public:
  explicit Speech(const hrc_host* h) : Plugin(h) {
    auto cfg = nlohmann::json::parse(host().Config());
    std::string out = cfg.value("output", std::string("stdout"));
    prefix_ = cfg.value("prefix", std::string());
    if (out == "stdout") {
      out_ = stdout;
    } else if (out == "stderr") {
      out_ = stderr;
    } else {
      out_ = std::fopen(out.c_str(), "a");
      if (out_ == nullptr) throw std::runtime_error("cannot open speech output file " + out);
      owned_ = true;
    }
  }
  ~Speech() override {
    if (owned_) std::fclose(out_);
  }
  Speech(const Speech&) = delete;
  Speech& operator=(const Speech&) = delete;

  void StartAction(const hrc::sdk::Request& r) override {
    auto args = nlohmann::json::parse(r.args);  // the host sends a JSON object
    auto text = args.find("text");
    if (text == args.end() || !text->is_string()) {
      host().Fail(r.id, "speech.say needs {\"text\": string}, got " + args.dump(), host().Now());
      return;
    }
    // The message's own virtual time when the core sends it, else the current one.
    auto at = args.find("vtime");
    const hrc_vtime t =
        at != args.end() && at->is_number_integer() ? at->get<hrc_vtime>() : host().Now();
    const std::string s = text->get<std::string>();
    {
      std::lock_guard<std::mutex> l(mu_);
      std::fprintf(out_, "%s[t=%" PRId64 ".%03" PRId64 "s] robot says: %s\n", prefix_.c_str(),
                   t / 1000000000, (t % 1000000000) / 1000000, s.c_str());
      std::fflush(out_);
    }
    host().Complete(r.id, HRC_OUTCOME_OK, nlohmann::json{{"said", s}}.dump(), t);
  }

 private:
  std::mutex mu_;
  std::FILE* out_ = nullptr;  // guarded by mu_ for writes
  bool owned_ = false;
  std::string prefix_;
};

constexpr const char* kActions[] = {"speech.say", nullptr};

}  // namespace

HRC_PLUGIN(Speech, "hrc.speech.console", "0.1.0", HRC_KIND_SPEECH, nullptr, kActions,
           "prints verbal messages with their virtual time")
