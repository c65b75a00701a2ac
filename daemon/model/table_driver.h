// daemon/model/table_driver.h — a scripted person + world for config/models/table_assembly.yaml,
// used by the model tests and bench/model_bench (header-only, test/bench support, not
// linked into the daemon). It answers the robot's requests the way paper 000's user and
// recognisers would: the user attaches legs in a given order, rotates the tabletop after
// every release (the side facing them flips), and optionally a leg lies far from the user
// at a given hold so that the robot passes it. Only the public model API is used, and
// only the step outputs (requests with their args) drive it, like a world plugin.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "daemon/model/model.h"

namespace hrc::model::testing {

struct TableScript {
  std::array<std::string, 4> order{"A1", "A2", "B1", "B2"};  // leg positions in attach order
  std::string first_side = "A";  // the side facing the user when the tabletop is put down
  int far_leg_at_hold = -1;  // k-th leg count (0-based; one per entry of holding) that sees a far leg
  bool no_grasp_first = false;   // the first pose estimation finds no grasp point
  bool grasp_fails_first = false;
  bool verify_fails_first = false;
};

// One step as the tests check it: the transitions taken ("from->to") and the messages.
struct Logged {
  Input input;
  std::vector<std::string> moves;
  std::vector<std::string> messages;
  bool ignored = false;
};

class TableDriver {
 public:
  TableDriver(const Model& m, TableScript script) : m_(m), sc_(std::move(script)) {
    side_ = sc_.first_side;
    state_ = InitialState(m_);
  }
  TableDriver(const TableDriver&) = delete;
  TableDriver& operator=(const TableDriver&) = delete;

  // Folds the start input and then answers requests until the run finishes or max_steps.
  // Returns false if it got stuck (no outstanding request to answer).
  bool Run(int max_steps = 1000) {
    Input start;
    start.kind = InputKind::kStart;
    Feed(std::move(start));
    for (int i = 0; i < max_steps && !state_.finished; ++i) {
      if (outstanding_.empty()) return false;
      auto it = outstanding_.begin();  // lowest id first: deterministic
      ActionRequest req = it->second;
      Input in = Answer(req);
      Feed(std::move(in));
    }
    return state_.finished;
  }

  Input Answer(const ActionRequest& r) {
    Input in;
    in.kind = InputKind::kActionResult;
    in.request_id = r.id;
    in.outcome = Outcome::kOk;
    in.fields = nlohmann::json::object();
    const std::string& a = r.action;
    if (a == "perception.estimate_tabletop") {
      bool grasp = !(sc_.no_grasp_first && !no_grasp_done_);
      no_grasp_done_ = true;
      in.fields = {{"grasp", grasp}, {"user_side", side_}};
    } else if (a == "motion.hold_tabletop") {
      if (sc_.grasp_fails_first && !grasp_fail_done_) {
        grasp_fail_done_ = true;
        in.outcome = Outcome::kFailure;
      }
    } else if (a == "perception.count_legs") {
      in.fields = {{"far_leg", holds_ == sc_.far_leg_at_hold}};
      ++holds_;
    } else if (a == "perception.estimate_leg_poses") {
      in.fields = {{"found", true}};
    } else if (a == "perception.locate_leg") {
      in.fields = {{"position", sc_.order[static_cast<size_t>(next_leg_)]}};
    } else if (a == "perception.verify_leg") {
      bool ok = !(sc_.verify_fails_first && !verify_fail_done_);
      verify_fail_done_ = true;
      in.fields = {{"attached", ok}};
      if (ok) ++next_leg_;
    } else if (a == "motion.release_tabletop") {
      side_ = side_ == "A" ? "B" : "A";  // the user rotates the tabletop after a release
    }
    return in;
  }

  const StepResult& Feed(Input in) {
    in.seq = seq_++;
    vtime_ += 1000000000;  // one virtual second per input
    in.vtime_ns = vtime_;
    StepInPlace(m_, &state_, in, &last_);
    Logged l;
    l.input = in;
    l.ignored = last_.ignored;
    for (const auto& t : last_.taken) {
      l.moves.push_back(std::string(StateName(m_, t.from)) + "->" +
                        std::string(StateName(m_, t.to)));
    }
    for (const auto& msg : last_.messages) l.messages.push_back(msg.text);
    log_.push_back(std::move(l));
    if (!last_.ignored) {
      if (in.kind == InputKind::kActionResult) outstanding_.erase(in.request_id);
      for (const auto& id : last_.requests_cancelled) outstanding_.erase(id);
      for (const auto& r : last_.requests) outstanding_[r.id] = r;
    }
    return last_;
  }

  const State& state() const { return state_; }
  const std::vector<Logged>& log() const { return log_; }
  const std::map<RequestId, ActionRequest>& outstanding() const { return outstanding_; }

 private:
  const Model& m_;
  TableScript sc_;
  State state_;
  StepResult last_;
  std::vector<Logged> log_;
  std::map<RequestId, ActionRequest> outstanding_;
  std::string side_;
  uint64_t seq_ = 1;
  int64_t vtime_ = 0;
  int holds_ = 0;
  int next_leg_ = 0;
  bool no_grasp_done_ = false, grasp_fail_done_ = false, verify_fail_done_ = false;
};

}  // namespace hrc::model::testing
