// daemon/frames/recorder_test.cc — the frame recorder and the frames-log reader
// (docs/log-format.md, "Frame segments"): frames read back bit-identical with their
// metadata, the size cap, the per-camera filter and `every`, a restart within a run, and
// damage detected and named by seq.
#include "daemon/frames/recorder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "daemon/frames/frame_record.h"
#include "daemon/frames/frames_log.h"
#include "store/record.h"
#include "store/store.h"

namespace hrc::frames {
namespace {
namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    static int n = 0;
    path_ = (fs::temp_directory_path() /
             ("hrc_frames_test_" + std::to_string(getpid()) + "_" + std::to_string(n++)))
                .string();
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A synthetic frame with seeded pixels and distinct metadata; rows padded by `pad` bytes so
// that the recorder's packing is exercised.
struct TestFrame {
  FrameMeta meta;
  std::vector<uint8_t> rgb;     // rows of width*3 + pad bytes
  std::vector<uint16_t> depth;  // rows of width + pad/2 values
  uint32_t rgb_stride = 0, depth_stride = 0;

  FramePixels pixels() const {
    return {meta.has_rgb ? rgb.data() : nullptr, rgb_stride,
            meta.has_depth ? depth.data() : nullptr, depth_stride};
  }
};

TestFrame MakeFrame(const std::string& camera, uint64_t n, uint32_t w, uint32_t h,
                    bool has_rgb = true, bool has_depth = true, uint32_t pad = 8) {
  TestFrame f;
  FrameMeta& m = f.meta;
  m.camera_id = camera;
  m.camera_frame = n;
  m.frame_id = (uint64_t{1} << 48) | n;
  m.vtime = static_cast<int64_t>(n) * 33'333'333;
  m.width = w;
  m.height = h;
  m.has_rgb = has_rgb;
  m.has_depth = has_depth;
  m.fx = 525.0 + n;
  m.fy = 525.5;
  m.cx = 319.5;
  m.cy = 239.5 - n;
  m.distortion = {0.1, -0.2, 0.001, -0.002, 0.05 * n};
  for (int i = 0; i < 16; ++i) m.pose[i] = (i % 5 == 0) ? 1.0 : 0.01 * (i + n);
  m.pose[12] = m.pose[13] = m.pose[14] = 0;
  m.pose[15] = 1;
  std::mt19937 rng(static_cast<uint32_t>(n * 7919 + w));
  f.rgb_stride = w * 3 + pad;
  f.depth_stride = w * 2 + pad;
  f.rgb.resize(size_t{f.rgb_stride} * h);
  f.depth.resize(size_t{f.depth_stride} / 2 * h);
  for (auto& b : f.rgb) b = static_cast<uint8_t>(rng());
  for (auto& d : f.depth) d = static_cast<uint16_t>(rng());
  m.content_hash = ContentHash(m, f.pixels());
  return f;
}

RecorderOptions Opts(const std::string& dir) {
  RecorderOptions o;
  o.dir = dir + "/frames";
  o.segment_bytes = 256 << 10;
  return o;
}

// The packed rows of the source, for a bit-for-bit comparison with a record.
std::vector<uint8_t> PackedRgb(const TestFrame& f) {
  std::vector<uint8_t> out;
  for (uint32_t y = 0; y < f.meta.height; ++y) {
    const uint8_t* row = f.rgb.data() + size_t{y} * f.rgb_stride;
    out.insert(out.end(), row, row + f.meta.width * 3);
  }
  return out;
}
std::vector<uint8_t> PackedDepth(const TestFrame& f) {
  std::vector<uint8_t> out;
  const auto* base = reinterpret_cast<const uint8_t*>(f.depth.data());
  for (uint32_t y = 0; y < f.meta.height; ++y) {
    const uint8_t* row = base + size_t{y} * f.depth_stride;
    out.insert(out.end(), row, row + f.meta.width * 2);
  }
  return out;
}

void ExpectSameMeta(const FrameMeta& a, const FrameMeta& b) {
  EXPECT_EQ(a.camera_id, b.camera_id);
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.camera_frame, b.camera_frame);
  EXPECT_EQ(a.vtime, b.vtime);
  EXPECT_EQ(a.content_hash, b.content_hash);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.has_rgb, b.has_rgb);
  EXPECT_EQ(a.has_depth, b.has_depth);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.distortion, b.distortion);
  EXPECT_EQ(a.pose, b.pose);
}

