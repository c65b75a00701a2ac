// cell/cell_test.cc — the cell description: loaders, every error path, the JSON form.
#include "cell/cell.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hrc::cell {
namespace {
namespace fs = std::filesystem;

std::string SourceDir() {
  const char* s = std::getenv("HRC_SOURCE_DIR");
  return s ? s : ".";
}
std::string ConfigDir() { return SourceDir() + "/config"; }

std::string Read(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A scratch directory with a cell file in it; testdata is copied beside it.
class CellDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("hrc_cell_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const char* f : {"arm.urdf", "scene.yaml"}) {
      fs::copy_file(SourceDir() + "/cell/testdata/" + f, dir_ / f);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  Result<Description> Load(const std::string& cell_text) {
    Write("cell.yaml", cell_text);
    return LoadFromCellFile(cell_text, (dir_ / "cell.yaml").string(), "t");
  }
  // The error message of loading `cell_text`, "" when it loads.
  std::string Error(const std::string& cell_text) {
    auto r = Load(cell_text);
    return r.ok() ? std::string() : r.status().message();
  }
  fs::path dir_;
};

constexpr const char* kAgent =
    "{id: w, kind: human, base_position_mm: [0, 0, 0], payload_kg: 10, precision_mm: 1,"
    " reach_mm: 900, speed_mm_s: 1000, force_range_n: [0, 100], gripper_types: [hand],"
    " gripping_force_n: 100, tools: []}";
constexpr const char* kObjects =
    "{objects: [{id: o, weight_kg: 1, position_mm: [0, 0, 0], dimension_mm: [1, 1, 1],"
    " grasp_types: [hand], grasping_status: 0}], locations: [{id: l, position_mm: [1, 2, 3]}]}";

std::string Task(const std::string& id, const std::string& after, const std::string& extra = "") {
  return "  - {id: " + id + ", name: n, branch: b, after: [" + after +
         "], human_only: false, instruction: i, duration_s: {human: 1, robot: null},"
         " ergonomics: {trunk: 0}, subtasks: [{name: pick, elementary: [{kind: grasp, object: "
         "o}]}]" +
         extra + "}\n";
}

TEST(Sha256, StandardExamples) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(ConfigTree, LoadsTheCrusherCell) {
  auto d = LoadConfigTree(ConfigDir(), "crusher");
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_EQ(d->tasks.size(), 28u);
  ASSERT_EQ(d->agents.size(), 2u);
  EXPECT_EQ(d->agents[0].id, "human");
  EXPECT_EQ(d->agents[1].kind, AgentKind::kRobot);
  ASSERT_NE(d->HumanWorkload(), nullptr);
  EXPECT_EQ(d->HumanWorkload()->rest_deg.at("elbow_left"), 80);
  const TaskSpec* t1 = d->FindTask("T1");
  ASSERT_NE(t1, nullptr);
  EXPECT_EQ(t1->ergonomics_profile, "p_low_reach");
  EXPECT_EQ(t1->posture.at("trunk"), 30);
  EXPECT_EQ(*t1->duration_robot_s, 5.2);
  EXPECT_GT(t1->line, 1);
  EXPECT_TRUE(d->objects.count("shaft"));
  EXPECT_TRUE(d->locations.count("shaft_tray"));
  auto missing = LoadConfigTree(ConfigDir(), "nosuchcell");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("objects/nosuchcell.yaml: no such file"),
            std::string::npos);
}

// The crusher cell file's description: section gives what the file tree gives.
TEST(CellFile, CrusherDescriptionMatchesTheFileTree) {
  const std::string file = ConfigDir() + "/cells/crusher.yaml";
  auto d = LoadFromCellFile(Read(file), file, "crusher");
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  auto tree = LoadConfigTree(ConfigDir(), "crusher");
  ASSERT_TRUE(tree.ok());
  EXPECT_EQ(CanonicalJson(*d), CanonicalJson(*tree));
}

TEST_F(CellDir, NoDescriptionSectionIsEmpty) {
  auto d = Load("name: x\nmodel: m.yaml\n");
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  EXPECT_TRUE(d->empty());
  EXPECT_EQ(d->name, "t");
}

TEST_F(CellDir, EverySectionInlineAndFromFilesRoundTripsThroughJson) {
  Write("objects.yaml", std::string("version: 1\n") +
                            "objects: [{id: o, weight_kg: 1, position_mm: [0, 0, 0],"
                            " dimension_mm: [1, 1, 1], grasp_types: [hand], grasping_status: 0}]\n"
                            "locations: [{id: l, position_mm: [1, 2, 3]}]\n");
  Write("tasks.yaml", "version: 1\nergonomic_profiles: {p: {trunk: 20}}\ntasks:\n" + Task("A", "") +
                          Task("B", "A"));
  auto d = Load(std::string("description:\n") + "  agents: [" + kAgent +
                "]\n"
                "  objects: objects.yaml\n"
                "  tasks: tasks.yaml\n"
                "  robots:\n"
                "    - {id: arm, urdf: arm.urdf, base: {xyz: [0, 0, 0.72], rpy: [0, 0, 1.5]}}\n"
                "  scene: scene.yaml\n"
                "  cameras:\n"
                "    - {id: head, mount: {robot: arm, link: tool}, pose: {xyz: [0, 0, 0.1]},"
                " width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5,"
                " distortion: [0, 0, 0, 0, 0], rate_hz: 30, encodings: [rgb8, depth16],"
                " depth_range_m: [0.4, 4]}\n");
  ASSERT_TRUE(d.ok()) << d.status().ToString();
  ASSERT_EQ(d->robots.size(), 1u);
  EXPECT_EQ(d->robots[0].urdf, "arm.urdf");
  EXPECT_EQ(d->robots[0].urdf_sha256, Sha256Hex(Read(SourceDir() + "/cell/testdata/arm.urdf")));
  EXPECT_EQ(d->robots[0].base.rpy[2], 1.5);
  ASSERT_EQ(d->scene.size(), 2u);
  EXPECT_EQ(d->scene[1].shape, Shape::kBox);
  EXPECT_EQ(d->scene[1].size_m[2], 0.72);
  ASSERT_EQ(d->cameras.size(), 1u);
  EXPECT_EQ(d->cameras[0].mount.link, "tool");
  EXPECT_EQ(d->cameras[0].encodings.size(), 2u);
  EXPECT_EQ(d->tasks[1].after, std::vector<std::string>{"A"});
  // JSON form: no absolute path, and back to the same bytes.
  const std::string j = CanonicalJson(*d);
  EXPECT_EQ(j.find(dir_.string()), std::string::npos);
  auto back = FromJsonText(j);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(CanonicalJson(*back), j);
  EXPECT_EQ(back->cameras[0].fx, 525);
  EXPECT_EQ(back->robots[0].urdf_text, d->robots[0].urdf_text);
}

// Every YAML error path names the file, the line and the field.
TEST_F(CellDir, YamlErrorsNameFileLineAndField) {
  Write("notes.txt", "not a robot\n");
  Write("bad.yaml", "scene: [{id: a, shape: cone}]\n");
  const std::string agents = std::string("  agents: [") + kAgent + "]\n";
  const std::string objects = std::string("  objects: ") + kObjects + "\n";
  const std::string head = "description:\n" + agents + objects;
  auto tasks = [&](const std::string& body) {
    return head + "  tasks:\n    version: 1\n    tasks:\n" + "  " + body;
  };
  struct Case {
    std::string cell, want;
  };
  const std::string f = "cell.yaml:";
  const Case cases[] = {
      {"description: [\n", f + "2: "},  // YAML syntax
      {"description:\n  agent: []\n", f + "2: description.agent: unknown field"},
      {"description:\n  agents: x\n", f + "2: description.agents: expected a list"},
      {"description:\n  agents: [{id: a, kind: alien}]\n",
       f + "2: description.agents[0].kind: expected human or robot, got 'alien'"},
      {"description:\n  agents: [{id: a, kind: robot}]\n",
       f + "2: description.agents[0].base_position_mm: missing"},
      {"description:\n  agents: [nosuch.yaml]\n", "nosuch.yaml: no such file"},
      {"description:\n  agents: [" + std::string(kAgent) + ", " + kAgent + "]\n",
       "duplicate agent id 'w'"},
      {"description:\n  agents: [{id: a, kind: robot, base_position_mm: [0, 0], payload_kg: 1}]\n",
       "description.agents[0].base_position_mm: expected [x, y, z]"},
      {"description:\n  agents: [{id: a, kind: robot, base_position_mm: [0, 0, x]}]\n",
       "description.agents[0].base_position_mm[2]: expected a number, got 'x'"},
      {"description:\n  objects: {objects: [{id: o}]}\n",
       "description.objects.objects[0].weight_kg: missing"},
      {"description:\n  objects: {objects: [], colour: red}\n",
       "description.objects.colour: unknown field"},
      {"description:\n  objects: {objects: [], locations: [{id: l, position_mm: [0, 0, 0]},"
       " {id: l, position_mm: [0, 0, 0]}]}\n",
       "duplicate location id 'l'"},
      {tasks(Task("A", "")) + "  robots: []\n", ""},  // the control case loads
      {tasks(Task("A", "B")), "description.tasks.tasks[0] (A).after: unknown task 'B'"},
      {tasks(Task("A", "B") + "  " + Task("B", "A")), "precedence cycle"},
      {tasks(Task("A", "") + "  " + Task("A", "")), "duplicate task id 'A'"},
      {tasks(Task("A", "", ", colour: red")), "description.tasks.tasks[0].colour: unknown field"},
      {head + "  tasks: {version: 2, tasks: []}\n", f + "4: description.tasks.version: expected 1"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: -1}, ergonomics: p,"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o}]}]}]}\n",
       "(A).duration_s.human: expected a positive duration"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: p,"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o}]}]}]}\n",
       "(A).ergonomics: unknown profile 'p'"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: null}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o}]}]}]}\n",
       "(A).duration_s: no agent can do it"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: maybe, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o}]}]}]}\n",
       "(A).human_only: expected true or false, got 'maybe'"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: weld, object: o}]}]}]}\n",
       "(A).subtasks[0].elementary[0].kind: unknown kind 'weld'"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o,"
              " requires: {colour: red}}]}]}]}\n",
       "elementary[0].requires.colour: unknown requirement"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: []}]}\n",
       "(A).subtasks: expected a non-empty list"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: nosuch}]}]}]}\n",
       "elementary[0].object: unknown object 'nosuch'"},
      {head + "  tasks: {version: 1, tasks: [{id: A, name: n, branch: b, after: [],"
              " human_only: false, instruction: i, duration_s: {human: 1}, ergonomics: {},"
              " subtasks: [{name: s, elementary: [{kind: grasp, object: o, target: x}]}]}]}\n",
       "elementary[0].target: unknown location 'x'"},
      {"description:\n  robots: [{id: r, urdf: nosuch.urdf}]\n",
       f + "2: description.robots[0].urdf: "},
      {"description:\n  robots: [{id: r, urdf: notes.txt}]\n", "has no <robot> element"},
      {"description:\n  robots: [{id: r, urdf: arm.urdf, agent: nobody}]\n",
       "robots[0] (r).agent: unknown agent 'nobody'"},
      {"description:\n  robots: [{id: r, urdf: arm.urdf}, {id: r, urdf: arm.urdf}]\n",
       "description.robots[1].id: duplicate robot id 'r'"},
      {"description:\n  robots: [{id: r, urdf: arm.urdf, base: {xyz: [0, 0]}}]\n",
       "description.robots[0].base.xyz: expected [x, y, z]"},
      {"description:\n  robots: [{id: r, urdf: arm.urdf, base: {quat: [0, 0, 0, 1]}}]\n",
       "description.robots[0].base.quat: unknown field"},
      {"description:\n  robots: {id: r}\n", "description.robots: expected a list"},
      {"description:\n  scene: bad.yaml\n", "bad.yaml:1: scene[0].shape: unknown shape 'cone'"},
      {"description:\n  scene: nosuch.yaml\n", f + "2: description.scene: "},
      {"description:\n  scene: [{id: t, shape: box, size_m: [1, 0, 1]}]\n",
       "description.scene[0].size_m: every extent of a box must be positive"},
      {"description:\n  scene: [{id: t, shape: box}]\n", "description.scene[0].size_m: missing"},
      {"description:\n  scene: [{id: t, shape: capsule, radius_m: 0.1}]\n",
       "description.scene[0].length_m: missing"},
      {"description:\n  scene: [{id: t, shape: cylinder, radius_m: 0, length_m: 1}]\n",
       "description.scene[0].radius_m: must be positive"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1, length_m: 1}]\n",
       "description.scene[0].length_m: not a field of a sphere"},
      {"description:\n  scene: [{id: t, shape: box, size_m: [1, 1, 1], radius_m: 1}]\n",
       "description.scene[0].radius_m: not a field of a box"},
      {"description:\n  scene: [{id: t, shape: plane, mass_kg: 1}]\n",
       "description.scene[0].mass_kg: a plane is static"},
      {"description:\n  scene: [{id: t, shape: plane, size_m: [-1, 1]}]\n",
       "description.scene[0].size_m: extents must not be negative"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1, rgba: [1, 1, 2, 1]}]\n",
       "description.scene[0].rgba: each of r, g, b, a must be in [0, 1]"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1, frame: world}]\n",
       "description.scene[0].frame: expected cell or {robot, link}"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1, frame: {robot: r, link: l}}]\n",
       "scene[0] (t).frame.robot: unknown robot 'r'"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1, object: o}]\n",
       "scene[0] (t).object: unknown object 'o'"},
      {"description:\n  scene: [{id: t, shape: sphere, radius_m: 1}, {id: t, shape: plane}]\n",
       "description.scene[1].id: duplicate scene id 't'"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [jpeg]}]\n",
       "description.cameras[0].encodings[0]: unknown encoding 'jpeg'"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: []}]\n",
       "description.cameras[0].encodings: expected at least one"},
      {"description:\n  cameras: [{id: c, width: 640.5, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8]}]\n",
       "description.cameras[0].width: expected a whole number of pixels"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 0, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8]}]\n",
       "description.cameras[0].fx: must be positive"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8], distortion: [1, 2]}]\n",
       "description.cameras[0].distortion: expected [k1, k2, p1, p2]"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8], depth_range_m: [2, 1]}]\n",
       "description.cameras[0].depth_range_m: expected [min, max]"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8], mount: {robot: r, link: l}}]\n",
       "cameras[0] (c).mount.robot: unknown robot 'r'"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " rate_hz: 30, encodings: [rgb8]}, {id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0,"
       " cy: 0, rate_hz: 30, encodings: [rgb8]}]\n",
       "description.cameras[1].id: duplicate camera id 'c'"},
      {"description:\n  cameras: [{id: c, width: 640, height: 480, fx: 1, fy: 1, cx: 0, cy: 0,"
       " encodings: [rgb8]}]\n",
       "description.cameras[0].rate_hz: missing"},
  };
  for (const Case& c : cases) {
    std::string got = Error(c.cell);
    if (c.want.empty()) {
      EXPECT_EQ(got, "") << c.cell;
    } else {
      EXPECT_NE(got.find(c.want), std::string::npos)
          << "cell file:\n"
          << c.cell << "error: " << got << "\nwanted: " << c.want;
    }
  }
}

