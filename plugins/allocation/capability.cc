// plugins/allocation/capability.cc — Eqs. 2-3 of paper 001 over the cell's config.
#include "plugins/allocation/capability.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hrc::alloc {
namespace {

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

double Distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool Has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

ElementaryCapability EvaluateElementary(const Elementary& e, const AgentInfo& a, const Cell& cell) {
  ElementaryCapability out{e.kind, e.object, e.target, 1, ""};
  auto fail = [&](std::string why) {
    if (out.c == 1) {
      out.c = 0;
      out.failed = std::move(why);
    }
  };
  const Requirements& r = e.requires_;
  auto obj = cell.objects.find(e.object);
  const ObjectInfo* o = obj == cell.objects.end() ? nullptr : &obj->second;
  if (!o) fail("unknown object '" + e.object + "'");
  const Location* loc = nullptr;
  if (!e.target.empty()) {
    auto it = cell.locations.find(e.target);
    if (it == cell.locations.end())
      fail("unknown location '" + e.target + "'");
    else
      loc = &it->second;
  }
  // Reach: where the agent's hand must go.
  bool moves = e.kind == "move_to_object" || e.kind == "move_to_target" || e.kind == "screw" ||
               e.kind == "connect";
  if (moves) {
    double need = 0;
    if (r.reach_mm) {
      need = *r.reach_mm;
    } else if (e.kind == "move_to_object" && o) {
      need = Distance(a.base_position_mm, o->position_mm);
    } else if (loc) {
      need = Distance(a.base_position_mm, loc->position_mm);
    }
    if (need > a.reach_mm) fail("reach: " + Fmt(need) + " mm > " + Fmt(a.reach_mm) + " mm");
  }
  if (e.kind == "grasp" && o) {
    double payload = r.payload_kg ? *r.payload_kg : o->weight_kg;
    if (payload > a.payload_kg)
      fail("payload: " + Fmt(payload) + " kg > " + Fmt(a.payload_kg) + " kg");
    bool any = false;
    for (const auto& g : a.gripper_types) any = any || Has(o->grasp_types, g);
    if (!any) fail("gripper: none of the agent's grippers fits " + e.object);
    if (o->grasping_status != 0) fail("grasping status: " + e.object + " is already grasped");
  }
  if (r.payload_kg && e.kind != "grasp" && *r.payload_kg > a.payload_kg)
    fail("payload: " + Fmt(*r.payload_kg) + " kg > " + Fmt(a.payload_kg) + " kg");
  if (r.gripper && !Has(a.gripper_types, *r.gripper)) fail("gripper: needs " + *r.gripper);
  if (r.precision_mm && a.precision_mm > *r.precision_mm)
    fail("precision: " + Fmt(a.precision_mm) + " mm coarser than " + Fmt(*r.precision_mm) + " mm");
  if (r.force_n && (*r.force_n > a.force_max_n || *r.force_n < a.force_min_n))
    fail("force: " + Fmt(*r.force_n) + " N outside [" + Fmt(a.force_min_n) + ", " +
         Fmt(a.force_max_n) + "] N");
  if (r.gripping_force_n && *r.gripping_force_n > a.gripping_force_n)
    fail("gripping force: " + Fmt(*r.gripping_force_n) + " N > " + Fmt(a.gripping_force_n) + " N");
  if (r.tool && !Has(a.tools, *r.tool)) fail("tool: needs a " + *r.tool);
  return out;
}

TaskCapability EvaluateTask(const TaskSpec& task, const AgentInfo& agent, const Cell& cell) {
  TaskCapability t{task.id, agent.id, 1, {}};
  for (const auto& s : task.subtasks) {
    SubtaskCapability sc{s.name, 1, {}};
    for (const auto& e : s.elementary) {
      sc.elementary.push_back(EvaluateElementary(e, agent, cell));
      sc.c *= sc.elementary.back().c;  // Eq. 3
    }
    t.C *= sc.c;  // Eq. 2
    t.subtasks.push_back(std::move(sc));
  }
  return t;
}

std::string FormatCapabilityTable(const TaskSpec& task, const Cell& cell) {
  std::vector<TaskCapability> caps;
  for (const auto& a : cell.agents) caps.push_back(EvaluateTask(task, a, cell));
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> head{"Capability"};
  for (const auto& a : cell.agents) head.push_back(a.id);
  rows.push_back(head);
  std::vector<std::string> notes;
  for (std::size_t j = 0; j < task.subtasks.size(); ++j) {
    std::string jn = std::to_string(j + 1);
    std::vector<std::string> row{task.subtasks[j].name + " (c" + jn + ")"};
    for (const auto& c : caps) row.push_back(std::to_string(c.subtasks[j].c));
    rows.push_back(row);
    for (std::size_t k = 0; k < task.subtasks[j].elementary.size(); ++k) {
      const Elementary& e = task.subtasks[j].elementary[k];
      std::vector<std::string> er{"  " + e.kind + " " + e.object +
                                  (e.target.empty() ? "" : " -> " + e.target) + " (c" + jn + "," +
                                  std::to_string(k + 1) + ")"};
      for (const auto& c : caps) {
        const auto& ec = c.subtasks[j].elementary[k];
        er.push_back(std::to_string(ec.c));
        if (!ec.c)
          notes.push_back(c.agent + ", c" + jn + "," + std::to_string(k + 1) + ": " + ec.failed);
      }
      rows.push_back(er);
    }
  }
  std::vector<std::string> last{task.name + " (C)"};
  for (const auto& c : caps) last.push_back(std::to_string(c.C));
  rows.push_back(last);
  std::vector<std::size_t> w(head.size(), 0);
  for (const auto& r : rows)
    for (std::size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], r[i].size());
  std::string out = task.id + ": " + task.name + "\n";
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      out += r[i];
      if (i + 1 < r.size()) out += std::string(w[i] - r[i].size() + 2, ' ');
    }
    out += "\n";
  }
  for (const auto& n : notes) out += "  not capable: " + n + "\n";
  return out;
}

}  // namespace hrc::alloc
