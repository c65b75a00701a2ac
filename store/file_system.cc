// store/file_system.cc — the POSIX file layer and the fault-injecting MemFileSystem.
#include "store/file_system.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace hrc::store {

Status ErrnoStatus(int err, const std::string& what) {
  std::string m = what + ": " + std::strerror(err);
  switch (err) {
    case ENOSPC:
    case EDQUOT:
      return ResourceExhausted("disk full: " + m);
    case ENOENT:
      return NotFound(m);
    case EEXIST:
    case EWOULDBLOCK:
      return Status(Code::kAlreadyExists, m);
    case EACCES:
    case EPERM:
    case EROFS:
      return FailedPrecondition(m);
    default:
      return DataLoss(m);
  }
}

namespace {

class PosixFile final : public File {
 public:
  PosixFile(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  ~PosixFile() override { ::close(fd_); }

  Status PWrite(uint64_t off, const void* data, size_t n) override {
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      ssize_t w = ::pwrite(fd_, p, n, static_cast<off_t>(off));
      if (w < 0) {
        if (errno == EINTR) continue;
        return ErrnoStatus(errno, "write " + path_ + " at offset " + std::to_string(off));
      }
      p += w;
      off += static_cast<uint64_t>(w);
      n -= static_cast<size_t>(w);
    }
    return Status::Ok();
  }
  Result<size_t> PRead(uint64_t off, void* data, size_t n) override {
    char* p = static_cast<char*>(data);
    size_t got = 0;
    while (got < n) {
      ssize_t r = ::pread(fd_, p + got, n - got, static_cast<off_t>(off + got));
      if (r < 0) {
        if (errno == EINTR) continue;
        return ErrnoStatus(errno, "read " + path_ + " at offset " + std::to_string(off + got));
      }
      if (r == 0) break;
      got += static_cast<size_t>(r);
    }
    return got;
  }
  Status Sync() override {
    if (::fdatasync(fd_) != 0) return ErrnoStatus(errno, "fdatasync " + path_);
    return Status::Ok();
  }
  Status Allocate(uint64_t size) override {
    int rc = ::fallocate(fd_, 0, 0, static_cast<off_t>(size));
    if (rc != 0 && (errno == EOPNOTSUPP || errno == ENOSYS)) {
      rc = ::posix_fallocate(fd_, 0, static_cast<off_t>(size));
      if (rc != 0) return ErrnoStatus(rc, "posix_fallocate " + path_);
      return Status::Ok();
    }
    if (rc != 0) return ErrnoStatus(errno, "fallocate " + path_);
    return Status::Ok();
  }
  Result<uint64_t> Size() override {
    struct stat st;
    if (::fstat(fd_, &st) != 0) return ErrnoStatus(errno, "stat " + path_);
    return static_cast<uint64_t>(st.st_size);
  }
  Status Truncate(uint64_t size) override {
    if (::ftruncate(fd_, static_cast<off_t>(size)) != 0) {
      return ErrnoStatus(errno, "truncate " + path_);
    }
    return Status::Ok();
  }

 private:
  int fd_;
  std::string path_;
};

class PosixLock final : public FileLock {
 public:
  explicit PosixLock(int fd) : fd_(fd) {}
  ~PosixLock() override {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }

 private:
  int fd_;
};

class PosixFileSystem final : public FileSystem {
 public:
  Result<std::unique_ptr<File>> Open(const std::string& path, OpenMode mode) override {
    int flags = O_CLOEXEC;
    switch (mode) {
      case OpenMode::kRead: flags |= O_RDONLY; break;
      case OpenMode::kReadWrite: flags |= O_RDWR; break;
      case OpenMode::kCreate: flags |= O_RDWR | O_CREAT | O_TRUNC; break;
    }
    int fd = ::open(path.c_str(), flags, 0644);
    if (fd < 0) return ErrnoStatus(errno, "open " + path);
    return std::unique_ptr<File>(new PosixFile(fd, path));
  }
  Status Rename(const std::string& from, const std::string& to) override {
    if (::rename(from.c_str(), to.c_str()) != 0) {
      return ErrnoStatus(errno, "rename " + from + " to " + to);
    }
    return Status::Ok();
  }
  Status Remove(const std::string& path) override {
    if (::unlink(path.c_str()) != 0) return ErrnoStatus(errno, "remove " + path);
    return Status::Ok();
  }
  Result<std::vector<std::string>> List(const std::string& dir) override {
    DIR* d = ::opendir(dir.c_str());
    if (d == nullptr) return ErrnoStatus(errno, "list " + dir);
    std::vector<std::string> names;
    while (struct dirent* e = ::readdir(d)) {
      std::string n = e->d_name;
      if (n != "." && n != "..") names.push_back(std::move(n));
    }
    ::closedir(d);
    std::sort(names.begin(), names.end());
    return names;
  }
  Status SyncDir(const std::string& dir) override {
    int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return ErrnoStatus(errno, "open directory " + dir);
    int rc = ::fsync(fd);
    int err = errno;
    ::close(fd);
    if (rc != 0) return ErrnoStatus(err, "fsync directory " + dir);
    return Status::Ok();
  }
  Status MkDir(const std::string& dir) override {
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
      return ErrnoStatus(errno, "mkdir " + dir);
    }
    return Status::Ok();
  }
  Result<std::unique_ptr<FileLock>> Lock(const std::string& path) override {
    int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return ErrnoStatus(errno, "open lock file " + path);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      int err = errno;
      ::close(fd);
      if (err == EWOULDBLOCK) {
        return Status(Code::kAlreadyExists,
                      path + " is locked by another process (is another hrcd running on this "
                             "data directory?)");
      }
      return ErrnoStatus(err, "flock " + path);
    }
    return std::unique_ptr<FileLock>(new PosixLock(fd));
  }
};

}  // namespace

