// daemon/model/crusher_test.cc — config/models/crusher_unit.yaml driven by a scripted
// allocation (paper 001): the model reads its tasks from config/cells/crusher/tasks.yaml,
// completes all 28 tasks respecting the precedence, runs the shaft and motor branches at
// the same time, and rejects a decision answering an out-of-date request by request id.
// The allocation results carry the plugin's extra fields (agent, policy, request, answer)
// and no task with wait/none; by_/started_/ended_ record who did each task and when.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <vector>

#include "daemon/model/model.h"

namespace hrc::model {
namespace {

std::string SourceDir() {
  const char* d = std::getenv("HRC_SOURCE_DIR");
  return d ? d : ".";
}

struct TaskInfo {
  std::string id, branch;
  bool human_only = false;
  std::vector<std::string> after;
  int index = 0;
};

std::vector<TaskInfo> ReadTasks() {
  YAML::Node root = YAML::LoadFile(SourceDir() + "/config/cells/crusher/tasks.yaml");
  std::vector<TaskInfo> r;
  int i = 0;
  for (const auto& t : root["tasks"]) {
    TaskInfo ti;
    ti.id = t["id"].as<std::string>();
    ti.branch = t["branch"].as<std::string>();
    ti.human_only = t["human_only"].as<bool>();
    for (const auto& a : t["after"]) ti.after.push_back(a.as<std::string>());
    ti.index = ++i;
    r.push_back(ti);
  }
  return r;
}

class CrusherRun {
 public:
  CrusherRun(const Model& m, std::vector<TaskInfo> tasks) : m_(m), tasks_(std::move(tasks)) {
    s_ = InitialState(m_);
    for (const auto& t : tasks_) {
      // The script: human-only tasks to the worker; the motor branch to the robot; the
      // shaft branch alternating (odd index worker, even index robot).
      script_[t.id] = t.human_only          ? "human"
                      : t.branch == "motor" ? "robot"
                                            : (t.index % 2 ? "human" : "robot");
      status_[t.id] = "pending";
    }
  }

  // The run's start, then the operator's start_signal (vtime 1 s and 2 s); returns the
  // start_signal's step result.
  const StepResult& Launch() {
    Input start;
    start.kind = InputKind::kStart;
    Feed(start);
    Input sig;
    sig.kind = InputKind::kOperator;
    sig.name = "start_signal";
    return Feed(sig);
  }

  const StepResult& Feed(Input in) {
    in.seq = seq_++;
    vtime_ += 1000000000;
    in.vtime_ns = vtime_;
    StepInPlace(m_, &s_, in, &r_);
    if (!r_.ignored) {
      if (in.kind == InputKind::kActionResult) outstanding_.erase(in.request_id);
      for (const auto& id : r_.requests_cancelled) outstanding_.erase(id);
      for (const auto& q : r_.requests) outstanding_[q.id] = q;
      for (const auto& id : r_.timers_cancelled) timers_.erase(id);
      for (const auto& t : r_.timers_armed) {
        if (t.kind == TimerKind::kAfter) timers_.insert(t.id);
      }
      if (in.kind == InputKind::kTimer) timers_.erase(in.request_id);
      for (const auto& t : r_.taken) Observe(t);
    }
    return r_;
  }

  // A result as the allocation plugin records it: decision, task (start only) and the
  // fields the model does not read (agent, policy, request, answer).
  static Input Result(const ActionRequest& q, const std::string& decision,
                      const std::string& task) {
    nlohmann::json args = nlohmann::json::parse(q.args_json);
    Input in;
    in.kind = InputKind::kActionResult;
    in.request_id = q.id;
    in.fields = {{"decision", decision},
                 {"agent", args["agent"]},
                 {"policy", "greedy"},
                 {"request", {{"agent", args["agent"]}, {"now", args["now"]}}},
                 {"answer", {{"starts", nlohmann::json::array()}, {"reason", "scripted"}}}};
    if (!task.empty()) in.fields["task"] = task;
    return in;
  }