TEST(AgentFile, WorkloadErrors) {
  const std::string base =
      "id: h\nkind: human\nbase_position_mm: [0, 0, 0]\npayload_kg: 1\nprecision_mm: 1\n"
      "reach_mm: 1\nspeed_mm_s: 1\nforce_range_n: [0, 1]\ngripper_types: []\n"
      "gripping_force_n: 1\ntools: []\n";
  EXPECT_TRUE(ParseAgent(base, "h.yaml").ok());
  auto same = ParseAgent(base +
                             "workload: {energy_at_edges: 0.5, joints: {trunk: {rest_deg: 0,"
                             " edge_deg: 0}}}\n",
                         "h.yaml");
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.status().message().find("h.yaml:12: workload.joints.trunk.edge_deg: must differ"),
            std::string::npos)
      << same.status().message();
  auto robot = ParseAgent("id: r\nkind: robot\n" + base.substr(base.find("base_position_mm")) +
                              "workload: {energy_at_edges: 1, joints: {}}\n",
                          "r.yaml");
  ASSERT_FALSE(robot.ok());
  EXPECT_NE(robot.status().message().find("r.yaml:12: workload: only a human agent"),
            std::string::npos)
      << robot.status().message();
  auto range = ParseAgent(base.substr(0, base.find("force_range_n")) +
                              "force_range_n: [5, 1]\ngripper_types: []\n"
                              "gripping_force_n: 1\ntools: []\n",
                          "h.yaml");
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.status().message().find("h.yaml:8: force_range_n: expected [min, max]"),
            std::string::npos);
  auto neg = ParseAgent(base.substr(0, base.find("payload_kg")) + "payload_kg: -1\n" +
                            base.substr(base.find("precision_mm")),
                        "h.yaml");
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find("h.yaml:4: payload_kg: must not be negative"),
            std::string::npos);
}