FileSystem* FileSystem::Posix() {
  static PosixFileSystem* fs = new PosixFileSystem();  // never destroyed: used at exit
  return fs;
}

Result<std::string> ReadWholeFile(FileSystem* fs, const std::string& path) {
  auto f = fs->Open(path, OpenMode::kRead);
  if (!f.ok()) return f.status();
  auto size = (*f)->Size();
  if (!size.ok()) return size.status();
  std::string out(*size, '\0');
  auto got = (*f)->PRead(0, out.data(), out.size());
  if (!got.ok()) return got.status();
  out.resize(*got);
  return out;
}

Status ReadBuffer::ReadWholeFile(FileSystem* fs, const std::string& path) {
  size_ = 0;
  auto f = fs->Open(path, OpenMode::kRead);
  if (!f.ok()) return f.status();
  auto size = (*f)->Size();
  if (!size.ok()) return size.status();
  if (*size > capacity_) {
    data_ = std::make_unique_for_overwrite<char[]>(*size);
    capacity_ = *size;
  }
  auto got = (*f)->PRead(0, data_.get(), *size);
  if (!got.ok()) return got.status();
  size_ = *got;
  return Status::Ok();
}

Status WriteFileAtomic(FileSystem* fs, const std::string& dir, const std::string& name,
                       const std::string& bytes) {
  std::string tmp = dir + "/" + name + ".tmp";
  auto f = fs->Open(tmp, OpenMode::kCreate);
  if (!f.ok()) return f.status();
  HRC_RETURN_IF_ERROR((*f)->PWrite(0, bytes.data(), bytes.size()));
  HRC_RETURN_IF_ERROR((*f)->Sync());
  f->reset();
  HRC_RETURN_IF_ERROR(fs->Rename(tmp, dir + "/" + name));
  return fs->SyncDir(dir);
}

// ---------------------------------------------------------------------------
// MemFileSystem

struct MemFileSystem::Node {
  std::string data;          // current contents
  std::string durable;       // contents as of the last Sync
  std::set<uint64_t> dirty;  // 512-byte sectors written since the last Sync
  std::vector<bool> touched; // bytes written since the last Sync
};

struct MemFileSystem::DirOp {
  enum Kind { kCreate, kRename, kRemove } kind;
  std::string from, to;
  std::shared_ptr<Node> node;
};

class MemFileSystem::MemFile final : public File {
 public:
  MemFile(MemFileSystem* fs, std::shared_ptr<Node> node, bool writable)
      : fs_(fs), node_(std::move(node)), writable_(writable) {}

  Status PWrite(uint64_t off, const void* data, size_t n) override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    HRC_RETURN_IF_ERROR(fs_->Enter(Op::kWrite, true));
    if (!writable_) return DataLoss("write on a read-only file");
    if (node_->data.size() < off + n) node_->data.resize(off + n, '\0');
    std::memcpy(node_->data.data() + off, data, n);
    if (n > 0) {
      for (uint64_t s = off / 512; s <= (off + n - 1) / 512; ++s) node_->dirty.insert(s);
      if (node_->touched.size() < off + n) node_->touched.resize(off + n, false);
      for (uint64_t i = off; i < off + n; ++i) node_->touched[i] = true;
    }
    return Status::Ok();
  }
  Result<size_t> PRead(uint64_t off, void* data, size_t n) override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    if (fs_->crashed_) return DataLoss("read: power lost (injected)");
    if (off >= node_->data.size()) return size_t{0};
    size_t k = std::min<size_t>(n, node_->data.size() - off);
    std::memcpy(data, node_->data.data() + off, k);
    return k;
  }
  Status Sync() override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    HRC_RETURN_IF_ERROR(fs_->Enter(Op::kSync, true));
    node_->durable = node_->data;
    node_->dirty.clear();
    node_->touched.clear();
    return Status::Ok();
  }
  Status Allocate(uint64_t size) override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    HRC_RETURN_IF_ERROR(fs_->Enter(Op::kAllocate, true));
    if (node_->data.size() < size) node_->data.resize(size, '\0');
    return Status::Ok();
  }
  Result<uint64_t> Size() override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    return static_cast<uint64_t>(node_->data.size());
  }
  Status Truncate(uint64_t size) override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    HRC_RETURN_IF_ERROR(fs_->Enter(Op::kWrite, true));
    node_->data.resize(size, '\0');
    return Status::Ok();
  }

 private:
  MemFileSystem* fs_;
  std::shared_ptr<Node> node_;
  bool writable_;
};