  // The scripted allocator: the first ready task the script gives to the asking agent.
  Input Allocate(const ActionRequest& q) {
    nlohmann::json args = nlohmann::json::parse(q.args_json);
    std::string agent = args["agent"];
    bool any_left = false;
    for (const auto& t : tasks_) {
      std::string st = args["status"]["status_" + t.id];
      if (st != "pending" || script_[t.id] != agent) continue;
      any_left = true;
      bool ready = true;
      for (const auto& p : t.after) ready = ready && args["status"]["status_" + p] == "done";
      if (ready) return Result(q, "start", t.id);
    }
    return Result(q, any_left ? "wait" : "none", "");
  }

  bool Run(int max_inputs) {
    EXPECT_FALSE(Launch().ignored);
    int n = 0;
    for (; n < max_inputs && !s_.finished; ++n) {
      // The worker presses "done" every third input while busy; the rest of the time the
      // oldest request is answered; with nothing else to do, the oldest timer fires.
      if (!human_task_.empty() && (n % 3 == 2 || outstanding_.empty())) {
        Input done;
        done.kind = InputKind::kHumanSignal;
        done.name = "task_done";
        EXPECT_FALSE(Feed(done).ignored) << r_.reason;
        continue;
      }
      if (!outstanding_.empty()) {
        ActionRequest q = outstanding_.begin()->second;
        if (q.action == "allocation.allocate") {
          EXPECT_FALSE(Feed(Allocate(q)).ignored) << r_.reason;
        } else {
          Input ok;
          ok.kind = InputKind::kActionResult;
          ok.request_id = q.id;
          ok.fields = nlohmann::json::object();
          EXPECT_FALSE(Feed(ok).ignored) << q.action << ": " << r_.reason;
        }
        continue;
      }
      if (!timers_.empty()) {
        Input t;
        t.kind = InputKind::kTimer;
        t.request_id = *timers_.begin();
        Feed(t);
        continue;
      }
      ADD_FAILURE() << "stuck: nothing outstanding; active: "
                    << StateToJson(m_, s_)["active"].dump();
      return false;
    }
    return s_.finished;
  }

  void Observe(const Taken& t) {
    std::string to(StateName(m_, t.to)), from(StateName(m_, t.from));
    auto task_of = [](const std::string& state, const std::string& prefix) -> std::string {
      auto p = state.find(prefix);
      if (p == std::string::npos) return "";
      std::string rest = state.substr(p + prefix.size());
      return rest.substr(0, rest.find('.'));
    };
    std::string h = task_of(to, "assembly.human.instructing_");
    std::string r = task_of(to, "assembly.robot.exec_");
    for (const std::string& task : {h, r}) {
      if (task.empty() || status_[task] != "pending") continue;
      status_[task] = "running";
      for (const auto& ti : tasks_) {
        if (ti.id != task) continue;
        for (const auto& p : ti.after) {
          EXPECT_EQ(status_[p], "done") << task << " started before its predecessor " << p;
        }
        running_branch_[task.empty() ? "" : (h == task ? "human" : "robot")] = ti.branch;
      }
      started_order_.push_back(task);
    }
    if (!h.empty()) human_task_ = h;
    if (!r.empty()) robot_task_ = r;
    std::string hf = task_of(from, "assembly.human.instructing_");
    if (!hf.empty() && to.find("instructing_") == std::string::npos) {
      status_[hf] = "done";
      human_task_.clear();
      running_branch_.erase("human");
    }
    if (from.find("assembly.robot.exec_") == 0 && to.find("assembly.robot.exec_") != 0) {
      std::string rf = task_of(from, "assembly.robot.exec_");
      status_[rf] = "done";
      robot_task_.clear();
      running_branch_.erase("robot");
    }
    if (running_branch_.count("human") && running_branch_.count("robot") &&
        running_branch_["human"] != running_branch_["robot"]) {
      parallel_branches_ = true;
    }
  }