uint64_t RecordBytes(const TestFrame& f) { return store::RecordSize(f.meta.payload_bytes()); }

TEST(FrameRecorder, FramesReadBackBitIdenticalWithTheirMetadata) {
  TempDir t;
  std::vector<TestFrame> frames;
  frames.push_back(MakeFrame("head", 1, 64, 48));
  frames.push_back(MakeFrame("head", 2, 64, 48, true, false));     // rgb only
  frames.push_back(MakeFrame("side", 1, 33, 17, false, true, 2));  // depth only, odd size
  frames.push_back(MakeFrame("head", 3, 64, 48, true, true, 0));   // packed source rows
  frames.push_back(MakeFrame("head", 4, 640, 480));                // a full VGA RGB-D frame
  frames.back().meta.frame_id = (uint64_t{2} << 48) | 4;
  {
    RecorderOptions o = Opts(t.path());
    o.run = 3;
    auto r = FrameRecorder::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    for (size_t i = 0; i < frames.size(); ++i) {
      auto out = (*r)->Record(frames[i].meta, frames[i].pixels());
      ASSERT_TRUE(out.ok()) << out.status().ToString();
      EXPECT_EQ(out->kind, RecordOutcome::kRecorded);
      EXPECT_EQ(out->seq, i + 1);
    }
    EXPECT_EQ((*r)->status().frames, frames.size());
  }
  // The segments are an ordinary store log: the store's own verifier accepts them.
  auto v = store::Verify(t.path() + "/frames");
  ASSERT_TRUE(v.ok());
  EXPECT_TRUE(v->ok());
  EXPECT_EQ(v->records, frames.size());

  auto log = FramesLog::Open(t.path() + "/frames");
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  EXPECT_TRUE(log->damage().empty());
  ASSERT_EQ(log->frames().size(), frames.size());
  EXPECT_EQ(log->SeqRanges(), "seqs 1\u20135");
  uint64_t run_bytes = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    auto got = log->Read(i + 1);
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    SCOPED_TRACE("seq " + std::to_string(i + 1));
    ExpectSameMeta(got->view.meta, frames[i].meta);
    EXPECT_EQ(got->view.meta.run, 3u);
    run_bytes += RecordBytes(frames[i]);
    EXPECT_EQ(got->view.meta.run_bytes, run_bytes);
    std::vector<uint8_t> rgb(got->view.rgb.begin(), got->view.rgb.end());
    std::vector<uint8_t> depth(got->view.depth.begin(), got->view.depth.end());
    EXPECT_EQ(rgb, frames[i].meta.has_rgb ? PackedRgb(frames[i]) : std::vector<uint8_t>{});
    EXPECT_EQ(depth, frames[i].meta.has_depth ? PackedDepth(frames[i]) : std::vector<uint8_t>{});
    EXPECT_EQ(ContentHashPacked(got->view.rgb, got->view.depth), frames[i].meta.content_hash);
  }
  auto by_id = log->ReadFrameId(frames[2].meta.frame_id);
  ASSERT_TRUE(by_id.ok()) << by_id.status().ToString();
  EXPECT_EQ(by_id->view.meta.camera_id, "side");
  EXPECT_EQ(by_id->seq, 3u);
}

