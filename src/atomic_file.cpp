#include "polydem/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace polydem {

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(what + " '" + path + "': " + std::strerror(err));
}

std::string directory_of(const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// Writes everything or reports errno: write(2) may write less than asked (signals,
// a disk filling up mid-way), and only a short write followed by an error tells ENOSPC.
int write_all(int fd, std::string_view s) {
  const char* p = s.data();
  std::size_t left = s.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

// Without a directory fsync, a rename can be lost at a power cut even though the data
// blocks were synced.
void sync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail("cannot open directory", dir, errno);
  if (::fsync(fd) != 0 && errno != EINVAL) {  // EINVAL: file system without directory sync
    const int e = errno;
    ::close(fd);
    fail("cannot fsync directory", dir, e);
  }
  ::close(fd);
}

}  // namespace

void write_file_atomic(const std::string& path, std::string_view content, bool keep_previous) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create temporary file for", path, errno);
  auto abandon = [&](const std::string& what, int err) {
    ::unlink(tmp.c_str());
    fail(what, path, err);
  };
  if (const int e = write_all(fd, content); e != 0) {
    ::close(fd);
    abandon("cannot write", e);
  }
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    abandon("cannot fsync", e);
  }
  // close can report a deferred write error (NFS, some quotas): it must be checked.
  if (::close(fd) != 0) abandon("cannot close", errno);

  if (keep_previous) {
    struct stat st{};
    if (::stat(path.c_str(), &st) == 0) {
      // A hard link keeps the old file under `path` while it also appears as `.prev`;
      // renaming `path` away instead would leave a moment with no file under `path`.
      const std::string prev = path + ".prev";
      const std::string prev_tmp = prev + ".tmp." + std::to_string(::getpid());
      ::unlink(prev_tmp.c_str());
      if (::link(path.c_str(), prev_tmp.c_str()) != 0) abandon("cannot link previous version of", errno);
      if (::rename(prev_tmp.c_str(), prev.c_str()) != 0) {
        const int e = errno;
        ::unlink(prev_tmp.c_str());
        abandon("cannot keep previous version of", e);
      }
    } else if (errno != ENOENT) {
      abandon("cannot stat", errno);
    }
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) abandon("cannot rename temporary file onto", errno);
  sync_directory(directory_of(path));
}

AppendingFile::AppendingFile(std::string path) : path_(std::move(path)) {
  const std::string part = partial_path();
  fd_ = ::open(part.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail("cannot create", part, errno);
}

AppendingFile::~AppendingFile() {
  if (fd_ < 0) return;
  try {
    close();
  } catch (...) {
    // A destructor must not throw; the rows stay in path.partial for inspection.
  }
}

void AppendingFile::write(std::string_view s) {
  if (fd_ < 0) throw std::runtime_error("write to closed file '" + path_ + "'");
  buffer_ += s;
  // Keep memory bounded for long series without a system call per row.
  if (buffer_.size() >= (1u << 20)) flush();
}

void AppendingFile::flush() {
  if (fd_ < 0) return;
  if (const int e = write_all(fd_, buffer_); e != 0) fail("cannot write", partial_path(), e);
  buffer_.clear();
}

void AppendingFile::close() {
  if (fd_ < 0) return;
  const std::string part = partial_path();
  const int fd = fd_;
  fd_ = -1;  // whatever happens below, the descriptor is released exactly once
  int e = write_all(fd, buffer_);
  buffer_.clear();
  if (e == 0 && ::fsync(fd) != 0) e = errno;
  if (::close(fd) != 0 && e == 0) e = errno;
  if (e != 0) fail("cannot write", part, e);
  if (::rename(part.c_str(), path_.c_str()) != 0) fail("cannot rename '" + part + "' onto", path_, errno);
  sync_directory(directory_of(path_));
}

void AtomicWriter::commit() {
  write_file_atomic(path_, buffer_, keep_previous_);
  buffer_.clear();
}

void keep_before_resume(const std::string& dir, const std::string& name) {
  namespace fs = std::filesystem;
  for (const std::string suffix : {"", ".partial"}) {
    const fs::path p = fs::path(dir) / (name + suffix);
    std::error_code ec;
    if (!fs::exists(p, ec)) continue;
    fs::path kept(p.string() + ".before-resume");
    for (int n = 2; fs::exists(kept, ec); ++n) kept = fs::path(p.string() + ".before-resume." + std::to_string(n));
    fs::rename(p, kept, ec);
  }
}

}  // namespace polydem
