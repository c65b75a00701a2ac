// daemon/model/table_test.cc — config/models/table_assembly.yaml against paper 000:
// counts (and that docs/task-models.md states them), sequences 1 and 2 step by step from
// the captions of Figs. 11 and 12, all 24 leg orders, exhaustive reachability of a final
// state, the recovery branches, late/duplicated results, and golden state hashes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/model/model.h"
#include "daemon/model/table_driver.h"

namespace hrc::model {
namespace {

using testing::Logged;
using testing::TableDriver;
using testing::TableScript;

// The table model's size on the paper's basis (flat machine: control states and edges;
// docs/task-models.md, "The table model").
constexpr int kControlStates = 13;
constexpr int kEdges = 45;

std::string SourceDir() {
  const char* d = std::getenv("HRC_SOURCE_DIR");
  return d ? d : ".";
}

std::shared_ptr<const Model> TableModel() {
  auto m = LoadModelFile(SourceDir() + "/config/models/table_assembly.yaml");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return m.ok() ? *m : nullptr;
}

TEST(TableModel, LoadsWithTheDocumentedCounts) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  ModelSummary s = Summarize(*m);
  EXPECT_EQ(s.control_states, kControlStates);
  EXPECT_EQ(s.edges, kEdges);
  EXPECT_EQ(s.descriptors, 9);
  std::ifstream f(SourceDir() + "/docs/task-models.md");
  ASSERT_TRUE(f) << "docs/task-models.md missing";
  std::stringstream ss;
  ss << f.rdbuf();
  std::string doc = ss.str();
  EXPECT_NE(doc.find(std::to_string(kControlStates) + " control states"), std::string::npos)
      << "docs/task-models.md must state the table model's control-state count";
  EXPECT_NE(doc.find(std::to_string(kEdges) + " edges"), std::string::npos)
      << "docs/task-models.md must state the table model's edge count";
}

// One caption step: the moves and messages expected, in order, over a run of inputs.
struct Caption {
  std::string step;
  std::vector<std::pair<std::string, std::string>> expect;  // (from->to, message or "")
};

// Flattens the log into (move, message) pairs: a step with one move and its messages.
std::vector<std::pair<std::string, std::string>> Flatten(const std::vector<Logged>& log) {
  std::vector<std::pair<std::string, std::string>> r;
  for (const auto& l : log) {
    if (l.ignored || l.moves.empty()) continue;
    std::string msg;
    for (const auto& m : l.messages) msg += (msg.empty() ? "" : " | ") + m;
    std::string mv;
    for (const auto& m : l.moves) mv += (mv.empty() ? "" : ", ") + m;
    r.emplace_back(mv, msg);
  }
  return r;
}

void CheckCaptions(const std::vector<Logged>& log, const std::vector<Caption>& caps) {
  auto got = Flatten(log);
  size_t k = 0;
  for (const auto& c : caps) {
    for (const auto& [mv, msg] : c.expect) {
      ASSERT_LT(k, got.size()) << "caption " << c.step << ": run ended before " << mv;
      EXPECT_EQ(got[k].first, mv) << "caption " << c.step << ", step " << k;
      EXPECT_EQ(got[k].second, msg) << "caption " << c.step << ", step " << k << " (" << mv << ")";
      ++k;
    }
  }
  EXPECT_EQ(k, got.size()) << "more moves than the captions list";
}

const char* kEndAction =
    "I recognise the end of your action. I will estimate the pose of the tabletop.";
const char* kHold = "I'm going to hold the tabletop.";
const char* kHolding = "I am holding the tabletop.";
const char* kAttaching = "You are attaching a leg.";
const char* kVerify = "I recognise the end of your attaching action. I will verify the attachment.";

// Attaching one leg from `holding`: count legs, pick-up, locate, attach, verify.
std::vector<std::pair<std::string, std::string>> OneLeg(const std::string& verified_to,
                                                        const std::string& verified_msg) {
  return {{"holding->waiting_pickup", ""},
          {"waiting_pickup->locating_leg", ""},
          {"locating_leg->user_attaching", kAttaching},
          {"user_attaching->verifying", kVerify},
          {"verifying->" + verified_to, verified_msg}};
}

std::vector<std::pair<std::string, std::string>> Concat(
    std::vector<std::pair<std::string, std::string>> a,
    const std::vector<std::pair<std::string, std::string>>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Golden hashes (SHA-256 of the canonical encoding) after each sequence; the same in every
// build and process. They change when the model file changes (its hash is encoded).
constexpr const char* kSeq1FinalHash =
    "356b7392c0897b63c1fb4d70327da7c093f075e0b49874296dd2effd97f318e9";
constexpr const char* kSeq2FinalHash =
    "0dc685adee7ddaa111ddb3d86b107f1e6f3b0f6702aed06a815b1ca2cf0fcecb";

TEST(TableModel, Sequence1FourLegsNoPass) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.order = {"A1", "A2", "B1", "B2"};
  TableDriver d(*m, sc);
  ASSERT_TRUE(d.Run());
  std::vector<Caption> caps = {
      {"(a) the user puts the tabletop; the robot estimates its pose and the grasp point",
       {{"recognize_putting->estimating_tabletop", kEndAction},
        {"estimating_tabletop->grasping", kHold}}},
      {"(b) the user attaches a leg while the robot holds the tabletop",
       {{"grasping->holding", kHolding},
        {"holding->waiting_pickup", ""},
        {"waiting_pickup->locating_leg", ""},
        {"locating_leg->user_attaching", kAttaching}}},
      {"(c) pose estimation of the attached leg",
       {{"user_attaching->verifying", kVerify}, {"verifying->holding", "One leg is attached."}}},
      {"(d) the user attaches the second leg",
       OneLeg("releasing", "Two legs are attached. I will release the tabletop.")},
      {"(e) the robot released the hand and the user rotates the tabletop",
       {{"releasing->recognize_putting", "Please rotate the tabletop."}}},
      {"(f) the robot selects the grasp point on the side of the tabletop",
       {{"recognize_putting->estimating_tabletop", kEndAction},
        {"estimating_tabletop->grasping", kHold}}},
      {"(g)(h) the user attaches the third and the fourth leg",
       Concat(
           Concat({{"grasping->holding", kHolding}}, OneLeg("holding", "Three legs are attached.")),
           OneLeg("finishing", "Four legs are attached. I will release the tabletop."))},
      {"(i) the assembly is completed",
       {{"finishing->done", "The assembly is complete. Thank you."}}},
  };
  CheckCaptions(d.log(), caps);
  EXPECT_TRUE(d.state().finished);
  EXPECT_EQ(StateToJson(*m, d.state())["descriptors"]["attached"],
            nlohmann::json({"A1", "A2", "B1", "B2"}));
  EXPECT_EQ(StateHash(*m, d.state()), kSeq1FinalHash);
}

TEST(TableModel, Sequence2RobotPassesALeg) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.order = {"A2", "A1", "B2", "B1"};
  sc.far_leg_at_hold = 2;  // the third count of legs: right after holding again (Fig. 12 (h))
  TableDriver d(*m, sc);
  ASSERT_TRUE(d.Run());
  std::vector<Caption> caps = {
      {"(a) the user puts the tabletop; the robot estimates its pose and the grasp point",
       {{"recognize_putting->estimating_tabletop", kEndAction},
        {"estimating_tabletop->grasping", kHold}}},
      {"(b) the user attaches a leg while the robot holds the tabletop",
       {{"grasping->holding", kHolding},
        {"holding->waiting_pickup", ""},
        {"waiting_pickup->locating_leg", ""},
        {"locating_leg->user_attaching", kAttaching}}},
      {"(c) pose estimation of the attached leg",
       {{"user_attaching->verifying", kVerify}, {"verifying->holding", "One leg is attached."}}},
      {"(d) the user attaches the second leg",
       OneLeg("releasing", "Two legs are attached. I will release the tabletop.")},
      {"(e) the robot released the hand and the user rotates the tabletop",
       {{"releasing->recognize_putting", "Please rotate the tabletop."}}},
      {"(f) the robot selects the grasp point on the side of the tabletop",
       {{"recognize_putting->estimating_tabletop", kEndAction},
        {"estimating_tabletop->grasping", kHold}}},
      {"(g) the robot holds the tabletop", {{"grasping->holding", kHolding}}},
      {"(h) the robot estimates the poses of legs on the work table and picks one up",
       {{"holding->estimating_legs",
         "I found a leg far from you. I will look for it on the work table."},
        {"estimating_legs->passing_leg", "I will pass a leg to you."}}},
      {"(i) the robot places the leg near the user",
       {{"passing_leg->waiting_pickup", "I placed a leg near you."}}},
      {"(j) the user attaches the third leg",
       {{"waiting_pickup->locating_leg", ""},
        {"locating_leg->user_attaching", kAttaching},
        {"user_attaching->verifying", kVerify},
        {"verifying->holding", "Three legs are attached."}}},
      {"(k) the user attaches the fourth leg",
       OneLeg("finishing", "Four legs are attached. I will release the tabletop.")},
      {"(l) the assembly is completed",
       {{"finishing->done", "The assembly is complete. Thank you."}}},
  };
  CheckCaptions(d.log(), caps);
  EXPECT_TRUE(d.state().finished);
  EXPECT_EQ(StateHash(*m, d.state()), kSeq2FinalHash);
}

