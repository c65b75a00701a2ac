// daemon/ctl/ctl_frames.cc — `hrcctl frames DATA_DIR`: the camera frames a run recorded
// (`record_frames:` in the cell; docs/log-format.md, "Frame segments").
//   hrcctl frames DATA_DIR                      list: seq, run, camera, frame id, camera frame,
//                                               vtime, size, streams, content hash
//   hrcctl frames DATA_DIR --seq N -o f.png     export one frame: rgb8 as an 8-bit RGB PNG,
//   hrcctl frames DATA_DIR --frame ID -o f.png  or with --depth its depth16 as a 16-bit
//                                               grayscale PNG (millimetres)
// Offline and read-only (no lock: it works beside a running hrcd). Every record's framing,
// chain CRC and content hash are checked before it is shown or exported: a damaged frame is
// an error naming its seq, never a wrong picture. Exit codes (commands.h): 0 ok; 1 the frames
// log is damaged or the frame asked for is (its seq named); 2 usage, no frames log, no such
// seq or frame, or the PNG cannot be written.
#include <png.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "daemon/ctl/commands.h"
#include "daemon/frames/frames_log.h"

namespace hrc::ctl {
namespace {

struct FramesArgs {
  std::string dir;
  bool json = false;
  std::optional<uint64_t> seq;
  std::optional<uint64_t> frame_id;
  std::optional<uint64_t> run;
  std::optional<std::string> camera;
  std::string out;
  bool depth = false;
};

// DATA_DIR/frames, or DATA_DIR itself when it is a frames directory already.
std::string FramesDir(const std::string& dir) {
  std::error_code ec;
  if (std::filesystem::is_directory(dir + "/frames", ec)) return dir + "/frames";
  return dir;
}

std::string Seconds(int64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", static_cast<double>(ns) / 1e9);
  return buf;
}

std::string Streams(const frames::FrameMeta& m) {
  if (m.has_rgb && m.has_depth) return "rgb8+depth16";
  return m.has_rgb ? "rgb8" : "depth16";
}

// The libpng part: only trivially destructible locals, since libpng reports errors by
// longjmp back to the setjmp here. Rows of `width` pixels, 8-bit RGB (3 bytes per pixel) or
// 16-bit gray (uint16 little-endian, swapped to PNG's big-endian by libpng). false on error.
bool WritePngRows(FILE* fp, uint32_t width, uint32_t height, bool gray16, const uint8_t* base,
                  png_text* text, int ntext) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, width, height, gray16 ? 16 : 8,
               gray16 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_text(png, info, text, ntext);
  png_write_info(png, info);
  if (gray16) png_set_swap(png);  // our uint16 rows are little-endian
  const size_t row = size_t{width} * (gray16 ? 2 : 3);
  for (uint32_t y = 0; y < height; ++y) png_write_row(png, base + row * y);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// One frame as a PNG, its provenance (camera, frame id, seq, vtime, hash) in tEXt chunks.
// An error names the path.
Status WritePng(const std::string& path, const frames::RecordedFrame& f, bool depth) {
  const frames::FrameMeta& m = f.view.meta;
  const std::string seq = std::to_string(f.seq), id = std::to_string(m.frame_id),
                    vtime = std::to_string(m.vtime), hash = frames::HashHex(m.content_hash),
                    stream = depth ? "depth16 (millimetres, 0 = no depth)" : "rgb8";
  const char* keys[6] = {"hrc.camera",   "hrc.frame_id",     "hrc.frames_seq",
                         "hrc.vtime_ns", "hrc.content_hash", "hrc.stream"};
  const std::string* vals[6] = {&m.camera_id, &id, &seq, &vtime, &hash, &stream};
  png_text text[6] = {};
  for (int i = 0; i < 6; ++i) {
    text[i].compression = PNG_TEXT_COMPRESSION_NONE;
    text[i].key = const_cast<char*>(keys[i]);
    text[i].text = const_cast<char*>(vals[i]->c_str());
  }
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (fp == nullptr) return InvalidArgument(path + ": cannot open for writing");
  const bool ok = WritePngRows(fp, m.width, m.height, depth,
                               depth ? f.view.depth.data() : f.view.rgb.data(), text, 6);
  const bool closed = std::fclose(fp) == 0;
  if (!ok || !closed) return InvalidArgument(path + ": writing the PNG failed (disk full?)");
  return Status::Ok();
}

int Export(const FramesArgs& a, frames::FramesLog& log) {
  auto f = a.seq ? log.Read(*a.seq) : log.ReadFrameId(*a.frame_id, a.run);
  if (!f.ok()) {
    std::fprintf(stderr, "hrcctl frames: %s\n", f.status().message().c_str());
    return f.status().code() == Code::kDataLoss ? kExitCheckFailed : kExitUsage;
  }
  const frames::FrameMeta& m = f->view.meta;
  if (a.depth && !m.has_depth) {
    std::fprintf(stderr,
                 "hrcctl frames: seq %llu (camera %s) has no depth stream, only rgb8; "
                 "leave out --depth\n",
                 static_cast<unsigned long long>(f->seq), m.camera_id.c_str());
    return kExitUsage;
  }
  if (!a.depth && !m.has_rgb) {
    std::fprintf(stderr,
                 "hrcctl frames: seq %llu (camera %s) has no rgb stream, only "
                 "depth16; add --depth\n",
                 static_cast<unsigned long long>(f->seq), m.camera_id.c_str());
    return kExitUsage;
  }
  if (Status s = WritePng(a.out, *f, a.depth); !s.ok()) {
    std::fprintf(stderr, "hrcctl frames: %s\n", s.message().c_str());
    return kExitUsage;
  }
  std::cout << "wrote " << a.out << ": seq " << f->seq << ", camera " << m.camera_id << ", frame "
            << m.frame_id << ", " << m.width << "x" << m.height << " "
            << (a.depth ? "depth16 (16-bit gray, mm)" : "rgb8") << ", vtime " << Seconds(m.vtime)
            << " s, hash " << frames::HashHex(m.content_hash) << "\n";
  return kExitOk;
}

int List(const FramesArgs& a, const frames::FramesLog& log) {
  bool bad = false;
  nlohmann::json rows = nlohmann::json::array();
  if (!a.json) {
    std::printf("%8s %4s %-12s %18s %8s %12s %9s %-13s %10s %s\n", "seq", "run", "camera",
                "frame_id", "cam_frame", "vtime_s", "size", "streams", "bytes", "hash");
  }
  for (const auto& e : log.frames()) {
    const frames::FrameMeta& m = e.meta;
    if (a.camera && m.camera_id != *a.camera) continue;
    if (a.run && m.run != *a.run) continue;
    bad = bad || !e.hash_ok;
    if (a.json) {
      rows.push_back({{"seq", e.seq},
                      {"run", m.run},
                      {"camera", m.camera_id},
                      {"frame_id", m.frame_id},
                      {"camera_frame", m.camera_frame},
                      {"vtime", m.vtime},
                      {"width", m.width},
                      {"height", m.height},
                      {"streams", Streams(m)},
                      {"bytes", e.payload_bytes},
                      {"content_hash", frames::HashHex(m.content_hash)},
                      {"hash_ok", e.hash_ok},
                      {"fx", m.fx},
                      {"fy", m.fy},
                      {"cx", m.cx},
                      {"cy", m.cy},
                      {"distortion", m.distortion},
                      {"pose", m.pose}});
      continue;
    }
    const std::string size = std::to_string(m.width) + "x" + std::to_string(m.height);
    std::printf("%8llu %4llu %-12s %18llu %8llu %12s %9s %-13s %10llu %s%s\n",
                static_cast<unsigned long long>(e.seq), static_cast<unsigned long long>(m.run),
                m.camera_id.c_str(), static_cast<unsigned long long>(m.frame_id),
                static_cast<unsigned long long>(m.camera_frame), Seconds(m.vtime).c_str(),
                size.c_str(), Streams(m).c_str(), static_cast<unsigned long long>(e.payload_bytes),
                frames::HashHex(m.content_hash).c_str(),
                e.hash_ok ? "" : "  CONTENT HASH MISMATCH");
  }
  nlohmann::json damage = nlohmann::json::array();
  for (const auto& d : log.damage()) {
    bad = bad || !d.torn_tail;
    damage.push_back({{"file", d.file},
                      {"offset", d.offset},
                      {"seq", d.seq},
                      {"what", d.what},
                      {"torn_tail", d.torn_tail}});
    if (!a.json) {
      std::printf("%s seq %llu: %s/%s offset %llu: %s\n",
                  d.torn_tail ? "torn tail at" : "DAMAGED at",
                  static_cast<unsigned long long>(d.seq), log.dir().c_str(), d.file.c_str(),
                  static_cast<unsigned long long>(d.offset), d.what.c_str());
    }
  }
  nlohmann::json stops = nlohmann::json::array();
  for (const auto& s : log.stops()) {
    nlohmann::json j = nlohmann::json::parse(s, nullptr, false);
    stops.push_back(j);
    if (!a.json && j.is_object()) {
      std::printf("recording stopped in run %llu: %s\n",
                  static_cast<unsigned long long>(j.value("run", uint64_t{0})),
                  j.value("message", std::string("?")).c_str());
    }
  }
  if (a.json) {
    std::cout << nlohmann::json{{"dir", log.dir()},
                                {"frames", rows},
                                {"damage", damage},
                                {"stops", stops},
                                {"ok", !bad}}
                     .dump()
              << "\n";
  } else {
    const std::string tail =
        bad ? "; DAMAGED (see above; `hrcctl log verify " + log.dir() + "`)" : "";
    std::printf("%zu frame(s), %s%s\n", log.frames().size(), log.SeqRanges().c_str(), tail.c_str());
  }
  return bad ? kExitCheckFailed : kExitOk;
}

int Frames(const FramesArgs& a) {
  if (a.seq && a.frame_id) {
    std::fprintf(stderr, "hrcctl frames: give --seq or --frame, not both\n");
    return kExitUsage;
  }
  const bool exporting = a.seq || a.frame_id;
  if (exporting && a.out.empty()) {
    std::fprintf(stderr, "hrcctl frames: name the PNG to write with -o FILE\n");
    return kExitUsage;
  }
  if (!exporting && (!a.out.empty() || a.depth)) {
    std::fprintf(stderr,
                 "hrcctl frames: -o and --depth export one frame: give --seq N or "
                 "--frame ID\n");
    return kExitUsage;
  }
  auto log = frames::FramesLog::Open(FramesDir(a.dir));
  if (!log.ok()) {
    std::fprintf(stderr, "hrcctl frames: %s\n", log.status().message().c_str());
    return kExitUsage;
  }
  return exporting ? Export(a, *log) : List(a, *log);
}

void AddFramesCommands(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<FramesArgs>();
  CLI::App* c = app.add_subcommand(
      "frames",
      "list the camera frames a run recorded (record_frames: in the cell; DATA_DIR/frames), "
      "or export one as a PNG (--seq N or --frame ID, -o FILE; --depth for the 16-bit depth "
      "image). Every record's CRCs and content hash are checked. Exit 0 ok; 1 damaged (its "
      "seq named); 2 usage, no frames log, no such frame, PNG not written");
  c->add_option("dir", args->dir, "hrcd's data directory (or its frames/ directory)")->required();
  c->add_option("--seq", args->seq, "the frame record at this frames-log seq");
  c->add_option("--frame", args->frame_id, "the frame with this frame id (as results name it)");
  c->add_option("--run", args->run, "with --frame or the list: only this run's frames");
  c->add_option("--camera", args->camera, "list only this camera's frames");
  c->add_option("-o,--output", args->out, "the PNG file to write");
  c->add_flag("--depth", args->depth,
              "export the depth16 stream as a 16-bit grayscale PNG (millimetres)");
  c->add_flag("--json", args->json, "the list as one JSON object");
  c->callback([args, exit_code] { *exit_code = Frames(*args); });
}

HRC_CTL_COMMANDS(15, AddFramesCommands);

}  // namespace
}  // namespace hrc::ctl