  const Model& m_;
  std::vector<TaskInfo> tasks_;
  State s_;
  StepResult r_;
  uint64_t seq_ = 1;
  int64_t vtime_ = 0;
  std::map<RequestId, ActionRequest> outstanding_;
  std::set<RequestId> timers_;
  std::map<std::string, std::string> script_, status_, running_branch_;
  std::string human_task_, robot_task_;
  std::vector<std::string> started_order_;
  bool parallel_branches_ = false;
};

std::shared_ptr<const Model> Crusher() {
  auto m = LoadModelFile(SourceDir() + "/config/models/crusher_unit.yaml");
  EXPECT_TRUE(m.ok()) << m.status().ToString();
  return m.ok() ? *m : nullptr;
}

TEST(CrusherModel, LoadsFromTheTasksFile) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  auto tasks = ReadTasks();
  ASSERT_EQ(tasks.size(), 28u);
  ModelSummary s = Summarize(*m);
  EXPECT_EQ(s.descriptors, 6 * 28);  // status_, by_, started_, ended_, esum_, esamples_ per task
  nlohmann::json j = ModelToJson(*m);
  EXPECT_EQ(j["domains"]["task"].size(), 28u);
  std::set<std::string> ids;
  for (const auto& st : j["states"]) ids.insert(st["id"].get<std::string>());
  for (const auto& t : tasks) {
    EXPECT_TRUE(ids.count("assembly.human.instructing_" + t.id)) << t.id;
    EXPECT_TRUE(ids.count("assembly.robot.exec_" + t.id)) << t.id;
  }
  // pick = move to object + grasp; place = move to target + release (T1).
  EXPECT_TRUE(ids.count("assembly.robot.exec_T1.s0_move_to_object"));
  EXPECT_TRUE(ids.count("assembly.robot.exec_T1.s1_grasp"));
  EXPECT_TRUE(ids.count("assembly.robot.exec_T1.s2_move_to_target"));
  EXPECT_TRUE(ids.count("assembly.robot.exec_T1.s3_release"));
}

// Replay builds a recorded model from its two recorded texts: no file is read, the
// result is the same model (same hash), and the hash covers the tasks text.
TEST(CrusherModel, LoadsFromRecordedTextsWithoutTheFiles) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  const std::string& tasks = TasksText(*m);
  ASSERT_NE(tasks.find("T28"), std::string::npos);
  std::ifstream f(SourceDir() + "/config/models/crusher_unit.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  // From "/": the relative tasks_file does not resolve, so only the given text can work.
  auto nofile = LoadModelText(ss.str(), "run_start@1", "/");
  EXPECT_FALSE(nofile.ok());
  auto r = LoadModelText(ss.str(), "run_start@1", "/", tasks);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(SourceHash(**r), SourceHash(*m));
  EXPECT_EQ(StateHash(**r, InitialState(**r)), StateHash(*m, InitialState(*m)));
  std::string edited = tasks + "\n# an edit\n";
  auto e = LoadModelText(ss.str(), "x", "/", edited);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_NE(SourceHash(**e), SourceHash(*m));
}

// The tasks file is parsed by the cell part's one parser (cell/cell.h): its checks and its
// file:line: field errors hold for the model too (docs/cell.md).
TEST(CrusherModel, TheTasksFileGoesThroughTheCellPartsParser) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  std::ifstream f(SourceDir() + "/config/models/crusher_unit.yaml");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string tasks = TasksText(*m);
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = tasks;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    return LoadModelText(ss.str(), "m.yaml", "/", t);
  };
  auto unknown = edit("  branch: shaft\n", "  branch: shaft\n  colour: red\n");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("tasks[0].colour: unknown field"), std::string::npos)
      << unknown.status().message();
  auto duration = edit("duration_s: {human: 4.0, robot: 5.2}", "duration_s: {human: -4.0}");
  ASSERT_FALSE(duration.ok());
  EXPECT_NE(duration.status().message().find("(T1).duration_s.human: expected a positive duration"),
            std::string::npos)
      << duration.status().message();
  // The model's own rule on top: a task comes after tasks listed before it.
  auto order = edit("- id: T1\n", "- id: T1\n");
  ASSERT_TRUE(order.ok()) << order.status().ToString();
  auto later = edit("  after: []\n", "  after: [T19]\n");
  ASSERT_FALSE(later.ok());
  EXPECT_NE(later.status().message().find("task T1 comes after 'T19', which is not listed before it"),
            std::string::npos)
      << later.status().message();
}