class MemFileSystem::MemLock final : public FileLock {
 public:
  MemLock(MemFileSystem* fs, std::string path) : fs_(fs), path_(std::move(path)) {}
  ~MemLock() override {
    std::lock_guard<std::mutex> l(fs_->mu_);
    fs_->locks_.erase(path_);
  }

 private:
  MemFileSystem* fs_;
  std::string path_;
};

MemFileSystem::MemFileSystem() = default;
MemFileSystem::~MemFileSystem() = default;

std::string MemFileSystem::DirOf(const std::string& path) {
  size_t k = path.rfind('/');
  return k == std::string::npos ? "." : path.substr(0, k);
}

Status MemFileSystem::Enter(Op op, bool mutating) {
  if (crashed_) return DataLoss("power lost (injected)");
  if (mutating) {
    ++ops_;
    if (ops_ >= crash_at_) {
      crashed_ = true;
      return DataLoss("power lost (injected)");
    }
  }
  auto it = fail_next_.find(op);
  if (it != fail_next_.end() && it->second.second > 0) {
    --it->second.second;
    return ErrnoStatus(it->second.first, "injected");
  }
  return Status::Ok();
}

void MemFileSystem::FailNext(Op op, int err, int count) {
  std::lock_guard<std::mutex> l(mu_);
  fail_next_[op] = {err, count};
}

void MemFileSystem::CrashAfter(uint64_t ops) {
  std::lock_guard<std::mutex> l(mu_);
  crash_at_ = ops_ + ops + 1;
}

bool MemFileSystem::crashed() const {
  std::lock_guard<std::mutex> l(mu_);
  return crashed_;
}

uint64_t MemFileSystem::ops() const {
  std::lock_guard<std::mutex> l(mu_);
  return ops_;
}

Result<std::unique_ptr<File>> MemFileSystem::Open(const std::string& path, OpenMode mode) {
  std::lock_guard<std::mutex> l(mu_);
  if (mode == OpenMode::kCreate) {
    HRC_RETURN_IF_ERROR(Enter(Op::kCreate, true));
    if (!dirs_.count(DirOf(path))) return NotFound("open " + path + ": no such directory");
    auto node = std::make_shared<Node>();
    entries_[path] = node;
    pending_[DirOf(path)].push_back({DirOp::kCreate, "", path, node});
    return std::unique_ptr<File>(new MemFile(this, node, true));
  }
  if (crashed_) return DataLoss("open " + path + ": power lost (injected)");
  auto it = entries_.find(path);
  if (it == entries_.end()) return NotFound("open " + path + ": No such file or directory");
  return std::unique_ptr<File>(new MemFile(this, it->second, mode == OpenMode::kReadWrite));
}

Status MemFileSystem::Rename(const std::string& from, const std::string& to) {
  std::lock_guard<std::mutex> l(mu_);
  HRC_RETURN_IF_ERROR(Enter(Op::kRename, true));
  auto it = entries_.find(from);
  if (it == entries_.end()) return NotFound("rename " + from + ": No such file or directory");
  auto node = it->second;
  entries_.erase(it);
  entries_[to] = node;
  pending_[DirOf(to)].push_back({DirOp::kRename, from, to, node});
  return Status::Ok();
}

Status MemFileSystem::Remove(const std::string& path) {
  std::lock_guard<std::mutex> l(mu_);
  HRC_RETURN_IF_ERROR(Enter(Op::kWrite, true));
  if (entries_.erase(path) == 0) return NotFound("remove " + path + ": No such file");
  pending_[DirOf(path)].push_back({DirOp::kRemove, path, "", nullptr});
  return Status::Ok();
}

