// daemon/ctl/ctl_frames_test.cc — the built `hrcctl frames` end to end: frames recorded by the
// frame recorder (daemon/frames/recorder.h) are listed, exported as PNGs (8-bit RGB and, with
// --depth, 16-bit gray) that libpng reads back pixel for pixel, and a missing seq, a
// missing stream and a damaged record are errors naming the seq.
#include <gtest/gtest.h>
#include <png.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/frames/frames_log.h"
#include "daemon/frames/recorder.h"
#include "store/record.h"

namespace hrc::frames {
namespace {
namespace fs = std::filesystem;

struct CtlRun {
  int code = -1;
  std::string out;  // stdout
  std::string all;  // stdout and stderr
};

CtlRun Run(const std::string& cmd) {
  CtlRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

CtlRun Hrcctl(const std::string& args) {
  const char* bin = std::getenv("HRC_BINARY_DIR");
  std::string exe = std::string(bin ? bin : ".") + "/daemon/ctl/hrcctl " + args;
  CtlRun r = Run(exe + " 2>/dev/null");
  r.all = Run(exe + " 2>&1").out;
  return r;
}

// A PNG read back with libpng: 8-bit RGB or 16-bit gray (as host-order uint16 values).
struct Png {
  uint32_t width = 0, height = 0;
  int bit_depth = 0, color_type = -1;
  std::vector<uint8_t> rgb;
  std::vector<uint16_t> gray;
  std::map<std::string, std::string> text;
};

bool ReadPng(const std::string& path, Png* out) {
  FILE* fp = std::fopen(path.c_str(), "rb");
  if (fp == nullptr) return false;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::fclose(fp);
    return false;
  }
  png_init_io(png, fp);
  png_read_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
  out->color_type = png_get_color_type(png, info);
  png_textp text = nullptr;
  int ntext = 0;
  png_get_text(png, info, &text, &ntext);
  for (int i = 0; i < ntext; ++i) out->text[text[i].key] = text[i].text;
  if (out->bit_depth == 16) png_set_swap(png);  // big-endian in the file, host order here
  png_read_update_info(png, info);
  const size_t row = png_get_rowbytes(png, info);
  std::vector<uint8_t> bytes(row * out->height);
  for (uint32_t y = 0; y < out->height; ++y) png_read_row(png, bytes.data() + row * y, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(fp);
  if (out->bit_depth == 16) {
    out->gray.resize(bytes.size() / 2);
    std::memcpy(out->gray.data(), bytes.data(), bytes.size());
  } else {
    out->rgb = std::move(bytes);
  }
  return true;
}

class HrcctlFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("hrc_ctl_frames_" + std::to_string(getpid()))).string();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    RecorderOptions o;
    o.dir = dir_ + "/frames";
    o.run = 1;
    // One record per segment, so a damaged frame lies in a sealed segment: corruption, not
    // a torn tail (docs/log-format.md, "Recovery"), and the frames after it stay readable.
    o.segment_bytes = 8192;
    auto r = FrameRecorder::Open(o);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    for (uint32_t n = 1; n <= 3; ++n) {
      FrameMeta m;
      m.camera_id = n == 3 ? "side" : "head";
      m.camera_frame = n == 3 ? 1 : n;
      m.frame_id = ((n == 3 ? uint64_t{2} : uint64_t{1}) << 48) | m.camera_frame;
      m.vtime = int64_t{n} * 33'333'333;
      m.width = 40;
      m.height = 30;
      m.has_rgb = n != 3;  // the side camera is depth only
      m.has_depth = true;
      m.fx = m.fy = 100;
      m.cx = 19.5;
      m.cy = 14.5;
      m.pose[0] = m.pose[5] = m.pose[10] = m.pose[15] = 1;
      std::vector<uint8_t> rgb(40 * 30 * 3);
      std::vector<uint16_t> depth(40 * 30);
      for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<uint8_t>(i * 13 + n);
      // Values above 255 and in both bytes, so a byte-order slip shows.
      for (size_t i = 0; i < depth.size(); ++i) depth[i] = static_cast<uint16_t>(300 + i * 41 + n);
      FramePixels px{m.has_rgb ? rgb.data() : nullptr, 40 * 3, depth.data(), 40 * 2};
      m.content_hash = ContentHash(m, px);
      rgb_.push_back(rgb);
      depth_.push_back(depth);
      auto out = (*r)->Record(m, px);
      ASSERT_TRUE(out.ok()) << out.status().ToString();
      ASSERT_EQ(out->kind, RecordOutcome::kRecorded);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string dir_;
  std::vector<std::vector<uint8_t>> rgb_;
  std::vector<std::vector<uint16_t>> depth_;
};

TEST_F(HrcctlFrames, ListsTheRecordedFrames) {
  CtlRun r = Hrcctl("frames " + dir_);
  ASSERT_EQ(r.code, 0) << r.all;
  EXPECT_NE(r.out.find("head"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("side"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3 frame(s), seqs 1\u20133"), std::string::npos) << r.out;
  CtlRun j = Hrcctl("frames " + dir_ + " --json");
  ASSERT_EQ(j.code, 0) << j.all;
  auto doc = nlohmann::json::parse(j.out);
  ASSERT_EQ(doc["frames"].size(), 3u);
  EXPECT_EQ(doc["frames"][2]["camera"], "side");
  EXPECT_EQ(doc["frames"][2]["streams"], "depth16");
  EXPECT_EQ(doc["frames"][1]["frame_id"], (uint64_t{1} << 48) | 2);
  EXPECT_EQ(doc["ok"], true);
}

TEST_F(HrcctlFrames, ExportsRgbAndDepthPngsThatReadBackPixelForPixel) {
  const std::string rgb_png = dir_ + "/f2.png", depth_png = dir_ + "/f2d.png";
  CtlRun r = Hrcctl("frames " + dir_ + " --seq 2 -o " + rgb_png);
  ASSERT_EQ(r.code, 0) << r.all;
  EXPECT_NE(r.out.find("wrote " + rgb_png + ": seq 2, camera head"), std::string::npos) << r.out;
  Png p;
  ASSERT_TRUE(ReadPng(rgb_png, &p));
  EXPECT_EQ(p.width, 40u);
  EXPECT_EQ(p.height, 30u);
  EXPECT_EQ(p.bit_depth, 8);
  EXPECT_EQ(p.color_type, PNG_COLOR_TYPE_RGB);
  EXPECT_EQ(p.rgb, rgb_[1]);
  EXPECT_EQ(p.text["hrc.frames_seq"], "2");
  EXPECT_EQ(p.text["hrc.camera"], "head");

  // --frame ID names the same frame; --depth gives the 16-bit depth.
  const uint64_t id = (uint64_t{1} << 48) | 2;
  r = Hrcctl("frames " + dir_ + " --frame " + std::to_string(id) + " --depth -o " + depth_png);
  ASSERT_EQ(r.code, 0) << r.all;
  Png d;
  ASSERT_TRUE(ReadPng(depth_png, &d));
  EXPECT_EQ(d.bit_depth, 16);
  EXPECT_EQ(d.color_type, PNG_COLOR_TYPE_GRAY);
  EXPECT_EQ(d.gray, depth_[1]);
  // A frames/ directory works as well as the data directory.
  r = Hrcctl("frames " + dir_ + "/frames --seq 3 --depth -o " + depth_png);
  ASSERT_EQ(r.code, 0) << r.all;
  ASSERT_TRUE(ReadPng(depth_png, &d));
  EXPECT_EQ(d.gray, depth_[2]);
}

TEST_F(HrcctlFrames, ErrorsNameTheSeqAndWhatExists) {
  CtlRun r = Hrcctl("frames " + dir_ + " --seq 12 -o " + dir_ + "/x.png");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.all.find("no frame record at seq 12; frames are seqs 1\u20133"), std::string::npos)
      << r.all;
  EXPECT_FALSE(fs::exists(dir_ + "/x.png"));
  r = Hrcctl("frames " + dir_ + " --seq 3 -o " + dir_ + "/x.png");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.all.find("seq 3 (camera side) has no rgb stream"), std::string::npos) << r.all;
  r = Hrcctl("frames " + dir_ + " --seq 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.all.find("-o FILE"), std::string::npos) << r.all;
  r = Hrcctl("frames " + dir_ + "/nothing-here");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.all.find("no frames log"), std::string::npos) << r.all;
}

TEST_F(HrcctlFrames, ADamagedFrameIsAnErrorNamingItsSeqNotAPicture) {
  auto log = FramesLog::Open(dir_ + "/frames");
  ASSERT_TRUE(log.ok());
  const FrameEntry& e = log->frames()[1];
  {
    std::fstream io(dir_ + "/frames/" + e.file, std::ios::in | std::ios::out | std::ios::binary);
    const auto at =
        static_cast<std::streamoff>(e.offset + store::kRecordHeaderSize + kFrameHeaderBytes + 100);
    io.seekp(at);
    io.put('\x5a');
  }
  CtlRun r = Hrcctl("frames " + dir_ + " --seq 2 -o " + dir_ + "/bad.png");
  EXPECT_EQ(r.code, 1) << r.all;
  EXPECT_NE(r.all.find("seq 2 is damaged"), std::string::npos) << r.all;
  EXPECT_FALSE(fs::exists(dir_ + "/bad.png"));
  for (const char* seq : {"1", "3"}) {
    r = Hrcctl("frames " + dir_ + " --seq " + seq + " --depth -o " + dir_ + "/good.png");
    EXPECT_EQ(r.code, 0) << r.all;
  }
  r = Hrcctl("frames " + dir_);
  EXPECT_EQ(r.code, 1) << r.all;
  EXPECT_NE(r.out.find("DAMAGED at seq 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 frame(s), seqs 1, 3; DAMAGED"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace hrc::frames