TEST(TasksFile, LinesOfTheRealFileAndItsErrors) {
  auto t = ParseTasks(Read(ConfigDir() + "/cells/crusher/tasks.yaml"), "tasks.yaml");
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_EQ(t->cell, "crusher");
  EXPECT_EQ(t->tasks.size(), 28u);
  // Object names are not checked by ParseTasks alone (the task model has no objects).
  auto alone = ParseTasks("version: 1\ntasks:\n" + Task("A", ""), "t.yaml");
  ASSERT_TRUE(alone.ok()) << alone.status().ToString();
  EXPECT_EQ(alone->tasks[0].line, 3);
  auto bad = ParseTasks("version: 1\ntasks:\n" + Task("A", "") + Task("B", "C"), "t.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("t.yaml:4: tasks[1] (B).after: unknown task 'C'"),
            std::string::npos)
      << bad.status().message();
  auto syntax = ParseTasks("version: 1\ntasks: [\n", "t.yaml");
  ASSERT_FALSE(syntax.ok());
  EXPECT_NE(syntax.status().message().find("t.yaml:3: "), std::string::npos)
      << syntax.status().message();
  auto nolist = ParseTasks("version: 1\ntasks: {}\n", "t.yaml");
  ASSERT_FALSE(nolist.ok());
  EXPECT_NE(nolist.status().message().find("t.yaml:2: tasks: expected a list"), std::string::npos);
  auto nover = ParseTasks("tasks: []\n", "t.yaml");
  ASSERT_FALSE(nover.ok());
  EXPECT_NE(nover.status().message().find("t.yaml:1: version: missing"), std::string::npos)
      << nover.status().message();
  auto empty = ParseTasks("", "t.yaml");
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("t.yaml:0: (root)"), std::string::npos)
      << empty.status().message();
}

