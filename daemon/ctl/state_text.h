// daemon/ctl/state_text.h — the readable form of a task state, as `hrcctl state` and
// `hrcctl replay --until` print it without --json.
//
// Input: the JSON of state.get / state.at / Replay's state ({seq, hash, state:{started,
// finished, active, descriptors, pending, timers}}); fields that are missing are left out,
// so an older daemon's answer still prints. Pure; writes to the stream given.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>

namespace hrc::ctl {

void PrintStateText(const nlohmann::json& reply, std::ostream& out);

// One plugin of plugins.list / daemon.status as `hrcctl plugins` prints it: id, version,
// kind, health (with hangs, failures, errors when nonzero), then indented lines for the
// actions it serves (with the route rules naming it) and its unanswered requests.
void PrintPluginText(const nlohmann::json& plugin, std::ostream& out);

// The requests plugins hold unanswered (plugins.list's in_flight), one line each: plugin,
// id, action, wall age, and "hung" once the watchdog reported it. For `hrcctl state`,
// whose model state lists only the model's pending requests, not verbal messages.
void PrintInFlightText(const nlohmann::json& plugins, std::ostream& out);

// daemon.status as `hrcctl status` prints it without --json: protocol, run, durable seq,
// queue depth, fsync latency, degraded, a line per plugin (health, hangs, in flight), a
// line per camera (size, streams, published, slots in use of the ring, drops by
// subscriber and reason), clients and subscribers. Missing fields print as "-".
void PrintStatusText(const nlohmann::json& status, std::ostream& out);

}  // namespace hrc::ctl