TEST(TableModel, AllTwentyFourLegOrdersFinish) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  std::array<std::string, 4> order{"A1", "A2", "B1", "B2"};
  int runs = 0, with_rotate_request = 0;
  do {
    TableScript sc;
    sc.order = order;
    TableDriver d(*m, sc);
    ASSERT_TRUE(d.Run()) << order[0] << order[1] << order[2] << order[3];
    EXPECT_EQ(StateToJson(*m, d.state())["descriptors"]["attached"].size(), 4u);
    for (const auto& l : d.log()) {
      for (const auto& msg : l.messages) {
        if (msg.find("is on the side I am holding") != std::string::npos) {
          ++with_rotate_request;
          goto counted;
        }
      }
    }
  counted:
    ++runs;
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(runs, 24);
  // Orders that do not finish one side before the other need a rotate request:
  // all but A1A2.. A2A1.. (4 orders); starting on side B always does (first side A).
  EXPECT_EQ(with_rotate_request, 20);
}

TEST(TableModel, EveryReachableStateCanReachTheFinalState) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  ExploreReport r = Explore(*m, 200000);
  EXPECT_TRUE(r.complete);
  EXPECT_GT(r.states, 100u);
  EXPECT_GT(r.finals, 0u);
  EXPECT_TRUE(r.dead_ends.empty()) << r.dead_ends[0];
  EXPECT_EQ(r.configurations, static_cast<size_t>(kControlStates) + 0u)
      << "every control state is reachable (the root is counted with each)";
}