TEST(TextsAndObjects, ErrorsOfTheOldEntryPoints) {
  auto r = ParseTexts("x", {"id: a\nkind: alien\n"}, "objects: []\n", "version: 1\ntasks: []\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("agent file 0:2: kind"), std::string::npos);
  auto dup = ParseTexts("x", {std::string(kAgent), std::string(kAgent)}, "objects: []\n",
                        "version: 1\ntasks: []\n");
  ASSERT_FALSE(dup.ok());
  EXPECT_NE(dup.status().message().find("duplicate agent id 'w'"), std::string::npos);
  std::map<std::string, ObjectInfo> o;
  std::map<std::string, Location> l;
  Status s = ParseObjects(
      "objects: [{id: a, weight_kg: 1, position_mm: [0, 0, 0], dimension_mm:"
      " [1, 1, 1], grasp_types: [], grasping_status: 2}]\n",
      "o.yaml", &o, &l);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("o.yaml:1: objects[0].grasping_status: expected 0 (free) or 1"),
            std::string::npos)
      << s.message();
  Status d =
      ParseObjects(std::string("objects: [") +
                       "{id: a, weight_kg: 1, position_mm: [0, 0, 0], dimension_mm: [1, 1, 1],"
                       " grasp_types: [], grasping_status: 0},"
                       "{id: a, weight_kg: 1, position_mm: [0, 0, 0], dimension_mm: [1, 1, 1],"
                       " grasp_types: [], grasping_status: 0}]\n",
                   "o.yaml", &o, &l);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.message().find("duplicate object id 'a'"), std::string::npos);
}