Result<std::vector<std::string>> MemFileSystem::List(const std::string& dir) {
  std::lock_guard<std::mutex> l(mu_);
  if (!dirs_.count(dir)) return NotFound("list " + dir + ": No such directory");
  std::vector<std::string> names;
  std::string prefix = dir + "/";
  for (const auto& [p, n] : entries_) {
    if (p.compare(0, prefix.size(), prefix) == 0 && p.find('/', prefix.size()) == std::string::npos) {
      names.push_back(p.substr(prefix.size()));
    }
  }
  for (const auto& d : dirs_) {
    if (d.compare(0, prefix.size(), prefix) == 0 && d.find('/', prefix.size()) == std::string::npos) {
      names.push_back(d.substr(prefix.size()));
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

Status MemFileSystem::SyncDir(const std::string& dir) {
  std::lock_guard<std::mutex> l(mu_);
  HRC_RETURN_IF_ERROR(Enter(Op::kSyncDir, true));
  for (const auto& op : pending_[dir]) {
    if (op.kind == DirOp::kCreate) durable_entries_[op.to] = op.node;
    if (op.kind == DirOp::kRename) {
      durable_entries_.erase(op.from);
      durable_entries_[op.to] = op.node;
    }
    if (op.kind == DirOp::kRemove) durable_entries_.erase(op.from);
  }
  pending_.erase(dir);
  return Status::Ok();
}

Status MemFileSystem::MkDir(const std::string& dir) {
  std::lock_guard<std::mutex> l(mu_);
  if (crashed_) return DataLoss("mkdir " + dir + ": power lost (injected)");
  dirs_.insert(dir);  // directories themselves are durable at once (simplification)
  return Status::Ok();
}

Result<std::unique_ptr<FileLock>> MemFileSystem::Lock(const std::string& path) {
  std::lock_guard<std::mutex> l(mu_);
  if (!locks_.insert(path).second) {
    return Status(Code::kAlreadyExists, path + " is locked by another store");
  }
  return std::unique_ptr<FileLock>(new MemLock(this, path));
}

void MemFileSystem::PowerLoss(uint64_t seed) {
  std::lock_guard<std::mutex> l(mu_);
  std::mt19937_64 rng(seed);
  // Directories: a random prefix of each one's pending operations survives.
  for (auto& [dir, ops] : pending_) {
    size_t keep = static_cast<size_t>(rng() % (ops.size() + 1));
    for (size_t i = 0; i < keep; ++i) {
      const auto& op = ops[i];
      if (op.kind == DirOp::kCreate) durable_entries_[op.to] = op.node;
      if (op.kind == DirOp::kRename) {
        durable_entries_.erase(op.from);
        durable_entries_[op.to] = op.node;
      }
      if (op.kind == DirOp::kRemove) durable_entries_.erase(op.from);
    }
  }
  pending_.clear();
  // Files: each unsynced sector survives, is zeroed or is garbage; the size may revert.
  std::set<Node*> seen;
  for (auto& [p, node] : durable_entries_) {
    if (!seen.insert(node.get()).second) continue;
    std::string next = node->durable;
    size_t len = (rng() % 2 == 0) ? node->durable.size() : node->data.size();
    next.resize(len, '\0');
    for (uint64_t s : node->dirty) {
      uint64_t b = s * 512;
      if (b >= len) continue;
      uint64_t e = std::min<uint64_t>(b + 512, len);
      // A lost sector loses what was written to it since the sync; bytes it held
      // that were already synced keep their value (fdatasync is not undone).
      const std::vector<bool>& touched = node->touched;  // clang 14: no lambda capture of bindings
      auto written = [&touched](uint64_t i) { return i < touched.size() && touched[i]; };
      switch (rng() % 3) {
        case 0:  // survives
          for (uint64_t i = b; i < e; ++i) next[i] = i < node->data.size() ? node->data[i] : 0;
          break;
        case 1:
          for (uint64_t i = b; i < e; ++i) {
            if (written(i)) next[i] = 0;
          }
          break;
        default:
          for (uint64_t i = b; i < e; ++i) {
            if (written(i)) next[i] = static_cast<char>(rng() & 0xFF);
          }
          break;
      }
    }
    node->data = next;
    node->durable = next;
    node->dirty.clear();
    node->touched.clear();
  }
  entries_ = durable_entries_;
  locks_.clear();
  crashed_ = false;
  crash_at_ = UINT64_MAX;
  fail_next_.clear();
}

Result<std::string> MemFileSystem::Peek(const std::string& path) const {
  std::lock_guard<std::mutex> l(mu_);
  auto it = entries_.find(path);
  if (it == entries_.end()) return NotFound(path);
  return it->second->data;
}

void MemFileSystem::Poke(const std::string& path, const std::string& contents) {
  std::lock_guard<std::mutex> l(mu_);
  auto& node = entries_[path];
  if (!node) node = std::make_shared<Node>();
  node->data = contents;
  node->durable = contents;
  node->dirty.clear();
  node->touched.clear();
  durable_entries_[path] = node;
}

}  // namespace hrc::store
