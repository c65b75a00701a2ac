// daemon/ctl/ctl_log.cc — `hrcctl log verify|dump|repair DIR`: offline tools over
// a data directory's event log (store/, docs/log-format.md).
//   verify  checks every segment and the durable evidence of how far the log reached
//           (docs/log-format.md, "Recovery"); reports every problem; exit 1 if any
//           problem other than a torn tail (which the next open cuts), 2 if unreadable.
//   dump    prints the records (human, or one JSON object per line with --json);
//           --canonical leaves out wall time and the log id so two logs of the
//           same inputs compare equal with diff.
//   repair  cuts the log at its first problem, whatever it is, accepts what the
//           evidence says is missing, prints exactly what it did, keeps the cut bytes
//           as *.broken files and records an operator_repair meta record
//           (docs/events.md). The only operation that drops records beyond a torn tail.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "daemon/ctl/commands.h"
#include "store/scan.h"
#include "store/store.h"

namespace hrc::ctl {
namespace {

// docs/events.md, "Meta records": operator_repair (daemon/core/events.h rt::kOperatorRepair).
constexpr uint16_t kOperatorRepairType = 0x0304;

struct LogArgs {
  std::string dir;
  bool json = false;
  bool canonical = false;
  uint64_t from = 1;
  uint64_t to = 0;  // 0 = to the end
};

std::string Hex(std::string_view s) {
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(s.size() * 2);
  for (unsigned char c : s) {
    out.push_back(kHex[c >> 4]);
    out.push_back(kHex[c & 15]);
  }
  return out;
}

// A payload that is JSON is shown as JSON (the daemon's payloads are canonical
// JSON, docs/events.md); anything else as hex.
nlohmann::json PayloadJson(const std::string& p, bool* is_json) {
  auto j = nlohmann::json::parse(p, nullptr, /*allow_exceptions=*/false);
  *is_json = !j.is_discarded() && !p.empty();
  return *is_json ? j : nlohmann::json(Hex(p));
}

int Verify(const LogArgs& a) {
  auto r = store::Verify(a.dir);
  if (!r.ok()) {
    std::fprintf(stderr, "hrcctl log verify: %s\n", r.status().ToString().c_str());
    return kExitUsage;
  }
  if (a.json) {
    nlohmann::json problems = nlohmann::json::array();
    for (const auto& p : r->problems) {
      problems.push_back(
          {{"file", p.file}, {"offset", p.offset}, {"what", p.what}, {"torn_tail", p.torn_tail}});
    }
    nlohmann::json out = {{"ok", r->ok()},
                          {"records", r->records},
                          {"last_seq", r->last_seq},
                          {"problems", problems}};
    if (!a.canonical) out["log_id"] = r->log_id.Hex();
    std::cout << out.dump() << "\n";
  } else {
    for (const auto& p : r->problems) {
      std::cout << (p.torn_tail ? "torn tail: " : "CORRUPT: ") << a.dir << "/" << p.file
                << " offset " << p.offset << ": " << p.what << "\n";
    }
    std::cout << (r->ok() ? "ok" : "FAILED") << ": " << r->records << " valid records, last seq "
              << r->last_seq << ", " << r->problems.size() << " problem(s)";
    if (!a.canonical) std::cout << ", log " << r->log_id.Hex();
    std::cout << "\n";
  }
  return r->ok() ? kExitOk : kExitCheckFailed;
}

int Dump(const LogArgs& a) {
  store::Options o;
  o.dir = a.dir;
  o.read_only = true;
  o.max_payload_bytes = UINT32_MAX;  // a reader of any log the daemon may have written
  auto s = store::Store::Open(o);
  if (!s.ok()) {
    std::fprintf(stderr, "hrcctl log dump: %s\n", s.status().ToString().c_str());
    return s.status().code() == Code::kDataLoss ? kExitCheckFailed : kExitUsage;
  }
  if (!(*s)->recovery().cut.empty()) {
    std::fprintf(stderr, "hrcctl log dump: note: %s\n", (*s)->recovery().cut.c_str());
  }
  if (!a.canonical && !a.json) {
    std::cout << "# log " << (*s)->log_id().Hex() << ", seq 1.." << (*s)->last_seq() << "\n";
  }
  uint64_t from = a.from == 0 ? 1 : a.from;
  if ((*s)->last_seq() == 0 || from > (*s)->last_seq()) return kExitOk;
  Status read = store::ForEachRecord(**s, from, [&](const store::Record& rec) {
    if (a.to != 0 && rec.seq > a.to) return false;
    bool is_json = false;
    nlohmann::json payload = PayloadJson(rec.payload, &is_json);
    if (a.json) {
      nlohmann::json line = {{"seq", rec.seq}, {"type", rec.type}, {"schema", rec.schema}};
      if (!a.canonical) line["wall_time_ns"] = rec.wall_time_ns;
      line[is_json ? "payload" : "payload_hex"] = payload;
      std::cout << line.dump() << "\n";
    } else {
      std::cout << rec.seq << " type=" << rec.type << " schema=" << rec.schema;
      if (!a.canonical) std::cout << " wall_time_ns=" << rec.wall_time_ns;
      std::cout << " len=" << rec.payload.size() << " " << (is_json ? "" : "hex:")
                << (is_json ? payload.dump() : payload.get<std::string>()) << "\n";
    }
    return true;
  });
  if (!read.ok()) {
    // Damage found while reading (the store checked the log at open: new damage) is a failed
    // check, like a damaged log at open; anything else is how the command was called.
    std::fprintf(stderr, "hrcctl log dump: %s\n", read.ToString().c_str());
    return read.code() == Code::kDataLoss ? kExitCheckFailed : kExitUsage;
  }
  return kExitOk;
}

int Repair(const LogArgs& a) {
  auto cuts = store::Repair(a.dir);
  if (!cuts.ok()) {
    std::fprintf(stderr, "hrcctl log repair: %s\n", cuts.status().ToString().c_str());
    return kExitUsage;
  }
  if (cuts->empty()) {
    std::cout << "nothing to repair: " << a.dir << " verifies clean\n";
    return kExitOk;
  }
  for (const auto& c : *cuts) std::cout << "cut: " << c << "\n";
  {
    // The repair itself goes into the log: an operator_repair meta record (docs/events.md,
    // type 0x0304, schema 1), so the loss is visible to whoever reads the log later.
    store::Options o;
    o.dir = a.dir;
    auto s = store::Store::Open(o);
    if (!s.ok()) {
      std::fprintf(stderr, "hrcctl log repair: the log was cut but does not open: %s\n",
                   s.status().ToString().c_str());
      return kExitCheckFailed;
    }
    nlohmann::json note = {{"tool", "hrcctl log repair"},
                           {"cuts", *cuts},
                           {"last_seq", (*s)->last_seq()},
                           {"wall_ns", std::chrono::duration_cast<std::chrono::nanoseconds>(
                                           std::chrono::system_clock::now().time_since_epoch())
                                           .count()}};
    const std::string payload = note.dump();
    store::Event e{kOperatorRepairType, 1, note["wall_ns"].get<int64_t>(), payload};
    auto t = (*s)->Append({&e, 1});
    Status w = t.ok() ? (*s)->WaitDurable(*t) : t.status();
    if (!w.ok()) {
      std::fprintf(stderr, "hrcctl log repair: recording the repair failed: %s\n",
                   w.ToString().c_str());
      return kExitCheckFailed;
    }
    std::cout << "recorded: operator_repair at seq " << *t << "\n";
  }
  auto v = store::Verify(a.dir);
  if (v.ok()) {
    std::cout << "the log now ends at seq " << v->last_seq << " (" << v->records << " records)\n";
  }
  return kExitOk;
}

void AddLogCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<LogArgs>();
  CLI::App* log = app.add_subcommand("log", "offline tools for a data directory's event log");
  log->require_subcommand(1);
  CLI::App* verify = log->add_subcommand(
      "verify",
      "check every segment and the evidence of how far the log reached (segment sizes, "
      "wal/NEWEST, snapshots); report every problem. Exit 0: sound (a torn tail alone is "
      "sound); 1: damaged or records missing (the daemon refuses to open it; see `log "
      "repair`); 2: cannot be read");
  CLI::App* dump = log->add_subcommand("dump", "print the records");
  CLI::App* repair = log->add_subcommand(
      "repair",
      "cut the log at its first problem and accept what is missing, on your word (keeps the "
      "cut bytes as *.broken, moves snapshots beyond the new end aside, records an "
      "operator_repair record). Exit 0: repaired or nothing to do; 1: the repaired log does "
      "not open; 2: cannot be read or locked");
  for (CLI::App* c : {verify, dump, repair}) {
    c->add_option("dir", args->dir, "data directory of hrcd")->required();
  }
  for (CLI::App* c : {verify, dump}) {
    c->add_flag("--json", args->json, "machine-readable output");
    c->add_flag("--canonical", args->canonical,
                "leave out wall time and the log id (diff two logs of the same inputs)");
  }
  dump->add_option("--from", args->from, "first seq to print (default 1)");
  dump->add_option("--to", args->to, "last seq to print (default: the end)");
  verify->callback([args, exit_code] { *exit_code = Verify(*args); });
  dump->callback([args, exit_code] { *exit_code = Dump(*args); });
  repair->callback([args, exit_code] { *exit_code = Repair(*args); });
}

HRC_CTL_COMMANDS(10, AddLogCommands);

}  // namespace
}  // namespace hrc::ctl
