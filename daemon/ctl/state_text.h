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

}  // namespace hrc::ctl
