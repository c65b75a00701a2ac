// store/recovery.cc — recovery on open, Verify and Repair (docs/log-format.md, "Recovery").
#include "store/recovery.h"

#include <algorithm>
#include <span>

#include "store/crc32c.h"
#include "store/snapshot.h"

namespace hrc::store {
namespace {

bool EndsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

Result<std::vector<std::pair<uint64_t, std::string>>> ListSegments(FileSystem* fs,
                                                                   const std::string& wal) {
  auto names = fs->List(wal);
  if (!names.ok()) return names.status();
  std::vector<std::pair<uint64_t, std::string>> segs;
  for (const auto& n : *names) {
    if (auto seq = ParseSegmentName(n)) segs.emplace_back(*seq, n);
  }
  std::sort(segs.begin(), segs.end());
  return segs;
}

// One walk over the segments shared by Recover and Verify. Stops at the first
// problem unless `all` (then keeps checking later segments against their own headers).
struct Walk {
  RecoveredLog log;
  std::vector<Problem> problems;
  // The torn tail found in the last segment (if any): its name, contents, range.
  bool torn = false;
  std::string torn_name, torn_contents;
  uint64_t torn_from = 0, torn_to = 0;
  std::string last_name;  // the newest segment file listed ("" if none)
};

// Durable evidence of how far the log reached, read BEFORE the segments are listed (so a
// daemon rolling or snapshotting meanwhile can only make it older than what the walk
// sees, never newer): wal/NEWEST and the snapshot files' seqs.
struct Evidence {
  std::optional<NewestSegment> newest;
  std::vector<std::pair<uint64_t, std::string>> snaps;  // (seq, name), ascending
};

std::optional<uint64_t> SnapSeq(const std::string& n) {
  if (n.size() != 34 || n.compare(29, 5, ".snap") != 0 || n[20] != '-') return std::nullopt;
  uint64_t v = 0;
  for (size_t i = 0; i < 20; ++i) {
    if (n[i] < '0' || n[i] > '9') return std::nullopt;
    v = v * 10 + static_cast<uint64_t>(n[i] - '0');
  }
  return v;
}

Result<Evidence> GatherEvidence(FileSystem* fs, const std::string& dir) {
  Evidence e;
  auto n = ReadNewestSegment(fs, dir + "/wal");
  if (!n.ok() && n.status().code() != Code::kNotFound) return n.status();
  if (n.ok()) e.newest = *n;
  auto names = fs->List(dir + "/snap");
  if (names.ok()) {
    for (const auto& name : *names) {
      if (auto seq = SnapSeq(name)) e.snaps.emplace_back(*seq, name);
    }
  }
  std::sort(e.snaps.begin(), e.snaps.end());
  return e;
}

Result<Walk> WalkSegments(FileSystem* fs, const std::string& dir, uint32_t max_payload, bool all,
                          const RecordFn& on_record) {
  Walk w;
  std::string wal = dir + "/wal";
  auto segs = ListSegments(fs, wal);
  if (!segs.ok()) return segs.status();
  w.log.fresh = segs->empty();
  uint64_t expect_seq = 1;
  uint32_t expect_chain = 0;
  bool have_id = false;
  bool prefix_broken = false;
  ReadBuffer contents;  // one buffer for every segment
  if (!segs->empty()) w.last_name = segs->back().second;
  for (size_t i = 0; i < segs->size(); ++i) {
    const auto& [name_seq, name] = (*segs)[i];
    std::string rel = "wal/" + name;
    bool last = i + 1 == segs->size();
    HRC_RETURN_IF_ERROR(contents.ReadWholeFile(fs, wal + "/" + name));
    auto b = contents.bytes();
    SegmentHeader h;
    if (Status s = DecodeSegmentHeader(b, rel, &h); !s.ok()) {
      w.problems.push_back({rel, 0, s.message(), false});
      if (!all) return w;
      prefix_broken = true;
      continue;
    }
    if (!have_id) {
      w.log.log_id = h.log_id;
      expect_chain = ChainSeed(h.log_id);
      have_id = true;
    }
    auto problem = [&](uint64_t off, std::string what) {
      w.problems.push_back({rel, off, std::move(what), false});
    };
    bool header_ok = true;
    if (h.log_id != w.log.log_id) {
      problem(16, "expected log id " + w.log.log_id.Hex() + ", found " + h.log_id.Hex() +
                      " (a segment of another log)");
      header_ok = false;
    } else if (h.first_seq != name_seq) {
      problem(32, "expected first seq " + std::to_string(name_seq) +
                      " (from the file name), found " + std::to_string(h.first_seq));
      header_ok = false;
    } else if (h.first_seq != expect_seq) {
      problem(32, "expected first seq " + std::to_string(expect_seq) +
                      (i == 0 ? " (a log starts at seq 1)"
                              : " (previous segment ended at " + std::to_string(expect_seq - 1) +
                                    "; a segment is missing or the seqs have a gap)") +
                      ", found " + std::to_string(h.first_seq));
      header_ok = false;
    } else if (h.prev_chain != expect_chain) {
      problem(40, "expected previous chain CRC " + std::to_string(expect_chain) + ", found " +
                      std::to_string(h.prev_chain) + " (segments spliced from elsewhere)");
      header_ok = false;
    }
    if (!header_ok && !all) return w;
    if (!header_ok) prefix_broken = true;
    SegmentScan s = ScanSegment(b, h, max_payload, last, on_record);
    w.log.segments.push_back(h.first_seq);
    if (s.damaged) {
      std::string what = s.damage;
      if (s.corrupt) {
        what += "; " + s.why_corrupt;
      } else {
        what += "; torn tail: bytes [" + std::to_string(s.end) + ", " +
                std::to_string(std::max(s.data_end, s.end)) + ") were never acknowledged";
        w.torn = true;
        w.torn_name = name;
        w.torn_contents.assign(reinterpret_cast<const char*>(b.data()), b.size());
        w.torn_from = s.end;
        w.torn_to = std::max(s.data_end, s.end);
      }
      w.problems.push_back({rel, s.damage_offset, what, !s.corrupt});
      if (s.corrupt && !all) return w;
    }

    if (!prefix_broken) {
      w.log.last_seq = s.last_seq;
      w.log.last_chain = s.last_chain;
    }
    if (s.corrupt) prefix_broken = true;
    w.log.tail_offset = s.end;
    w.log.tail_capacity = b.size();
    expect_seq = s.last_seq + 1;
    expect_chain = s.last_chain;
    if (h.capacity != 0 && b.size() < h.capacity) {
      // Preallocated segments never shrink in the crash model (a crash tears bytes inside
      // the file, never its size): a shorter file was truncated and lost what followed.
      problem(s.end, "the file is " + std::to_string(b.size()) +
                         " bytes, but its header records that it was preallocated to " +
                         std::to_string(h.capacity) +
                         " bytes and segments never shrink: it was truncated (a damaged copy, "
                         "a restore, an rsync?) and the records after seq " +
                         std::to_string(s.last_seq) + " (from offset " + std::to_string(s.end) +
                         ") may be missing; restore the file, or `hrcctl log repair` to cut "
                         "the log after seq " +
                         std::to_string(s.last_seq));
      if (!all) return w;
      prefix_broken = true;
    }
  }
  return w;
}

// Adds a problem for each piece of durable evidence that the log once reached further
// than the walk found (docs/log-format.md, "Recovery", step 5).
void CheckEvidence(FileSystem* fs, const std::string& dir, const Evidence& e, Walk* w) {
  const std::string newest_rel = std::string("wal/") + kNewestFile;
  uint64_t listed_newest = 0;
  if (!w->last_name.empty()) listed_newest = ParseSegmentName(w->last_name).value_or(0);
  if (e.newest) {
    if (!w->log.fresh && e.newest->log_id != w->log.log_id) {
      w->problems.push_back({newest_rel, 0,
                             "it names log " + e.newest->log_id.Hex() + ", but the segments " +
                                 "belong to log " + w->log.log_id.Hex() +
                                 " (a file from another data directory?)",
                             false});
    } else if (listed_newest < e.newest->first_seq) {
      std::string found = w->last_name.empty()
                              ? std::string("wal/ holds no segment at all")
                              : "the newest segment present is wal/" + w->last_name +
                                    ", which ends at seq " + std::to_string(w->log.last_seq);
      w->problems.push_back(
          {"wal/" + SegmentName(e.newest->first_seq), 0,
           "missing: " + newest_rel + " records that this segment (first seq " +
               std::to_string(e.newest->first_seq) + ") was created as the log's newest, but " +
               found + ": the records from seq " + std::to_string(w->log.last_seq + 1) +
               " on are missing; restore the segment file(s), or `hrcctl log repair` to "
               "accept the log as it ends now",
           false});
    }
  }
  for (auto it = e.snaps.rbegin(); it != e.snaps.rend(); ++it) {
    if (it->first <= w->log.last_seq) break;
    auto bytes = ReadWholeFile(fs, dir + "/snap/" + it->second);
    if (!bytes.ok()) continue;
    Snapshot snap;
    LogId id;
    if (!DecodeSnapshot(*bytes, "snap/" + it->second, &snap, &id).ok()) continue;
    if (w->log.fresh || id != w->log.log_id) continue;
    std::string end = w->last_name.empty() ? std::string("wal/ is empty")
                                           : "wal/" + w->last_name + " ends at offset " +
                                                 std::to_string(w->log.tail_offset);
    w->problems.push_back(
        {"snap/" + it->second, 0,
         "a snapshot of this log at seq " + std::to_string(snap.seq) +
             " exists (one is written only once its seq is durable), but the log ends at seq " +
             std::to_string(w->log.last_seq) + " (" + end + "): records " +
             std::to_string(w->log.last_seq + 1) + ".." + std::to_string(snap.seq) +
             " are missing; restore the segment file(s), or `hrcctl log repair` to cut the "
             "log there (the snapshot is moved aside)",
         false});
    break;  // the newest one is evidence enough
  }
}

}  // namespace

Result<std::string> CutSegment(FileSystem* fs, const std::string& wal_dir, const std::string& name,
                               const std::string& contents, uint64_t from, uint64_t to) {
  std::string broken = name + "." + std::to_string(from) + ".broken";
  HRC_RETURN_IF_ERROR(WriteFileAtomic(fs, wal_dir, broken, contents.substr(from, to - from)));
  auto f = fs->Open(wal_dir + "/" + name, OpenMode::kReadWrite);
  if (!f.ok()) return f.status();
  std::string zeros(to - from, '\0');
  HRC_RETURN_IF_ERROR((*f)->PWrite(from, zeros.data(), zeros.size()));
  HRC_RETURN_IF_ERROR((*f)->Sync());
  return broken;
}

Result<RecoveredLog> Recover(FileSystem* fs, const std::string& dir, uint32_t max_payload,
                             bool read_only) {
  std::string wal = dir + "/wal", snap = dir + "/snap";
  std::vector<std::string> removed;
  if (!read_only) {
    HRC_RETURN_IF_ERROR(fs->MkDir(dir));
    HRC_RETURN_IF_ERROR(fs->MkDir(wal));
    HRC_RETURN_IF_ERROR(fs->MkDir(snap));
    for (const std::string& d : {wal, snap}) {
      auto names = fs->List(d);
      if (!names.ok()) return names.status();
      bool any = false;
      for (const auto& n : *names) {
        if (EndsWith(n, ".tmp")) {
          HRC_RETURN_IF_ERROR(fs->Remove(d + "/" + n));
          removed.push_back((d == wal ? "wal/" : "snap/") + n);
          any = true;
        }
      }
      if (any) HRC_RETURN_IF_ERROR(fs->SyncDir(d));
    }
  }
  auto ev = GatherEvidence(fs, dir);
  if (!ev.ok()) return ev.status().Prefixed("recovering " + dir);
  auto w = WalkSegments(fs, dir, max_payload, false, nullptr);
  if (!w.ok()) return w.status().Prefixed("recovering " + dir);
  CheckEvidence(fs, dir, *ev, &*w);
  for (const auto& p : w->problems) {
    if (!p.torn_tail) {
      return DataLoss(dir + "/" + p.file + " offset " + std::to_string(p.offset) + ": " + p.what +
                      ". The store refuses to open; inspect with `hrcctl log verify " + dir +
                      "`, and only if you accept losing what follows, `hrcctl log repair " + dir +
                      "`");
    }
  }
  RecoveredLog log = std::move(w->log);
  if (ev->newest) log.newest_recorded = ev->newest->first_seq;
  log.report.removed_temp = std::move(removed);
  if (w->torn) {
    log.report.cut = "wal/" + w->torn_name + ": " + w->problems.back().what;
    if (!read_only) {
      auto broken = CutSegment(fs, wal, w->torn_name, w->torn_contents, w->torn_from, w->torn_to);
      if (!broken.ok()) return broken.status().Prefixed("cutting the torn tail");
      log.report.cut +=
          "; cut " + std::to_string(w->torn_to - w->torn_from) + " bytes, kept as wal/" + *broken;
    }
  }
  log.report.segments = static_cast<uint32_t>(log.segments.size());
  log.report.last_seq = log.last_seq;
  log.report.first_seq = log.last_seq > 0 ? 1 : 0;
  return log;
}

bool VerifyReport::ok() const {
  for (const auto& p : problems) {
    if (!p.torn_tail) return false;
  }
  return true;
}

Result<VerifyReport> Verify(const std::string& dir, FileSystem* fs) {
  if (fs == nullptr) fs = FileSystem::Posix();
  VerifyReport r;
  auto ev = GatherEvidence(fs, dir);
  if (!ev.ok()) {
    // An unparsable wal/NEWEST is a problem to report, not an I/O failure.
    if (ev.status().code() != Code::kDataLoss) return ev.status();
    r.problems.push_back({std::string("wal/") + kNewestFile, 0, ev.status().message(), false});
    ev = Evidence{};
  }
  auto w = WalkSegments(fs, dir, UINT32_MAX, true,
                        [&](const RecordHeader&, std::string_view, uint64_t) { ++r.records; });
  if (!w.ok()) return w.status();
  std::vector<Problem> early = std::move(r.problems);
  CheckEvidence(fs, dir, *ev, &*w);
  w->problems.insert(w->problems.end(), early.begin(), early.end());
  r.log_id = w->log.log_id;
  r.last_seq = w->log.last_seq;
  r.first_seq = r.records > 0 ? 1 : 0;
  r.problems = std::move(w->problems);
  return r;
}

namespace {
Status CutAtFirstProblem(FileSystem* fs, const std::string& wal, const Walk& walk,
                         std::vector<std::string>* out);
Status AcceptTheEnd(FileSystem* fs, const std::string& dir, std::vector<std::string>* cuts);
}  // namespace

Result<std::vector<std::string>> Repair(const std::string& dir, FileSystem* fs) {
  if (fs == nullptr) fs = FileSystem::Posix();
  auto lock = fs->Lock(dir + "/LOCK");
  if (!lock.ok()) return lock.status();
  std::string wal = dir + "/wal";
  auto w = WalkSegments(fs, dir, UINT32_MAX, false, nullptr);
  if (!w.ok()) return w.status();
  std::vector<std::string> cuts;
  if (!w->problems.empty()) HRC_RETURN_IF_ERROR(CutAtFirstProblem(fs, wal, *w, &cuts));
  HRC_RETURN_IF_ERROR(AcceptTheEnd(fs, dir, &cuts));
  return cuts;
}

namespace {
Status CutAtFirstProblem(FileSystem* fs, const std::string& wal, const Walk& walk,
                         std::vector<std::string>* out) {
  const Walk* w = &walk;
  std::vector<std::string>& cuts = *out;
  const Problem& p = w->problems.front();
  std::string first_name = p.file.substr(4);  // strip "wal/"
  auto segs = ListSegments(fs, wal);
  if (!segs.ok()) return segs.status();
  bool after = false;
  for (const auto& [seq, name] : *segs) {
    if (name == first_name) {
      auto contents = ReadWholeFile(fs, wal + "/" + name);
      if (!contents.ok()) return contents.status();
      uint64_t from = p.offset < kSegmentHeaderSize ? 0 : p.offset;
      if (from == 0) {
        HRC_RETURN_IF_ERROR(fs->Rename(wal + "/" + name, wal + "/" + name + ".broken"));
        cuts.push_back("wal/" + name + ": moved whole segment (" +
                       std::to_string(contents->size()) + " bytes) to wal/" + name +
                       ".broken: " + p.what);
      } else {
        uint64_t to = contents->size();
        while (to > from && (*contents)[to - 1] == 0) --to;
        if (to > from) {
          auto broken = CutSegment(fs, wal, name, *contents, from, to);
          if (!broken.ok()) return broken.status();
          cuts.push_back("wal/" + name + ": cut bytes [" + std::to_string(from) + ", " +
                         std::to_string(to) + ") to wal/" + *broken + ": " + p.what);
        }
      }
      after = true;
      continue;
    }
    if (after) {
      auto size = ReadWholeFile(fs, wal + "/" + name);
      HRC_RETURN_IF_ERROR(fs->Rename(wal + "/" + name, wal + "/" + name + ".broken"));
      cuts.push_back("wal/" + name + ": moved whole segment (" +
                     std::to_string(size.ok() ? size->size() : 0) + " bytes) to wal/" + name +
                     ".broken: it follows the cut");
    }
  }
  return fs->SyncDir(wal);
}

// After the cut the segments hold a valid prefix; the operator has accepted that what the
// durable evidence says lay beyond it is gone: the last segment gets its preallocated size
// back, wal/NEWEST names the newest segment left, and snapshots beyond the end are moved
// aside (a stale one must never be taken for the state at its seq once the log grows past it).
Status AcceptTheEnd(FileSystem* fs, const std::string& dir, std::vector<std::string>* cuts) {
  std::string wal = dir + "/wal", snap = dir + "/snap";
  auto w = WalkSegments(fs, dir, UINT32_MAX, false, nullptr);
  if (!w.ok()) return w.status();
  const std::string newest_rel = std::string("wal/") + kNewestFile;
  auto recorded = ReadNewestSegment(fs, wal);
  if (w->last_name.empty()) {
    if (!recorded.ok() || recorded->has_value()) {
      HRC_RETURN_IF_ERROR(fs->Rename(wal + "/" + kNewestFile, wal + "/" + kNewestFile + ".broken"));
      cuts->push_back(newest_rel + ": moved to " + newest_rel +
                      ".broken: no segment is left, the next open starts a new log");
    }
  } else {
    auto f = fs->Open(wal + "/" + w->last_name, OpenMode::kReadWrite);
    if (!f.ok()) return f.status();
    uint8_t hdr[kSegmentHeaderSize];
    auto got = (*f)->PRead(0, hdr, sizeof hdr);
    if (!got.ok()) return got.status();
    SegmentHeader h;
    auto size = (*f)->Size();
    if (!size.ok()) return size.status();
    if (DecodeSegmentHeader({hdr, *got}, w->last_name, &h).ok() && h.capacity > *size) {
      HRC_RETURN_IF_ERROR((*f)->Allocate(h.capacity));
      HRC_RETURN_IF_ERROR((*f)->Sync());
      cuts->push_back("wal/" + w->last_name + ": extended from " + std::to_string(*size) +
                      " to its preallocated " + std::to_string(h.capacity) +
                      " bytes (zeros; the log ends at seq " + std::to_string(w->log.last_seq) +
                      ")");
    }
    uint64_t newest = ParseSegmentName(w->last_name).value_or(0);
    bool same = recorded.ok() && recorded->has_value() && (*recorded)->first_seq == newest &&
                (*recorded)->log_id == w->log.log_id;
    if (!same) {
      HRC_RETURN_IF_ERROR(WriteNewestSegment(fs, wal, {w->log.log_id, newest}));
      if (!recorded.ok() || recorded->has_value()) {
        cuts->push_back(newest_rel + ": " +
                        (recorded.ok() ? "named segment " + SegmentName((*recorded)->first_seq)
                                       : std::string("did not parse")) +
                        "; now names wal/" + w->last_name + ", the newest left");
      }
    }
  }
  auto names = fs->List(snap);
  if (names.ok()) {
    bool moved = false;
    for (const auto& n : *names) {
      auto seq = SnapSeq(n);
      if (!seq || *seq <= w->log.last_seq) continue;
      HRC_RETURN_IF_ERROR(fs->Rename(snap + "/" + n, snap + "/" + n + ".broken"));
      cuts->push_back("snap/" + n + ": moved to snap/" + n + ".broken: it is at seq " +
                      std::to_string(*seq) + ", beyond the log's end at seq " +
                      std::to_string(w->log.last_seq));
      moved = true;
    }
    if (moved) HRC_RETURN_IF_ERROR(fs->SyncDir(snap));
  }
  return Status::Ok();
}

}  // namespace

std::string LogId::Hex() const {
  static const char* kHex = "0123456789abcdef";
  std::string s;
  for (uint8_t b : bytes) {
    s.push_back(kHex[b >> 4]);
    s.push_back(kHex[b & 15]);
  }
  return s;
}

}  // namespace hrc::store