TEST(CrusherModel, ScriptedAllocationCompletesAll28TasksInParallelBranches) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  CrusherRun run(*m, ReadTasks());
  bool finished = run.Run(5000);
  EXPECT_TRUE(finished) << "started " << run.started_order_.size() << " active "
                        << StateToJson(*m, run.s_).dump();
  ASSERT_TRUE(finished);
  EXPECT_EQ(run.started_order_.size(), 28u);
  nlohmann::json d = StateToJson(*m, run.s_)["descriptors"];
  for (const auto& t : ReadTasks()) {
    EXPECT_EQ(d["status_" + t.id], "done") << t.id;
    EXPECT_EQ(d["by_" + t.id], run.script_[t.id]) << t.id;
    // Every input is one virtual second later (Feed), so times are distinct multiples
    // of 1000 ms and a task ends after it starts.
    EXPECT_GT(d["started_" + t.id].get<int>(), 0) << t.id;
    EXPECT_EQ(d["started_" + t.id].get<int>() % 1000, 0) << t.id;
    EXPECT_GT(d["ended_" + t.id], d["started_" + t.id]) << t.id;
  }
  EXPECT_TRUE(run.parallel_branches_) << "shaft and motor tasks never ran at the same time";
  EXPECT_EQ(ActiveStates(*m, run.s_), std::vector<std::string>{"done"});
}

TEST(CrusherModel, InstructionsToTheWorkerComeFromTheTasksFile) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  CrusherRun run(*m, ReadTasks());
  const StepResult& r = run.Launch();  // start (vtime 1 s), start_signal (2 s)
  ASSERT_EQ(r.requests.size(), 2u);  // one allocation request per agent
  ActionRequest human = r.requests[0].args_json.find("\"human\"") != std::string::npos
                            ? r.requests[0]
                            : r.requests[1];
  const StepResult& a = run.Feed(run.Allocate(human));
  ASSERT_EQ(a.messages.size(), 1u);
  EXPECT_EQ(a.messages[0].text, "Take the shaft and place it on the shaft in the shaft tray.");
}

TEST(CrusherModel, DecisionForAnOutOfDateRequestIsRejected) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  CrusherRun run(*m, ReadTasks());
  StepResult r = run.Launch();  // start (vtime 1 s), start_signal (2 s)
  ActionRequest human = r.requests[0], robot = r.requests[1];
  if (human.args_json.find("\"human\"") == std::string::npos) std::swap(human, robot);
  // The worker gets T1 and finishes it; the robot's request (sent before) is now stale:
  // the model re-asked on task_finished, so the old request id is not pending any more.
  run.Feed(run.Allocate(human));
  Input done;
  done.kind = InputKind::kHumanSignal;
  done.name = "task_done";
  const StepResult& f = run.Feed(done);
  ASSERT_FALSE(f.ignored);
  EXPECT_NE(std::find(f.requests_cancelled.begin(), f.requests_cancelled.end(), robot.id),
            f.requests_cancelled.end());
  Input stale;
  stale.kind = InputKind::kActionResult;
  stale.request_id = robot.id;
  stale.fields = {{"decision", "start"}, {"task", "T2"}};
  const StepResult& s = run.Feed(stale);
  EXPECT_TRUE(s.ignored);
  EXPECT_NE(s.reason.find("not pending"), std::string::npos) << s.reason;
  // A decision naming a task that is not ready falls to the else branch (wait).
  ActionRequest fresh = run.outstanding_.rbegin()->second;
  Input wrong;
  wrong.kind = InputKind::kActionResult;
  wrong.request_id = fresh.id;
  wrong.fields = {{"decision", "start"}, {"task", "T28"}};
  const StepResult& w = run.Feed(wrong);
  ASSERT_FALSE(w.ignored) << w.reason;
  ASSERT_EQ(w.taken.size(), 1u);
  EXPECT_NE(std::string(StateName(*m, w.taken[0].to)).find("waiting"), std::string::npos);
}

