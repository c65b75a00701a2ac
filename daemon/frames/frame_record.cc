// daemon/frames/frame_record.cc — encoding and decoding of a `frame` record's payload
// (layout in frame_record.h and docs/log-format.md, "Frame segments").
#include "daemon/frames/frame_record.h"

#include <xxhash.h>

#include <cstdio>
#include <cstring>

namespace hrc::frames {
namespace {

constexpr char kMagic[8] = {'H', 'R', 'C', 'F', 'R', 'A', 'M', 'E'};

// Field offsets (frame_record.h).
constexpr size_t kOffHeaderSize = 8, kOffRgbEnc = 12, kOffDepthEnc = 13, kOffIdLen = 14,
                 kOffRun = 16, kOffFrameId = 24, kOffCameraFrame = 32, kOffVtime = 40,
                 kOffHash = 48, kOffWidth = 56, kOffHeight = 60, kOffRgbStride = 64,
                 kOffDepthStride = 68, kOffRgbBytes = 72, kOffDepthBytes = 80, kOffRunBytes = 88,
                 kOffIntrinsics = 96, kOffDistortion = 128, kOffPose = 168, kOffCameraId = 296;
static_assert(kOffCameraId + 88 == kFrameHeaderBytes);

void Put16(char* p, uint16_t v) {
  p[0] = static_cast<char>(v);
  p[1] = static_cast<char>(v >> 8);
}
void Put32(char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>(v >> (8 * i));
}
void Put64(char* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<char>(v >> (8 * i));
}
void PutF64(char* p, double d) {
  uint64_t v;
  std::memcpy(&v, &d, 8);
  Put64(p, v);
}
uint16_t Get16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t Get32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
uint64_t Get64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
double GetF64(const uint8_t* p) {
  uint64_t v = Get64(p);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

bool ValidCameraId(std::string_view id) {
  if (id.empty() || id.size() > kMaxCameraIdBytes) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::string HashHex(uint64_t h) {
  char buf[19];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(h));
  return buf;
}

uint64_t ContentHash(const FrameMeta& m, const FramePixels& px) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset(st);
  if (m.has_rgb && px.rgb != nullptr) {
    for (uint32_t y = 0; y < m.height; ++y) {
      XXH3_64bits_update(st, px.rgb + size_t{y} * px.rgb_stride, size_t{m.width} * 3);
    }
  }
  if (m.has_depth && px.depth != nullptr) {
    const auto* base = reinterpret_cast<const uint8_t*>(px.depth);
    for (uint32_t y = 0; y < m.height; ++y) {
      XXH3_64bits_update(st, base + size_t{y} * px.depth_stride, size_t{m.width} * 2);
    }
  }
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

uint64_t ContentHashPacked(std::span<const uint8_t> rgb, std::span<const uint8_t> depth) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset(st);
  XXH3_64bits_update(st, rgb.data(), rgb.size());
  XXH3_64bits_update(st, depth.data(), depth.size());
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

Status CheckMeta(const FrameMeta& m) {
  if (!ValidCameraId(m.camera_id)) {
    return InvalidArgument("camera_id: '" + m.camera_id +
                           "' is not 1..64 characters of [A-Za-z0-9_.-]");
  }
  if (m.width < 1 || m.width > kMaxFrameSide || m.height < 1 || m.height > kMaxFrameSide) {
    return InvalidArgument("width/height: " + std::to_string(m.width) + "x" +
                           std::to_string(m.height) + " is outside 1..16384");
  }
  if (!m.has_rgb && !m.has_depth) return InvalidArgument("streams: neither rgb nor depth");
  return Status::Ok();
}

void EncodeFrame(const FrameMeta& m, const FramePixels& px, std::string* out) {
  out->resize(m.payload_bytes());
  char* p = out->data();
  std::memset(p, 0, kFrameHeaderBytes);
  std::memcpy(p, kMagic, 8);
  Put32(p + kOffHeaderSize, kFrameHeaderBytes);
  p[kOffRgbEnc] = static_cast<char>(m.has_rgb ? RgbEncoding::kRgb8 : RgbEncoding::kNone);
  p[kOffDepthEnc] = static_cast<char>(m.has_depth ? DepthEncoding::kDepth16 : DepthEncoding::kNone);
  Put16(p + kOffIdLen, static_cast<uint16_t>(m.camera_id.size()));
  Put64(p + kOffRun, m.run);
  Put64(p + kOffFrameId, m.frame_id);
  Put64(p + kOffCameraFrame, m.camera_frame);
  Put64(p + kOffVtime, static_cast<uint64_t>(m.vtime));
  Put64(p + kOffHash, m.content_hash);
  Put32(p + kOffWidth, m.width);
  Put32(p + kOffHeight, m.height);
  Put32(p + kOffRgbStride, m.rgb_stride());
  Put32(p + kOffDepthStride, m.depth_stride());
  Put64(p + kOffRgbBytes, m.rgb_bytes());
  Put64(p + kOffDepthBytes, m.depth_bytes());
  Put64(p + kOffRunBytes, m.run_bytes);
  const double intr[4] = {m.fx, m.fy, m.cx, m.cy};
  for (int i = 0; i < 4; ++i) PutF64(p + kOffIntrinsics + 8 * i, intr[i]);
  for (int i = 0; i < 5; ++i) PutF64(p + kOffDistortion + 8 * i, m.distortion[i]);
  for (int i = 0; i < 16; ++i) PutF64(p + kOffPose + 8 * i, m.pose[i]);
  std::memcpy(p + kOffCameraId, m.camera_id.data(), m.camera_id.size());
  char* dst = p + kFrameHeaderBytes;
  if (m.has_rgb) {
    const size_t row = size_t{m.width} * 3;
    for (uint32_t y = 0; y < m.height; ++y, dst += row) {
      std::memcpy(dst, px.rgb + size_t{y} * px.rgb_stride, row);
    }
  }
  if (m.has_depth) {
    const size_t row = size_t{m.width} * 2;
    const auto* base = reinterpret_cast<const uint8_t*>(px.depth);
    for (uint32_t y = 0; y < m.height; ++y, dst += row) {
      // The host's depth16 is native uint16; the record is little-endian (so is every
      // machine hrcd builds for: x86-64 and aarch64 Debian).
      std::memcpy(dst, base + size_t{y} * px.depth_stride, row);
    }
  }
}

Result<FrameView> DecodeFrame(std::string_view payload, uint64_t seq) {
  const std::string at = "seq " + std::to_string(seq) + ": frame record: ";
  auto bad = [&](const std::string& what) { return DataLoss(at + what); };
  if (payload.size() < kFrameHeaderBytes) {
    return bad(std::to_string(payload.size()) + " bytes, shorter than the " +
               std::to_string(kFrameHeaderBytes) + "-byte frame header");
  }
  const auto* b = reinterpret_cast<const uint8_t*>(payload.data());
  if (std::memcmp(b, kMagic, 8) != 0) return bad("magic: expected \"HRCFRAME\"");
  const uint32_t hsize = Get32(b + kOffHeaderSize);
  if (hsize < kFrameHeaderBytes || hsize > payload.size()) {
    return bad("header size " + std::to_string(hsize) + ": expected at least " +
               std::to_string(kFrameHeaderBytes) + " and at most the payload's " +
               std::to_string(payload.size()) + " bytes");
  }
  FrameView v;
  FrameMeta& m = v.meta;
  const uint8_t rgb_enc = b[kOffRgbEnc], depth_enc = b[kOffDepthEnc];
  if (rgb_enc > 1) return bad("rgb encoding " + std::to_string(rgb_enc) + ": expected 0 or 1");
  if (depth_enc > 1) {
    return bad("depth encoding " + std::to_string(depth_enc) + ": expected 0 or 1");
  }
  m.has_rgb = rgb_enc == 1;
  m.has_depth = depth_enc == 1;
  const uint16_t id_len = Get16(b + kOffIdLen);
  if (id_len < 1 || id_len > kMaxCameraIdBytes) {
    return bad("camera id length " + std::to_string(id_len) + ": expected 1..64");
  }
  m.camera_id.assign(reinterpret_cast<const char*>(b + kOffCameraId), id_len);
  m.run = Get64(b + kOffRun);
  m.frame_id = Get64(b + kOffFrameId);
  m.camera_frame = Get64(b + kOffCameraFrame);
  m.vtime = static_cast<int64_t>(Get64(b + kOffVtime));
  m.content_hash = Get64(b + kOffHash);
  m.width = Get32(b + kOffWidth);
  m.height = Get32(b + kOffHeight);
  m.run_bytes = Get64(b + kOffRunBytes);
  double intr[4];
  for (int i = 0; i < 4; ++i) intr[i] = GetF64(b + kOffIntrinsics + 8 * i);
  m.fx = intr[0];
  m.fy = intr[1];
  m.cx = intr[2];
  m.cy = intr[3];
  for (int i = 0; i < 5; ++i) m.distortion[i] = GetF64(b + kOffDistortion + 8 * i);
  for (int i = 0; i < 16; ++i) m.pose[i] = GetF64(b + kOffPose + 8 * i);
  if (Status s = CheckMeta(m); !s.ok()) return bad(s.message());
  const uint32_t rs = Get32(b + kOffRgbStride), ds = Get32(b + kOffDepthStride);
  if (rs != m.rgb_stride()) {
    return bad("rgb stride " + std::to_string(rs) + ": expected " + std::to_string(m.rgb_stride()) +
               " (packed rows)");
  }
  if (ds != m.depth_stride()) {
    return bad("depth stride " + std::to_string(ds) + ": expected " +
               std::to_string(m.depth_stride()) + " (packed rows)");
  }
  const uint64_t rb = Get64(b + kOffRgbBytes), db = Get64(b + kOffDepthBytes);
  if (rb != m.rgb_bytes() || db != m.depth_bytes()) {
    return bad("pixel sizes " + std::to_string(rb) + " + " + std::to_string(db) + ": expected " +
               std::to_string(m.rgb_bytes()) + " + " + std::to_string(m.depth_bytes()) + " for " +
               std::to_string(m.width) + "x" + std::to_string(m.height));
  }
  if (uint64_t{hsize} + rb + db != payload.size()) {
    return bad("the payload is " + std::to_string(payload.size()) + " bytes, expected " +
               std::to_string(uint64_t{hsize} + rb + db) + " (header + rgb + depth)");
  }
  v.rgb = {b + hsize, static_cast<size_t>(rb)};
  v.depth = {b + hsize + rb, static_cast<size_t>(db)};
  return v;
}

Status CheckHash(const FrameView& v, uint64_t seq) {
  const uint64_t h = ContentHashPacked(v.rgb, v.depth);
  if (h == v.meta.content_hash) return Status::Ok();
  return DataLoss("seq " + std::to_string(seq) + ": frame " + std::to_string(v.meta.frame_id) +
                  " of camera " + v.meta.camera_id + ": content hash mismatch (recorded " +
                  HashHex(v.meta.content_hash) + ", the pixels hash to " + HashHex(h) +
                  "): the record does not hold the frame that was published");
}

}  // namespace hrc::frames
