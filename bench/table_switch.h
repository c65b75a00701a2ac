// bench/table_switch.h — a hand-written `switch` implementation of
// config/models/table_assembly.yaml: the baseline of bench/model_bench. It produces the
// same outputs as the engine (request ids, actions, args JSON, deadlines, messages, the
// deadline timers, the moves) so that model_switch_test can check they agree input by
// input and the benchmark compares equal work. Any change to the model file must be
// mirrored here (the test fails otherwise).
#pragma once

#include <cstdint>
#include <string>

#include "daemon/model/model.h"

namespace hrc::bench {

class TableSwitch {
 public:
  enum Ctl : int32_t {
    kRecognizePutting,
    kEstimatingTabletop,
    kGrasping,
    kHolding,
    kEstimatingLegs,
    kPassingLeg,
    kWaitingPickup,
    kLocatingLeg,
    kUserAttaching,
    kVerifying,
    kReleasing,
    kFinishing,
    kDone,
    kNone
  };
  enum Inv : int32_t {
    kTrackPutting,
    kEstimateTabletop,
    kHold,
    kCountLegs,
    kEstimateLegs,
    kPassLeg,
    kWatchPickup,
    kLocate,
    kTrackAttach,
    kVerify,
    kRelease,
    kFinalRelease
  };
  static const char* Name(int32_t c) {
    static const char* kNames[] = {"recognize_putting",
                                   "estimating_tabletop",
                                   "grasping",
                                   "holding",
                                   "estimating_legs",
                                   "passing_leg",
                                   "waiting_pickup",
                                   "locating_leg",
                                   "user_attaching",
                                   "verifying",
                                   "releasing",
                                   "finishing",
                                   "done",
                                   "(none)"};
    return kNames[c];
  }

  TableSwitch() = default;
  TableSwitch(const TableSwitch&) = default;
  TableSwitch& operator=(const TableSwitch&) = default;

  // Descriptors, as in the model file.
  uint32_t attached = 0;  // bit per A1, A2, B1, B2
  bool robot_holds = false, user_holds = false, user_attaching = false, user_rotating = false,
       robot_estimating_legs = false, leg_in_hand = false;
  int32_t user_side = 0;  // A, B
  int32_t current = 0;    // A1..B2
  Ctl ctl = kNone;
  bool started = false, finished = false;
  bool has_pending = false;
  model::RequestId pending_id;
  Inv pending_inv = kTrackPutting;
  int64_t pending_deadline = 0;