TEST(TableModel, NoGraspPointTellsTheUserAndReturnsToRecognising) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.no_grasp_first = true;
  TableDriver d(*m, sc);
  ASSERT_TRUE(d.Run());
  auto got = Flatten(d.log());
  ASSERT_GE(got.size(), 3u);
  EXPECT_EQ(got[1].first, "estimating_tabletop->recognize_putting");
  EXPECT_EQ(got[1].second,
            "I cannot find a grasp point on the tabletop. Please put it at another position.");
  EXPECT_EQ(got[2].first, "recognize_putting->estimating_tabletop");
}

TEST(TableModel, GraspFailureGoesBackToTheFirstState) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.grasp_fails_first = true;
  TableDriver d(*m, sc);
  ASSERT_TRUE(d.Run());
  auto got = Flatten(d.log());
  ASSERT_GE(got.size(), 4u);
  EXPECT_EQ(got[2].first, "grasping->recognize_putting");
  EXPECT_EQ(got[2].second, "I could not grasp the tabletop. Please put it down again.");
  EXPECT_EQ(got[3].first, "recognize_putting->estimating_tabletop");
}

TEST(TableModel, LegNotVerifiedAsksAgainAndReturnsToAttaching) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.verify_fails_first = true;
  TableDriver d(*m, sc);
  ASSERT_TRUE(d.Run());
  auto got = Flatten(d.log());
  auto it = std::find_if(got.begin(), got.end(),
                         [](const auto& p) { return p.first == "verifying->user_attaching"; });
  ASSERT_NE(it, got.end());
  EXPECT_EQ(it->second, "I cannot see the leg at A1. Please attach it again.");
  ASSERT_NE(it + 1, got.end());
  EXPECT_EQ((it + 1)->first, "user_attaching->verifying");
}

