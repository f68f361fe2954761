#pragma once
// Crash-safe file output (practices.md, "Reliability habits"): a reader, a crash or a
// full disk never sees a half-written file under the final name. The content goes to
// `path.tmp.<pid>`, is fsynced, renamed over `path` (rename(2) is atomic within one
// file system), and the directory is fsynced so that the rename itself survives a
// power cut. On any failure the temporary file is removed, `path` keeps its previous
// complete content, and std::runtime_error names the path and strerror(errno).
#include <string>
#include <string_view>

namespace polydem {

/// Replaces `path` atomically by `content`. With keep_previous, the old content (when
/// there is one) is kept as `path.prev`: a hard link to the old file is made under a
/// temporary name and renamed to `path.prev` before the new file is renamed over
/// `path`, so at every moment `path` holds either the old or the new complete file.
void write_file_atomic(const std::string& path, std::string_view content, bool keep_previous = false);

/// Buffers a large output in memory, then commits it with write_file_atomic. Nothing
/// touches the disk before commit(); a writer destroyed without commit() (e.g. by an
/// exception while the content was being built) leaves the old file untouched.
class AtomicWriter {
 public:
  explicit AtomicWriter(std::string path, bool keep_previous = false)
      : path_(std::move(path)), keep_previous_(keep_previous) {}
  AtomicWriter& append(std::string_view s) {
    buffer_ += s;
    return *this;
  }
  std::string& buffer() { return buffer_; }
  const std::string& path() const { return path_; }
  /// Writes the buffer; throws std::runtime_error like write_file_atomic. Clears the buffer.
  void commit();

 private:
  std::string path_;
  bool keep_previous_;
  std::string buffer_;
};

}  // namespace polydem

namespace polydem {

/// A file written incrementally (a time series, a contact table) that never damages an
/// earlier complete file of the same name: rows go to `path.partial`, and close()
/// fsyncs it and renames it onto `path`. A run that is killed leaves the earlier `path`
/// untouched and its own rows, up to the last flush, in `path.partial`.
/// Every write error (ENOSPC included) throws std::runtime_error naming the file.
class AppendingFile {
 public:
  explicit AppendingFile(std::string path);
  ~AppendingFile();  ///< closes (commits) if still open; errors are swallowed here, so call close()
  AppendingFile(const AppendingFile&) = delete;
  AppendingFile& operator=(const AppendingFile&) = delete;

  void write(std::string_view s);
  /// Pushes buffered rows to the operating system (not to the disk), so that a killed
  /// run leaves them in `path.partial`.
  void flush();
  /// fsync, close, rename `path.partial` onto `path`, fsync the directory.
  void close();
  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }
  std::string partial_path() const { return path_ + ".partial"; }

 private:
  std::string path_;
  int fd_ = -1;
  std::string buffer_;
};

/// Before a resumed run reopens its time series: DIR/NAME (a closed series) and
/// DIR/NAME.partial (one cut off by a kill, see AppendingFile) are renamed to
/// NAME.before-resume, and after later resumes NAME.before-resume.2, .3, ..., so that no
/// resume overwrites the rows kept by an earlier one (tests/test_kill_resume.cpp).
void keep_before_resume(const std::string& dir, const std::string& name);

}  // namespace polydem
