// store/test_util.cc — see test_util.h.
#include "store/test_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hrc::store::testing {

TempDir::TempDir(bool fast) {
  const char* base = std::getenv("TMPDIR");
  std::string root = base ? base : "/tmp";
  if (fast && ::access("/dev/shm", W_OK) == 0) root = "/dev/shm";
  std::string tmpl = root + "/hrc_store_XXXXXX";
  char* p = ::mkdtemp(tmpl.data());
  if (p == nullptr) std::abort();
  path_ = p;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

Options SmallOptions(const std::string& dir, FileSystem* fs) {
  Options o;
  o.dir = dir;
  o.segment_bytes = 64 * 1024;
  o.max_payload_bytes = 4096;
  o.fs = fs;
  return o;
}

std::string PayloadFor(uint64_t seq, size_t len) {
  std::string p(len, '\0');
  uint64_t x = seq * 0x9E3779B97F4A7C15ull + 1;
  for (size_t i = 0; i < len; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    p[i] = static_cast<char>(x & 0xFF);
  }
  return p;
}

void AppendN(Store* s, int n, size_t len) {
  for (int i = 0; i < n; ++i) {
    uint64_t seq = s->last_seq() + 1;
    std::string p = PayloadFor(seq, len);
    Event e{7, 1, static_cast<int64_t>(seq) * 1000, p};
    auto t = s->Append({&e, 1});
    ASSERT_TRUE(t.ok()) << t.status().ToString();
    ASSERT_EQ(*t, seq);
    ASSERT_TRUE(s->WaitDurable(*t).ok());
  }
}

std::vector<Record> ReadAll(Store* s) {
  std::vector<Record> out;
  auto r = s->ReadFrom(1);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  if (!r.ok()) return out;
  Record rec;
  for (;;) {
    auto more = (*r)->Next(&rec);
    EXPECT_TRUE(more.ok()) << more.status().ToString();
    if (!more.ok() || !*more) break;
    out.push_back(rec);
  }
  return out;
}

std::vector<std::string> SegmentFiles(const std::string& dir) {
  std::vector<std::string> v;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/wal")) {
    std::string n = e.path().filename().string();
    if (n.size() == 24 && n.substr(20) == ".seg") v.push_back(n);
  }
  std::sort(v.begin(), v.end());
  return v;
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace hrc::store::testing