// The args of an allocation request: agent, now and the six groups, by task (the esum
// group is sent as `energy`, esamples as `samples`).
nlohmann::json ExpectedArgs(const std::vector<TaskInfo>& tasks, const std::string& agent, int now,
                            const std::map<std::string, nlohmann::json>& changed) {
  nlohmann::json j = {{"agent", agent}, {"now", now}};
  for (const auto& t : tasks) {
    j["status"]["status_" + t.id] = "pending";
    j["by"]["by_" + t.id] = "none";
    j["started"]["started_" + t.id] = 0;
    j["ended"]["ended_" + t.id] = 0;
    j["energy"]["esum_" + t.id] = 0;
    j["samples"]["esamples_" + t.id] = 0;
  }
  for (const auto& [name, value] : changed) {
    std::string group = name.substr(0, name.find('_'));
    if (group == "esum") group = "energy";
    if (group == "esamples") group = "samples";
    j[group][name] = value;
  }
  return j;
}

// issue 5: the worker's joint-angle samples feed the workload. In instructing_T1 a
// human.posture for T1 invokes allocation.energy with its angles (targetless: the state
// is not left, so a second sample does not cancel the first's request); each result adds
// energy_uj to esum_T1 and one to esamples_T1; a sample for another task is not taken;
// task_done still ends T1; the next allocation request carries both sums.
TEST(CrusherModel, PostureSamplesOfTheWorkersTaskAddUpItsMeasuredEnergy) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  auto tasks = ReadTasks();
  CrusherRun run(*m, tasks);
  StepResult r = run.Launch();  // start (vtime 1 s), start_signal (2 s)
  ASSERT_EQ(r.requests.size(), 2u);
  ActionRequest human = r.requests[0];
  if (human.args_json.find("\"human\"") == std::string::npos) human = r.requests[1];
  ASSERT_FALSE(run.Feed(CrusherRun::Result(human, "start", "T1")).ignored);

  auto posture = [](const std::string& task, int trunk) {
    Input in;
    in.kind = InputKind::kObservation;
    in.name = "human.posture";
    in.fields = {{"task", task},     {"sample", 0},         {"trunk", trunk},
                 {"neck", 25},       {"shoulder_left", 30}, {"shoulder_right", 31},
                 {"elbow_left", 95}, {"elbow_right", 96},   {"wrist_left", 12},
                 {"wrist_right", 11}};
    return in;
  };
  const StepResult& p1 = run.Feed(posture("T1", 20));
  ASSERT_FALSE(p1.ignored) << p1.reason;
  ASSERT_EQ(p1.requests.size(), 1u);
  const ActionRequest e1 = p1.requests[0];
  EXPECT_EQ(e1.action, "allocation.energy");
  EXPECT_EQ(nlohmann::json::parse(e1.args_json), nlohmann::json({{"trunk", 20},
                                                                 {"neck", 25},
                                                                 {"shoulder_left", 30},
                                                                 {"shoulder_right", 31},
                                                                 {"elbow_left", 95},
                                                                 {"elbow_right", 96},
                                                                 {"wrist_left", 12},
                                                                 {"wrist_right", 11}}));
  // A second sample before the first is scored: its own request, the first not cancelled.
  const StepResult& p2 = run.Feed(posture("T1", 22));
  ASSERT_FALSE(p2.ignored) << p2.reason;
  EXPECT_TRUE(p2.requests_cancelled.empty());
  ASSERT_EQ(p2.requests.size(), 1u);
  const ActionRequest e2 = p2.requests[0];
  // A sample naming another task is not the worker's current one: not taken.
  EXPECT_TRUE(run.Feed(posture("T2", 20)).ignored);

  auto energy = [](const ActionRequest& q, int uj) {
    Input in;
    in.kind = InputKind::kActionResult;
    in.request_id = q.id;
    in.fields = {{"energy_uj", uj}, {"energy", uj / 1e6}, {"joints", nlohmann::json::object()}};
    return in;
  };
  ASSERT_FALSE(run.Feed(energy(e2, 300000)).ignored);
  ASSERT_FALSE(run.Feed(energy(e1, 250000)).ignored);
  nlohmann::json d = StateToJson(*m, run.s_)["descriptors"];
  EXPECT_EQ(d["esum_T1"], 550000);
  EXPECT_EQ(d["esamples_T1"], 2);
  EXPECT_EQ(d["status_T1"], "human");
  bool instructing = false;
  for (const auto& a : ActiveStates(*m, run.s_))
    instructing = instructing || a == "assembly.human.instructing_T1";
  EXPECT_TRUE(instructing);

  Input done;
  done.kind = InputKind::kHumanSignal;
  done.name = "task_done";
  const StepResult& f = run.Feed(done);
  ASSERT_FALSE(f.ignored) << f.reason;
  d = StateToJson(*m, run.s_)["descriptors"];
  EXPECT_EQ(d["status_T1"], "done");
  bool carried = false;
  for (const auto& q : f.requests) {
    if (q.action != "allocation.allocate") continue;
    const auto args = nlohmann::json::parse(q.args_json);
    EXPECT_EQ(args["energy"]["esum_T1"], 550000);
    EXPECT_EQ(args["samples"]["esamples_T1"], 2);
    EXPECT_EQ(args["samples"]["esamples_T2"], 0);
    carried = true;
  }
  EXPECT_TRUE(carried);
}