  void Step(const model::Input& in, model::StepResult* out) {
    out->Clear();
    in_ = &in;
    out_ = out;
    next_ = 0;
    if (in.kind == model::InputKind::kStart) {
      if (started) return Ignore();
      started = true;
      Enter(kRecognizePutting);
      return;
    }
    if (!started || finished) return Ignore();
    if (!has_pending || in.request_id != pending_id) return Ignore();
    bool timeout = false, failure = false;
    if (in.kind == model::InputKind::kTimer) {
      if (in.vtime_ns < pending_deadline) return Ignore();
      timeout = true;
    } else if (in.kind == model::InputKind::kActionResult) {
      timeout = in.outcome == model::Outcome::kTimeout;
      failure = in.outcome == model::Outcome::kFailure;
    } else {
      return Ignore();
    }
    Inv inv = pending_inv;
    if (timeout || failure) {
      has_pending = false;
      if (in.kind == model::InputKind::kActionResult) out->timers_cancelled.push_back(pending_id);
      return Branch(inv, timeout);
    }
    const nlohmann::json& f = in.fields;
    switch (inv) {
      case kTrackPutting:
        Consume();
        return Move(
            kEstimatingTabletop,
            "I recognise the end of your action. I will estimate the pose of the tabletop.");
      case kEstimateTabletop: {
        bool grasp;
        int32_t side;
        if (!Bool(f, "grasp", &grasp) || !Enum(f, "user_side", kSides, 2, &side)) return Ignore();
        Consume();
        if (grasp) {
          Exit();
          Taken(kGrasping);
          user_side = side;
          Say("I'm going to hold the tabletop.");
          Invoke(kHold, "motion.hold_tabletop",
                 std::string("{\"hold\":\"far_side\",\"user_side\":\"") + kSides[user_side] + "\"}",
                 30);
          ctl = kGrasping;
          return;
        }
        return Move(
            kRecognizePutting,
            "I cannot find a grasp point on the tabletop. Please put it at another position.");
      }
      case kHold:
        Consume();
        Exit();
        Taken(kHolding);
        robot_holds = true;
        Say("I am holding the tabletop.");
        return Enter(kHolding);
      case kCountLegs: {
        bool far;
        if (!Bool(f, "far_leg", &far)) return Ignore();
        Consume();
        if (leg_in_hand) return Move(kLocatingLeg, nullptr);
        if (far)
          return Move(kEstimatingLegs,
                      "I found a leg far from you. I will look for it on the work table.");
        return Move(kWaitingPickup, nullptr);
      }
      case kEstimateLegs: {
        bool found;
        if (!Bool(f, "found", &found)) return Ignore();
        Consume();
        if (found) {
          Exit();
          Taken(kPassingLeg);
          Say("I will pass a leg to you.");
          Invoke(kPassLeg, "motion.pass_leg", "{\"to\":\"user_side_of_table\"}", 60);
          ctl = kPassingLeg;
          return;
        }
        return Move(kWaitingPickup, "I cannot find the leg. Please take it yourself.");
      }
      case kPassLeg:
        Consume();
        return Move(kWaitingPickup, "I placed a leg near you.");
      case kWatchPickup:
        Consume();
        Exit();
        Taken(kLocatingLeg);
        leg_in_hand = true;
        return Enter(kLocatingLeg);
      case kLocate: {
        int32_t pos;
        if (!Enum(f, "position", kPositions, 4, &pos)) return Ignore();
        Consume();
        bool in_attached = (attached >> pos) & 1u;
        bool allowed = (user_side == 0 && pos <= 1) || (user_side == 1 && pos >= 2);
        if (in_attached) {
          return Move(kLocatingLeg, "A leg is already attached at " + std::string(kPositions[pos]) +
                                        ". Please attach it at a free position.");
        }
        Exit();
        current = pos;
        if (allowed) {
          Taken(kUserAttaching);
          Say("You are attaching a leg.");
          return Enter(kUserAttaching);
        }
        Taken(kReleasing);
        Say("Position " + std::string(kPositions[pos]) +
            " is on the side I am holding. I will release the tabletop. Please rotate it so that " +
            kPositions[pos] + " faces you.");
        return Enter(kReleasing);
      }
      case kTrackAttach:
        Consume();
        return Move(kVerifying,
                    "I recognise the end of your attaching action. I will verify the attachment.");
      case kVerify: {
        bool ok;
        if (!Bool(f, "attached", &ok)) return Ignore();
        Consume();
        if (!ok) {
          return Move(kUserAttaching, "I cannot see the leg at " +
                                          std::string(kPositions[current]) +
                                          ". Please attach it again.");
        }
        uint32_t after = attached | (1u << current);
        int n = __builtin_popcount(after);
        uint32_t near = user_side == 0 ? 0x3u : 0xcu;
        Exit();
        if (n == 4) {
          Taken(kFinishing);
          attached = after;
          leg_in_hand = false;
          Say("Four legs are attached. I will release the tabletop.");
          return Enter(kFinishing);
        }
        if ((near & ~after) == 0) {
          Taken(kReleasing);
          attached = after;
          leg_in_hand = false;
          Say(std::string(kWords[n]) + " legs are attached. I will release the tabletop.");
          return Enter(kReleasing);
        }
        Taken(kHolding);
        attached = after;
        leg_in_hand = false;
        Say(std::string(kWords[n]) + (n == 1 ? " leg is" : " legs are") + " attached.");
        return Enter(kHolding);
      }
      case kRelease:
        Consume();
        Exit();
        Taken(kRecognizePutting);
        robot_holds = false;
        Say("Please rotate the tabletop.");
        return Enter(kRecognizePutting);
      case kFinalRelease:
        Consume();
        Exit();
        Taken(kDone);
        robot_holds = false;
        Say("The assembly is complete. Thank you.");
        ctl = kDone;
        finished = true;
        out->finished = true;
        return;
    }
  }

 private:
  static constexpr const char* kSides[2] = {"A", "B"};
  static constexpr const char* kPositions[4] = {"A1", "A2", "B1", "B2"};
  static constexpr const char* kWords[5] = {"Zero", "One", "Two", "Three", "Four"};

  const model::Input* in_ = nullptr;
  model::StepResult* out_ = nullptr;
  uint32_t next_ = 0;