TEST(FrameRecorder, MissingSeqNamesWhatExists) {
  TempDir t;
  auto r = FrameRecorder::Open(Opts(t.path()));
  ASSERT_TRUE(r.ok());
  for (uint64_t n = 1; n <= 3; ++n) {
    TestFrame f = MakeFrame("head", n, 8, 6);
    ASSERT_TRUE((*r)->Record(f.meta, f.pixels()).ok());
  }
  r->reset();  // closed: everything written (kNone writes behind Append)
  auto log = FramesLog::Open(t.path() + "/frames");
  ASSERT_TRUE(log.ok());
  auto got = log->Read(12);
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.status().code(), Code::kNotFound);
  EXPECT_EQ(got.status().message(), "no frame record at seq 12; frames are seqs 1\u20133");
  auto none = log->ReadFrameId(99);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no recorded frame has id 99"), std::string::npos);
  EXPECT_NE(none.status().message().find("camera head ids"), std::string::npos);
  // An empty frames directory: no log, and the message says why.
  TempDir empty;
  auto nolog = FramesLog::Open(empty.path() + "/frames");
  ASSERT_FALSE(nolog.ok());
  EXPECT_EQ(nolog.status().code(), Code::kNotFound);
  EXPECT_NE(nolog.status().message().find("record_frames"), std::string::npos);
}

TEST(FrameRecorder, CapStopsRecordingOnceAndSaysWhere) {
  TempDir t;
  TestFrame f1 = MakeFrame("head", 1, 32, 24);
  RecorderOptions o = Opts(t.path());
  // Room for exactly three frames of this size.
  o.max_bytes = 3 * RecordBytes(f1) + RecordBytes(f1) / 2;
  auto r = FrameRecorder::Open(o);
  ASSERT_TRUE(r.ok());
  std::vector<RecordOutcome::Kind> kinds;
  std::optional<StopNotice> notice;
  int notices = 0;
  for (uint64_t n = 1; n <= 6; ++n) {
    TestFrame f = MakeFrame("head", n, 32, 24);
    auto out = (*r)->Record(f.meta, f.pixels());
    ASSERT_TRUE(out.ok()) << out.status().ToString();
    kinds.push_back(out->kind);
    if (out->notice) {
      notice = out->notice;
      ++notices;
    }
  }
  using K = RecordOutcome::Kind;
  EXPECT_EQ(kinds, (std::vector<K>{K::kRecorded, K::kRecorded, K::kRecorded, K::kStopped,
                                   K::kSkipped, K::kSkipped}));
  ASSERT_EQ(notices, 1);
  EXPECT_EQ(notice->reason, "max_bytes");
  EXPECT_EQ(notice->max_bytes, o.max_bytes);
  EXPECT_EQ(notice->bytes, 3 * RecordBytes(f1));
  EXPECT_EQ(notice->last_seq, 3u);
  EXPECT_EQ(notice->last_frame_id, (uint64_t{1} << 48) | 3);
  EXPECT_EQ(notice->last_vtime, 3 * 33'333'333);
  EXPECT_EQ(notice->refused_frame_id, (uint64_t{1} << 48) | 4);
  EXPECT_NE(notice->message.find("record_frames.max_bytes " + std::to_string(o.max_bytes)),
            std::string::npos);
  RecorderStatus st = (*r)->status();
  EXPECT_TRUE(st.stopped);
  EXPECT_EQ(st.frames, 3u);
  EXPECT_LE(st.bytes, o.max_bytes);
  EXPECT_FALSE((*r)->Wants("head", 7));
  r->reset();

  // The frames log holds three frames and the stop marker.
  auto log = FramesLog::Open(o.dir);
  ASSERT_TRUE(log.ok());
  EXPECT_EQ(log->frames().size(), 3u);
  ASSERT_EQ(log->stops().size(), 1u);
  EXPECT_EQ(nlohmann::json::parse(log->stops()[0])["last_seq"], 3);

  // A restart in the same run stays stopped; a new run records again.
  auto again = FrameRecorder::Open(o);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE((*again)->status().stopped);
  TestFrame f7 = MakeFrame("head", 7, 32, 24);
  auto out = (*again)->Record(f7.meta, f7.pixels());
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->kind, K::kSkipped);
  EXPECT_FALSE(out->notice.has_value());
  (*again)->BeginRun(2);
  out = (*again)->Record(f7.meta, f7.pixels());
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->kind, K::kRecorded);
}

