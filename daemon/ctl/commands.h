// daemon/ctl/commands.h — how each part of hrcd adds subcommands to hrcctl.
//
// A ctl_<part>.cc defines   void AddFooCommands(CLI::App& app, int* exit_code)
// and registers it with     HRC_CTL_COMMANDS(30, AddFooCommands);
// The number orders the parts in --help. A subcommand's callback stores the
// process exit code in *exit_code (0 ok, 1 the check failed / bad data, 2 usage
// or I/O error, 3 daemon unreachable); hrcctl returns it.
#pragma once

#include <CLI/CLI.hpp>

namespace hrc::ctl {

using AddCommandsFn = void (*)(CLI::App& app, int* exit_code);

// Called from static initialisers of the ctl_*.cc files of this executable.
struct Registration {
  Registration(int order, AddCommandsFn fn);
};

// Exit codes that scripts can trust.
inline constexpr int kExitOk = 0;
inline constexpr int kExitCheckFailed = 1;  // verify found damage, replay diverged, ...
inline constexpr int kExitUsage = 2;        // bad arguments, unreadable file
inline constexpr int kExitUnreachable = 3;  // no daemon on the socket

}  // namespace hrc::ctl

#define HRC_CTL_CONCAT_(a, b) a##b
#define HRC_CTL_CONCAT(a, b) HRC_CTL_CONCAT_(a, b)
#define HRC_CTL_COMMANDS(order, fn) \
  static ::hrc::ctl::Registration HRC_CTL_CONCAT(hrc_ctl_registration_, __LINE__)(order, fn)