  void Ignore() { out_->ignored = true; }
  void Consume() {
    has_pending = false;
    out_->timers_cancelled.push_back(pending_id);
  }
  static bool Bool(const nlohmann::json& f, const char* k, bool* v) {
    auto it = f.find(k);
    if (it == f.end() || !it->is_boolean()) return false;
    *v = it->get<bool>();
    return true;
  }
  static bool Enum(const nlohmann::json& f, const char* k, const char* const* vals, int n,
                   int32_t* v) {
    auto it = f.find(k);
    if (it == f.end() || !it->is_string()) return false;
    const std::string& s = it->get_ref<const std::string&>();
    for (int i = 0; i < n; ++i) {
      if (s == vals[i]) {
        *v = i;
        return true;
      }
    }
    return false;
  }
  void Taken(Ctl to) { out_->taken.push_back({-1, ctl, to, -1}); }
  void Say(std::string text) {
    out_->messages.push_back({model::RequestId{in_->seq, next_++}, std::move(text)});
  }
  void Invoke(Inv inv, const char* action, std::string args, int64_t deadline_s) {
    model::ActionRequest r;
    r.id = model::RequestId{in_->seq, next_++};
    r.action = action;
    r.args_json = std::move(args);
    r.deadline_vtime_ns = in_->vtime_ns + deadline_s * 1000000000;
    has_pending = true;
    pending_id = r.id;
    pending_inv = inv;
    pending_deadline = r.deadline_vtime_ns;
    out_->timers_armed.push_back({r.id, model::TimerKind::kDeadline, r.deadline_vtime_ns});
    out_->requests.push_back(std::move(r));
  }
  void Exit() {
    switch (ctl) {
      case kRecognizePutting:
        user_holds = user_rotating = false;
        break;
      case kEstimatingLegs:
        robot_estimating_legs = false;
        break;
      case kUserAttaching:
        user_attaching = false;
        break;
      default:
        break;
    }
  }
  void Enter(Ctl c) {
    ctl = c;
    switch (c) {
      case kRecognizePutting:
        user_holds = user_rotating = true;
        return Invoke(kTrackPutting, "perception.track_hands", "{\"activity\":\"rotating\"}", 300);
      case kEstimatingTabletop:
        return Invoke(kEstimateTabletop, "perception.estimate_tabletop", "{}", 20);
      case kHolding:
        return Invoke(kCountLegs, "perception.count_legs", "{}", 20);
      case kEstimatingLegs:
        robot_estimating_legs = true;
        return Invoke(kEstimateLegs, "perception.estimate_leg_poses", "{}", 20);
      case kWaitingPickup:
        return Invoke(kWatchPickup, "perception.watch_leg_pickup", "{}", 600);
      case kLocatingLeg:
        return Invoke(kLocate, "perception.locate_leg", "{}", 120);
      case kUserAttaching:
        user_attaching = true;
        return Invoke(kTrackAttach, "perception.track_hands", "{\"activity\":\"attaching\"}", 300);
      case kVerifying:
        return Invoke(kVerify, "perception.verify_leg",
                      std::string("{\"position\":\"") + kPositions[current] + "\"}", 20);
      case kReleasing:
        return Invoke(kRelease, "motion.release_tabletop", "{}", 30);
      case kFinishing:
        return Invoke(kFinalRelease, "motion.release_tabletop", "{}", 30);
      default:
        return;
    }
  }
  // Exit, one message (optional), enter.
  void Move(Ctl to, const std::string& msg) {
    Exit();
    Taken(to);
    Say(msg);
    Enter(to);
  }
  void Move(Ctl to, std::nullptr_t) {
    Exit();
    Taken(to);
    Enter(to);
  }
  void Branch(Inv inv, bool timeout) {
    switch (inv) {
      case kTrackPutting:
        return Move(kRecognizePutting,
                    timeout
                        ? "Please put the tabletop on the work table."
                        : "I lost track of your hands. Please put the tabletop on the work table.");
      case kEstimateTabletop:
        return Move(kRecognizePutting,
                    "I could not see the tabletop. Please put it on the work table again.");
      case kHold:
        return Move(kRecognizePutting, "I could not grasp the tabletop. Please put it down again.");
      case kCountLegs:
        return Move(kWaitingPickup, nullptr);
      case kEstimateLegs:
      case kPassLeg:
        return Move(kWaitingPickup, inv == kPassLeg
                                        ? "I could not pass the leg. Please take it yourself."
                                        : "I cannot find the leg. Please take it yourself.");
      case kWatchPickup:
        if (timeout) return Move(kWaitingPickup, "I am holding the tabletop. Please attach a leg.");
        return Move(kWaitingPickup, nullptr);
      case kLocate:
        return Move(kLocatingLeg, nullptr);
      case kTrackAttach:
        return Move(kVerifying, timeout
                                    ? "I will verify the attachment."
                                    : "I lost track of your hands. I will verify the attachment.");
      case kVerify:
        return Move(kUserAttaching, "I cannot see the leg at " + std::string(kPositions[current]) +
                                        ". Please attach it again.");
      case kRelease:
        return Move(kReleasing, "I could not release the tabletop. I will try again.");
      case kFinalRelease:
        return Move(kFinishing, nullptr);
    }
  }
};

}  // namespace hrc::bench