// FromJson reads only ToJson's form: each changed field is named by its JSON path.
TEST(Json, ErrorsNameThePath) {
  auto d = LoadConfigTree(ConfigDir(), "crusher");
  ASSERT_TRUE(d.ok());
  const nlohmann::json good = ToJson(*d);
  ASSERT_TRUE(FromJson(good).ok());
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    std::string want;
  };
  const Case cases[] = {
      {[](nlohmann::json& j) { j["version"] = 2; }, "cell description: version: expected 1"},
      {[](nlohmann::json& j) { j.erase("tasks"); }, "cell description: tasks: missing"},
      {[](nlohmann::json& j) { j["colour"] = 1; }, "cell description: colour: unknown field"},
      {[](nlohmann::json& j) { j["tasks"][3]["duration_s"]["human"] = "x"; },
       "cell description: tasks[3].duration_s.human: expected a number"},
      {[](nlohmann::json& j) { j["agents"][0]["kind"] = "alien"; },
       "cell description: agents[0].kind: expected human or robot"},
      {[](nlohmann::json& j) {
         j["agents"][0]["base_position_mm"] = {1, 2};
       },
       "cell description: agents[0].base_position_mm: expected 3 numbers"},
      {[](nlohmann::json& j) { j["objects"][1]["id"] = j["objects"][0]["id"]; },
       "cell description: objects[1].id: duplicate object id"},
      {[](nlohmann::json& j) { j["locations"][1]["id"] = j["locations"][0]["id"]; },
       "cell description: locations[1].id: duplicate location id"},
      {[](nlohmann::json& j) { j["tasks"][0]["subtasks"][0]["elementary"][0]["object"] = "zz"; },
       "cell description: tasks[0] (T1).subtasks[0].elementary[0].object: unknown object 'zz'"},
      {[](nlohmann::json& j) { j["tasks"][0]["human_only"] = 1; },
       "cell description: tasks[0].human_only: expected true or false"},
      {[](nlohmann::json& j) { j["name"] = 5; }, "cell description: name: expected a string"},
      {[](nlohmann::json& j) { j["agents"] = nlohmann::json::object(); },
       "cell description: agents: expected an array"},
      {[](nlohmann::json& j) {
         j["robots"] = {{{"id", "r"},
                         {"agent", ""},
                         {"urdf", "r.urdf"},
                         {"urdf_text", "<robot/>"},
                         {"urdf_sha256", "00"},
                         {"base", {{"xyz", {0, 0, 0}}, {"rpy", {0, 0, 0}}}}}};
       },
       "cell description: robots[0] (r).urdf_sha256: does not match"},
      {[](nlohmann::json& j) {
         j["scene"] = {{{"id", "s"}, {"shape", "cone"}}};
       },
       "cell description: scene[0].shape: unknown shape 'cone'"},
      {[](nlohmann::json& j) {
         j["cameras"] = {{{"id", "c"},
                          {"mount", "cell"},
                          {"pose", {{"xyz", {0, 0, 0}}, {"rpy", {0, 0, 0}}}},
                          {"width", 0}}};
       },
       "cell description: cameras[0].width: expected 1..65535 pixels"},
      {[](nlohmann::json& j) {
         j["cameras"] = {{{"id", "c"}, {"mount", "world"}}};
       },
       "cell description: cameras[0].mount: expected \"cell\" or {robot, link}"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = good;
    c.edit(j);
    auto r = FromJson(j);
    ASSERT_FALSE(r.ok()) << c.want;
    EXPECT_NE(r.status().message().find(c.want), std::string::npos)
        << r.status().message() << "\nwanted: " << c.want;
  }
  auto notjson = FromJsonText("{");
  ASSERT_FALSE(notjson.ok());
  EXPECT_NE(notjson.status().message().find("not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace hrc::cell
