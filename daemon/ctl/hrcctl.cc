// hrcctl — command-line client of hrcd: talks to a running daemon over its
// socket, and works offline on a data directory or a model file.
// The subcommands live in ctl_<part>.cc beside this file (see commands.h).
#include <algorithm>
#include <utility>
#include <vector>

#include "daemon/ctl/commands.h"

namespace hrc::ctl {
namespace {
std::vector<std::pair<int, AddCommandsFn>>& Registry() {
  static std::vector<std::pair<int, AddCommandsFn>> r;
  return r;
}
}  // namespace

Registration::Registration(int order, AddCommandsFn fn) { Registry().emplace_back(order, fn); }

}  // namespace hrc::ctl

int main(int argc, char** argv) {
  CLI::App app{
      "hrcctl — client of hrcd, the human-robot collaborative assembly daemon.\n"
      "Talks to a running hrcd over its socket, or works offline on a data\n"
      "directory or model file. Exit codes: 0 ok, 1 check failed, 2 usage or\n"
      "I/O error, 3 daemon unreachable.",
      "hrcctl"};
  app.require_subcommand(1);
  int exit_code = hrc::ctl::kExitOk;
  auto& reg = hrc::ctl::Registry();
  std::stable_sort(reg.begin(), reg.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, fn] : reg) fn(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int rc = app.exit(e);
    return rc == 0 ? 0 : hrc::ctl::kExitUsage;
  }
  return exit_code;
}