TEST(FrameRecorder, RestartInTheSameRunKeepsCountingTowardsTheCap) {
  TempDir t;
  TestFrame f1 = MakeFrame("head", 1, 16, 16);
  RecorderOptions o = Opts(t.path());
  o.max_bytes = 3 * RecordBytes(f1);  // exactly three
  for (uint64_t n = 1; n <= 2; ++n) {
    auto r = FrameRecorder::Open(o);  // a restart before each frame
    ASSERT_TRUE(r.ok());
    TestFrame f = MakeFrame("head", n, 16, 16);
    auto out = (*r)->Record(f.meta, f.pixels());
    ASSERT_TRUE(out.ok());
    EXPECT_EQ(out->kind, RecordOutcome::kRecorded);
  }
  auto r = FrameRecorder::Open(o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)->status().bytes, 2 * RecordBytes(f1));
  TestFrame f3 = MakeFrame("head", 3, 16, 16), f4 = MakeFrame("head", 4, 16, 16);
  EXPECT_EQ((*r)->Record(f3.meta, f3.pixels())->kind, RecordOutcome::kRecorded);
  EXPECT_EQ((*r)->Record(f4.meta, f4.pixels())->kind, RecordOutcome::kStopped);
  r->reset();
  // Another run's frames do not count.
  RecorderOptions o2 = o;
  o2.run = 2;
  auto r2 = FrameRecorder::Open(o2);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ((*r2)->status().bytes, 0u);
  EXPECT_FALSE((*r2)->status().stopped);
}

TEST(FrameRecorder, CameraFilterAndEvery) {
  TempDir t;
  RecorderOptions o = Opts(t.path());
  o.cameras = {"head"};
  o.every = 3;
  auto r = FrameRecorder::Open(o);
  ASSERT_TRUE(r.ok());
  for (uint64_t n = 1; n <= 7; ++n) {
    for (const char* cam : {"head", "side"}) {
      TestFrame f = MakeFrame(cam, n, 8, 8);
      ASSERT_TRUE((*r)->Record(f.meta, f.pixels()).ok());
    }
  }
  EXPECT_EQ((*r)->status().skipped, 11u);
  r->reset();
  auto log = FramesLog::Open(o.dir);
  ASSERT_TRUE(log.ok());
  std::vector<uint64_t> numbers;
  for (const auto& e : log->frames()) {
    EXPECT_EQ(e.meta.camera_id, "head");
    numbers.push_back(e.meta.camera_frame);
  }
  EXPECT_EQ(numbers, (std::vector<uint64_t>{1, 4, 7}));
}

TEST(FrameRecorder, BadMetadataIsRefusedAndRecordingGoesOn) {
  TempDir t;
  auto r = FrameRecorder::Open(Opts(t.path()));
  ASSERT_TRUE(r.ok());
  TestFrame f = MakeFrame("head", 1, 8, 8);
  FrameMeta bad = f.meta;
  bad.camera_id = "no spaces";
  auto out = (*r)->Record(bad, f.pixels());
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("camera_id"), std::string::npos);
  FramePixels short_stride = f.pixels();
  short_stride.rgb_stride = 3;
  EXPECT_FALSE((*r)->Record(f.meta, short_stride).ok());
  EXPECT_EQ((*r)->Record(f.meta, f.pixels())->kind, RecordOutcome::kRecorded);
}

// Flips one byte inside the pixels of the record at `seq` in the frames log's segment.
void FlipPixelByte(const std::string& frames_dir, uint64_t seq) {
  auto log = FramesLog::Open(frames_dir);
  ASSERT_TRUE(log.ok());
  const FrameEntry* e = nullptr;
  for (const auto& f : log->frames()) {
    if (f.seq == seq) e = &f;
  }
  ASSERT_NE(e, nullptr);
  std::fstream io(frames_dir + "/" + e->file, std::ios::in | std::ios::out | std::ios::binary);
  const uint64_t at = e->offset + store::kRecordHeaderSize + kFrameHeaderBytes + 5;
  io.seekg(static_cast<std::streamoff>(at));
  char c = 0;
  io.read(&c, 1);
  c = static_cast<char>(c ^ 0x40);
  io.seekp(static_cast<std::streamoff>(at));
  io.write(&c, 1);
}

