// daemon/frames/frame_record.h — one recorded camera frame: the payload of a `frame` record
// in DATA_DIR/frames (docs/log-format.md, "Frame segments").
//
// A frames directory is an hrc::store log of its own (store/store.h), so its segments are
// framed and checksummed like the main log's and `hrcctl log verify DATA_DIR/frames` checks
// them. Its records have types of class 0x04 (never used in the main log, whose classes are
// 0x01..0x03, docs/events.md), so neither log can be mistaken for the other.
//
// Payload of a `frame` record (type 0x0401, schema 1), all integers little-endian, doubles
// IEEE-754 binary64 little-endian:
//
//   off size field
//     0   8  magic "HRCFRAME"
//     8   4  header size H (384 in schema 1): the pixels start at H
//    12   1  rgb encoding: 0 none, 1 rgb8 (R, G, B bytes per pixel)
//    13   1  depth encoding: 0 none, 1 depth16 (uint16 millimetres, 0 = no depth)
//    14   2  camera id length n (1..64)
//    16   8  run (the main log's run number when it was recorded)
//    24   8  frame id (hrc_frame.frame_id)
//    32   8  camera frame (hrc_frame.camera_frame: 1, 2, ... per camera)
//    40   8  vtime (i64, virtual ns of capture)
//    48   8  content hash (hrc_frame.content_hash: XXH3-64 of the rgb rows then the depth rows)
//    56   4  width
//    60   4  height
//    64   4  rgb stride as stored (width*3, or 0 without rgb)
//    68   4  depth stride as stored (width*2, or 0 without depth)
//    72   8  rgb bytes R (height * rgb stride)
//    80   8  depth bytes D (height * depth stride)
//    88   8  run bytes: the frame records of this run so far, this one included, in log
//            bytes (48 + align8(payload) each) — what the size cap counts
//    96  32  fx, fy, cx, cy (pixels)
//   128  40  distortion k1 k2 p1 p2 k3
//   168 128  pose: row-major 4x4, camera optical frame -> cell frame (hrc_frame.pose)
//   296  88  camera id (n bytes, then zeros)
//   384   R  rgb rows, packed (no row padding)
//   384+R D  depth rows, packed
//
// The payload is exactly H + R + D bytes. Rows are stored packed whatever the producer's
// stride, so the content hash is XXH3-64 of the R + D pixel bytes as they lie in the record.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "hrc/status.hpp"

namespace hrc::frames {

// Record types of a frames log (class 0x04: frames logs only).
inline constexpr uint16_t kFrameRecordType = 0x0401;  // one frame (the layout above)
// The recorder reached its size cap and stopped for the run: a JSON payload
// {"run","max_bytes","bytes","last_frame_id","last_camera","last_seq","refused_frame_id",
//  "refused_camera","vtime"} (docs/log-format.md, "Frame segments").
inline constexpr uint16_t kFramesStoppedRecordType = 0x0402;
inline constexpr uint16_t kFrameSchema = 1;

inline constexpr size_t kFrameHeaderBytes = 384;
inline constexpr size_t kMaxCameraIdBytes = 64;
inline constexpr uint32_t kMaxFrameSide = 16384;

enum class RgbEncoding : uint8_t { kNone = 0, kRgb8 = 1 };
enum class DepthEncoding : uint8_t { kNone = 0, kDepth16 = 1 };

// A frame's metadata as recorded (everything but the pixels).
struct FrameMeta {
  std::string camera_id;
  uint64_t run = 0;
  uint64_t frame_id = 0;
  uint64_t camera_frame = 0;
  int64_t vtime = 0;
  uint64_t content_hash = 0;
  uint32_t width = 0;
  uint32_t height = 0;
  bool has_rgb = false;
  bool has_depth = false;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 5> distortion{};
  std::array<double, 16> pose{};
  uint64_t run_bytes = 0;  // set by the recorder (see the layout)

  uint32_t rgb_stride() const { return has_rgb ? width * 3 : 0; }
  uint32_t depth_stride() const { return has_depth ? width * 2 : 0; }
  uint64_t rgb_bytes() const { return uint64_t{rgb_stride()} * height; }
  uint64_t depth_bytes() const { return uint64_t{depth_stride()} * height; }
  uint64_t payload_bytes() const { return kFrameHeaderBytes + rgb_bytes() + depth_bytes(); }
};

// Pixels to record: rows `stride` bytes apart (>= width*3 / width*2); nullptr = no stream.
struct FramePixels {
  const uint8_t* rgb = nullptr;
  uint32_t rgb_stride = 0;
  const uint16_t* depth = nullptr;
  uint32_t depth_stride = 0;
};

// A decoded record: the metadata and views of the packed pixels inside the payload.
struct FrameView {
  FrameMeta meta;
  std::span<const uint8_t> rgb;    // height * width*3 bytes, empty without rgb
  std::span<const uint8_t> depth;  // height * width*2 bytes (uint16 LE), empty without depth
};

// The content hash hrc.frames/1 defines (api/include/hrc/plugin.h, hrc_frame.content_hash):
// XXH3-64, seed 0, of the rgb rows (width*3 bytes each, padding excluded) then the depth
// rows (width*2 bytes each), as one stream.
uint64_t ContentHash(const FrameMeta& m, const FramePixels& px);
// The same over packed pixels (a record's R + D bytes).
uint64_t ContentHashPacked(std::span<const uint8_t> rgb, std::span<const uint8_t> depth);

// Checks what a frame's metadata says about itself (camera id, sizes, one stream at
// least, strides); kInvalidArgument naming the field.
Status CheckMeta(const FrameMeta& m);

// Writes the record payload into *out (resized to m.payload_bytes(); the caller may reuse
// one buffer for every frame). The pixels are copied row by row, packed. REQUIRES:
// CheckMeta(m).ok() and px has each stream m says it has, with strides >= the packed ones.
void EncodeFrame(const FrameMeta& m, const FramePixels& px, std::string* out);

// Decodes the payload of the frame record at `seq` (seq only names it in errors). Checks
// the magic, the header size, every field's range and that the sizes add up to the
// payload; kDataLoss "seq N: frame record: <field>: ..." otherwise. Does not check the
// content hash (CheckHash does).
Result<FrameView> DecodeFrame(std::string_view payload, uint64_t seq);

// kDataLoss "seq N: frame F of camera C: content hash mismatch (recorded X, pixels hash Y)".
Status CheckHash(const FrameView& v, uint64_t seq);

// "0x" and 16 lowercase hex digits.
std::string HashHex(uint64_t h);

}  // namespace hrc::frames