TEST(TableModel, LateAndDuplicatedResultsDoNotMoveTheModel) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableDriver d(*m, TableScript{});
  Input start;
  start.kind = InputKind::kStart;
  const StepResult& r0 = d.Feed(start);
  ASSERT_EQ(r0.requests.size(), 1u);
  ActionRequest first = r0.requests[0];
  EXPECT_EQ(first.action, "perception.track_hands");
  EXPECT_EQ(first.args_json, R"({"activity":"rotating"})");
  Input ok = d.Answer(first);
  EXPECT_FALSE(d.Feed(ok).ignored);
  State before = d.state();
  const StepResult& dup = d.Feed(ok);  // the same result again
  EXPECT_TRUE(dup.ignored);
  EXPECT_NE(dup.reason.find("is not pending"), std::string::npos) << dup.reason;
  EXPECT_EQ(d.state(), before);
  Input unknown = ok;
  unknown.request_id = RequestId{999, 0};
  EXPECT_TRUE(d.Feed(unknown).ignored);
  Input bad;  // a result with a field outside its domain
  bad.kind = InputKind::kActionResult;
  bad.request_id = d.outstanding().begin()->first;
  bad.fields = {{"grasp", true}, {"user_side", "C"}};
  const StepResult& rb = d.Feed(bad);
  EXPECT_TRUE(rb.ignored);
  EXPECT_NE(rb.reason.find("user_side"), std::string::npos) << rb.reason;
  EXPECT_EQ(d.state(), before);
}

TEST(TableModel, EncodingRoundTripsAndHashIsStable) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  TableScript sc;
  sc.far_leg_at_hold = 2;
  TableDriver d(*m, sc);
  Input start;
  start.kind = InputKind::kStart;
  d.Feed(start);
  for (int i = 0; i < 12; ++i) d.Feed(d.Answer(d.outstanding().begin()->second));
  std::string enc = EncodeState(*m, d.state());
  auto back = DecodeState(*m, enc);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(*back, d.state());
  EXPECT_EQ(StateHash(*m, *back), StateHash(*m, d.state()));
  EXPECT_EQ(StateHash(*m, d.state()).size(), 64u);
  EXPECT_FALSE(DecodeState(*m, enc.substr(0, enc.size() - 1)).ok());
  std::string bad = enc;
  bad[6] ^= 1;  // another model's hash
  EXPECT_FALSE(DecodeState(*m, bad).ok());
}

TEST(TableModel, DotIsColouredLikeFig7AndMarksTheCurrentState) {
  auto m = TableModel();
  ASSERT_TRUE(m);
  State s = InitialState(*m);
  Input start;
  start.kind = InputKind::kStart;
  StepResult r;
  StepInPlace(*m, &s, start, &r);
  std::string dot = ToDot(*m, &s);
  EXPECT_NE(dot.find("digraph \"table_assembly\""), std::string::npos);
  EXPECT_NE(dot.find("<font color=\"blue\">hands_still</font>"), std::string::npos);
  EXPECT_NE(dot.find("<font color=\"darkgreen\">perception.estimate_tabletop</font>"),
            std::string::npos);
  EXPECT_NE(dot.find("<font color=\"red\">motion.hold_tabletop</font>"), std::string::npos);
  EXPECT_NE(dot.find("fillcolor=\"gold\""), std::string::npos);
  EXPECT_EQ(ToDot(*m).find("fillcolor=\"gold\""), std::string::npos);
}

}  // namespace
}  // namespace hrc::model