TEST(FrameRecorder, CorruptionOfOneRecordIsAnErrorNamingItsSeq) {
  TempDir t;
  RecorderOptions o = Opts(t.path());
  // One record per segment: seq 2 lies in a sealed segment, so its damage is corruption
  // (docs/log-format.md, "Recovery"), and seq 3 in the next segment stays readable.
  o.segment_bytes = 8192;
  {
    auto r = FrameRecorder::Open(o);
    ASSERT_TRUE(r.ok());
    for (uint64_t n = 1; n <= 4; ++n) {
      TestFrame f = MakeFrame("head", n, 32, 24);
      ASSERT_TRUE((*r)->Record(f.meta, f.pixels()).ok());
    }
  }
  FlipPixelByte(o.dir, 2);
  auto log = FramesLog::Open(o.dir);
  ASSERT_TRUE(log.ok()) << log.status().ToString();
  ASSERT_FALSE(log->damage().empty());
  EXPECT_EQ(log->damage()[0].seq, 2u);
  auto ok1 = log->Read(1);
  EXPECT_TRUE(ok1.ok()) << ok1.status().ToString();
  auto bad = log->Read(2);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), Code::kDataLoss);
  EXPECT_EQ(bad.status().message().rfind("seq 2 is damaged: ", 0), 0u) << bad.status().message();
  EXPECT_NE(bad.status().message().find("chain"), std::string::npos) << bad.status().message();
  EXPECT_NE(bad.status().message().find("frames readable: seqs 1, 3–4"), std::string::npos)
      << bad.status().message();
  auto ok3 = log->Read(3);
  EXPECT_TRUE(ok3.ok()) << ok3.status().ToString();
  // And the store's verifier sees it as well.
  auto v = store::Verify(o.dir);
  ASSERT_TRUE(v.ok());
  EXPECT_FALSE(v->problems.empty());
}

TEST(FrameRecorder, RecordWhosePixelsDoNotMatchItsHashIsAnError) {
  TempDir t;
  const std::string dir = t.path() + "/frames";
  {
    store::Options so;
    so.dir = dir;
    so.max_payload_bytes = kMaxFramePayload;
    auto s = store::Store::Open(so);
    ASSERT_TRUE(s.ok());
    TestFrame f = MakeFrame("head", 1, 16, 8);
    f.meta.content_hash ^= 1;  // a producer that lied, or a recorder bug
    std::string payload;
    EncodeFrame(f.meta, f.pixels(), &payload);
    store::Event e{kFrameRecordType, kFrameSchema, 0, payload};
    ASSERT_TRUE((*s)->Append({&e, 1}).ok());
  }
  auto log = FramesLog::Open(dir);
  ASSERT_TRUE(log.ok());
  EXPECT_TRUE(log->damage().empty());
  auto got = log->Read(1);
  ASSERT_FALSE(got.ok());
  EXPECT_EQ(got.status().code(), Code::kDataLoss);
  EXPECT_NE(got.status().message().find("seq 1: frame"), std::string::npos);
  EXPECT_NE(got.status().message().find("content hash mismatch"), std::string::npos);
}

TEST(FrameRecord, DecodeRefusesInconsistentHeaders) {
  TestFrame f = MakeFrame("head", 1, 4, 3);
  std::string payload;
  EncodeFrame(f.meta, f.pixels(), &payload);
  ASSERT_TRUE(DecodeFrame(payload, 9).ok());
  auto broken = [&](size_t off, char v) {
    std::string p = payload;
    p[off] = v;
    return DecodeFrame(p, 9);
  };
  auto r = broken(0, 'X');
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "seq 9: frame record: magic: expected \"HRCFRAME\"");
  EXPECT_FALSE(broken(12, 2).ok());  // rgb encoding
  EXPECT_FALSE(broken(56, 5).ok());  // width no longer matches the sizes
  EXPECT_FALSE(broken(64, 1).ok());  // rgb stride
  EXPECT_FALSE(DecodeFrame(payload.substr(0, payload.size() - 1), 9).ok());
  EXPECT_FALSE(DecodeFrame(payload.substr(0, 100), 9).ok());
}

}  // namespace
}  // namespace hrc::frames
