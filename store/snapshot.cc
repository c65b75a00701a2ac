// store/snapshot.cc — snapshot encoding, atomic write, newest-valid lookup.
#include "store/snapshot.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "store/crc32c.h"
#include "store/record.h"

namespace hrc::store {
namespace {
constexpr char kMagic[8] = {'H', 'R', 'C', 'D', 'S', 'N', 'P', 0x1a};
constexpr size_t kFixed = 80;

bool IsSnapshotName(const std::string& n) {
  return n.size() == 34 && n.compare(29, 5, ".snap") == 0 && n[20] == '-';
}
}  // namespace

std::string EncodeSnapshot(const Snapshot& s, const LogId& id) {
  std::string out(kFixed + s.key.size() + s.bytes.size() + 4, '\0');
  auto* p = reinterpret_cast<uint8_t*>(out.data());
  std::memcpy(p, kMagic, 8);
  Put32(p + 8, 1);
  Put32(p + 12, static_cast<uint32_t>(s.key.size()));
  Put64(p + 16, s.seq);
  std::memcpy(p + 24, id.bytes.data(), 16);
  std::memcpy(p + 40, s.state_hash.data(), 32);
  Put64(p + 72, s.bytes.size());
  std::memcpy(p + kFixed, s.key.data(), s.key.size());
  std::memcpy(p + kFixed + s.key.size(), s.bytes.data(), s.bytes.size());
  size_t body = out.size() - 4;
  Put32(p + body, crc32c::Value(p, body));
  return out;
}

Status DecodeSnapshot(std::string_view b, const std::string& file, Snapshot* s, LogId* id) {
  const auto* p = reinterpret_cast<const uint8_t*>(b.data());
  if (b.size() < kFixed + 4) return DataLoss(file + ": snapshot shorter than its 84-byte frame");
  if (std::memcmp(p, kMagic, 8) != 0) return DataLoss(file + " offset 0: not an hrcd snapshot");
  if (Get32(p + 8) != 1) return DataLoss(file + " offset 8: unknown snapshot version");
  uint64_t k = Get32(p + 12), n = Get64(p + 72);
  if (k > b.size() || n > b.size() || kFixed + k + n + 4 != b.size()) {
    return DataLoss(file + ": key and state lengths (" + std::to_string(k) + ", " +
                    std::to_string(n) + ") do not match the file size " + std::to_string(b.size()));
  }
  if (crc32c::Value(p, b.size() - 4) != Get32(p + b.size() - 4)) {
    return DataLoss(file + " offset " + std::to_string(b.size() - 4) + ": snapshot CRC mismatch");
  }
  s->seq = Get64(p + 16);
  std::memcpy(id->bytes.data(), p + 24, 16);
  std::memcpy(s->state_hash.data(), p + 40, 32);
  s->key.assign(b.substr(kFixed, k));
  s->bytes.assign(b.substr(kFixed + k, n));
  return Status::Ok();
}

Status WriteSnapshotFile(FileSystem* fs, const std::string& snap_dir, const Snapshot& s,
                         const LogId& id, size_t keep) {
  char name[48];
  std::snprintf(name, sizeof name, "%020llu-%08x.snap", static_cast<unsigned long long>(s.seq),
                crc32c::Value(s.key));
  HRC_RETURN_IF_ERROR(WriteFileAtomic(fs, snap_dir, name, EncodeSnapshot(s, id)));
  auto names = fs->List(snap_dir);
  if (!names.ok()) return names.status();
  std::vector<std::string> snaps;
  for (const auto& n : *names) {
    if (IsSnapshotName(n)) snaps.push_back(n);
  }
  if (snaps.size() <= keep) return Status::Ok();
  for (size_t i = 0; i + keep < snaps.size(); ++i) {
    HRC_RETURN_IF_ERROR(fs->Remove(snap_dir + "/" + snaps[i]));
  }
  return fs->SyncDir(snap_dir);
}

Result<std::optional<Snapshot>> FindLatestSnapshot(FileSystem* fs, const std::string& snap_dir,
                                                   std::string_view key, const LogId& id,
                                                   uint64_t max_seq) {
  auto names = fs->List(snap_dir);
  if (!names.ok()) return names.status();
  for (auto it = names->rbegin(); it != names->rend(); ++it) {
    if (!IsSnapshotName(*it)) continue;
    auto bytes = ReadWholeFile(fs, snap_dir + "/" + *it);
    if (!bytes.ok()) continue;  // unreadable: fall back to an older one
    Snapshot s;
    LogId sid;
    if (!DecodeSnapshot(*bytes, *it, &s, &sid).ok()) continue;
    if (sid != id || s.seq > max_seq || s.key != key) continue;
    return std::optional<Snapshot>(std::move(s));
  }
  return std::optional<Snapshot>();
}

}  // namespace hrc::store
