// store/recovery.cc — recovery on open, Verify and Repair (docs/log-format.md, "Recovery").
#include "store/recovery.h"

#include <algorithm>
#include <span>

#include "store/crc32c.h"

namespace hrc::store {
namespace {

bool EndsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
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
};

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
      problem(32, "expected first seq " + std::to_string(name_seq) + " (from the file name), found " +
                      std::to_string(h.first_seq));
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
  }
  return w;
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
  auto w = WalkSegments(fs, dir, max_payload, false, nullptr);
  if (!w.ok()) return w.status().Prefixed("recovering " + dir);
  for (const auto& p : w->problems) {
    if (!p.torn_tail) {
      return DataLoss(dir + "/" + p.file + " offset " + std::to_string(p.offset) + ": " + p.what +
                      ". The store refuses to open; inspect with `hrcctl log verify " + dir +
                      "`, and only if you accept losing what follows, `hrcctl log repair " + dir +
                      "`");
    }
  }
  RecoveredLog log = std::move(w->log);
  log.report.removed_temp = std::move(removed);
  if (w->torn) {
    log.report.cut = "wal/" + w->torn_name + ": " + w->problems.back().what;
    if (!read_only) {
      auto broken =
          CutSegment(fs, wal, w->torn_name, w->torn_contents, w->torn_from, w->torn_to);
      if (!broken.ok()) return broken.status().Prefixed("cutting the torn tail");
      log.report.cut += "; cut " + std::to_string(w->torn_to - w->torn_from) +
                        " bytes, kept as wal/" + *broken;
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
  auto w = WalkSegments(fs, dir, UINT32_MAX, true,
                        [&](const RecordHeader&, std::string_view, uint64_t) { ++r.records; });
  if (!w.ok()) return w.status();
  r.log_id = w->log.log_id;
  r.last_seq = w->log.last_seq;
  r.first_seq = r.records > 0 ? 1 : 0;
  r.problems = std::move(w->problems);
  return r;
}

Result<std::vector<std::string>> Repair(const std::string& dir, FileSystem* fs) {
  if (fs == nullptr) fs = FileSystem::Posix();
  auto lock = fs->Lock(dir + "/LOCK");
  if (!lock.ok()) return lock.status();
  std::string wal = dir + "/wal";
  auto w = WalkSegments(fs, dir, UINT32_MAX, false, nullptr);
  if (!w.ok()) return w.status();
  std::vector<std::string> cuts;
  if (w->problems.empty()) return cuts;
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
        cuts.push_back("wal/" + name + ": moved whole segment (" + std::to_string(contents->size()) +
                       " bytes) to wal/" + name + ".broken: " + p.what);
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
  HRC_RETURN_IF_ERROR(fs->SyncDir(wal));
  return cuts;
}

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