TEST(CrusherModel, AllocationArgsCarryWhoDidWhatAndWhen) {
  auto m = Crusher();
  ASSERT_TRUE(m);
  auto tasks = ReadTasks();
  // The robot's task: the first one without predecessors that the robot may do, not T1.
  std::string rt;
  for (const auto& t : tasks) {
    if (rt.empty() && t.id != "T1" && t.after.empty() && !t.human_only) rt = t.id;
  }
  ASSERT_FALSE(rt.empty());
  CrusherRun run(*m, tasks);
  StepResult r = run.Launch();  // start (vtime 1 s), start_signal (2 s)
  ASSERT_EQ(r.requests.size(), 2u);
  ActionRequest human = r.requests[0], robot = r.requests[1];
  if (human.args_json.find("\"human\"") == std::string::npos) std::swap(human, robot);
  EXPECT_EQ(nlohmann::json::parse(human.args_json), ExpectedArgs(tasks, "human", 2000, {}));
  EXPECT_EQ(nlohmann::json::parse(robot.args_json), ExpectedArgs(tasks, "robot", 2000, {}));
  EXPECT_EQ(human.args_json, ExpectedArgs(tasks, "human", 2000, {}).dump());  // canonical

  // The worker takes T1 at 3 s, the robot takes rt at 4 s.
  const StepResult& h = run.Feed(CrusherRun::Result(human, "start", "T1"));
  ASSERT_FALSE(h.ignored) << h.reason;
  const StepResult& g = run.Feed(CrusherRun::Result(robot, "start", rt));
  ASSERT_FALSE(g.ignored) << g.reason;
  nlohmann::json d = StateToJson(*m, run.s_)["descriptors"];
  EXPECT_EQ(d["status_T1"], "human");
  EXPECT_EQ(d["by_T1"], "human");
  EXPECT_EQ(d["started_T1"], 3000);
  EXPECT_EQ(d["ended_T1"], 0);
  EXPECT_EQ(d["status_" + rt], "robot");
  EXPECT_EQ(d["by_" + rt], "robot");
  EXPECT_EQ(d["started_" + rt], 4000);
  EXPECT_EQ(d["ended_" + rt], 0);

  // The robot's elementary tasks succeed one per second until it asks again.
  ActionRequest next;
  for (int i = 0; i < 20 && next.action.empty(); ++i) {
    ASSERT_EQ(run.outstanding_.size(), 1u);
    ActionRequest q = run.outstanding_.begin()->second;
    ASSERT_EQ(q.action.rfind("motion.", 0), 0u) << q.action;
    Input ok;
    ok.kind = InputKind::kActionResult;
    ok.request_id = q.id;
    ok.fields = nlohmann::json::object();
    const StepResult& s = run.Feed(ok);
    ASSERT_FALSE(s.ignored) << s.reason;
    for (const auto& req : s.requests) {
      if (req.action == "allocation.allocate") next = req;
    }
  }
  ASSERT_EQ(next.action, "allocation.allocate");
  int ended = static_cast<int>(run.vtime_ / 1000000);
  EXPECT_EQ(nlohmann::json::parse(next.args_json), ExpectedArgs(tasks, "robot", ended,
                                                                {{"status_T1", "human"},
                                                                 {"by_T1", "human"},
                                                                 {"started_T1", 3000},
                                                                 {"status_" + rt, "done"},
                                                                 {"by_" + rt, "robot"},
                                                                 {"started_" + rt, 4000},
                                                                 {"ended_" + rt, ended}}));

  // A wait without task (plus the plugin's extra fields) is taken: the robot waits.
  const StepResult& w = run.Feed(CrusherRun::Result(next, "wait", ""));
  ASSERT_FALSE(w.ignored) << w.reason;
  EXPECT_EQ(StateName(*m, w.taken.at(0).to), "assembly.robot.waiting");

  // The worker presses done: T1 ends now, and both regions ask again with it.
  Input done;
  done.kind = InputKind::kHumanSignal;
  done.name = "task_done";
  const StepResult& f = run.Feed(done);
  ASSERT_FALSE(f.ignored) << f.reason;
  int t1_end = static_cast<int>(run.vtime_ / 1000000);
  ASSERT_EQ(f.requests.size(), 2u);
  const std::vector<ActionRequest> asks = f.requests;  // f is overwritten by the next Feed
  std::map<std::string, nlohmann::json> changed = {
      {"status_T1", "done"},   {"by_T1", "human"},       {"started_T1", 3000},
      {"ended_T1", t1_end},    {"status_" + rt, "done"}, {"by_" + rt, "robot"},
      {"started_" + rt, 4000}, {"ended_" + rt, ended}};
  for (const auto& q : asks) {
    std::string agent = nlohmann::json::parse(q.args_json)["agent"];
    EXPECT_EQ(nlohmann::json::parse(q.args_json), ExpectedArgs(tasks, agent, t1_end, changed))
        << agent;
  }
  // A none without task ends the asking region.
  const StepResult& n = run.Feed(CrusherRun::Result(asks[0], "none", ""));
  ASSERT_FALSE(n.ignored) << n.reason;
  EXPECT_NE(std::string(StateName(*m, n.taken.at(0).to)).find(".finished"), std::string::npos);
  // A start without task is not a usable decision: the else branch (waiting).
  const StepResult& e = run.Feed(CrusherRun::Result(asks[1], "start", ""));
  ASSERT_FALSE(e.ignored) << e.reason;
  EXPECT_NE(std::string(StateName(*m, e.taken.at(0).to)).find(".waiting"), std::string::npos);
}

}  // namespace
}  // namespace hrc::model
