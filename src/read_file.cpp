#include "polydem/read_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "polydem/input_error.hpp"

namespace polydem {
namespace {

// What went wrong, with its errno (EIO for a failed read that set none).
struct Failure {
  enum { kNone, kDirectory, kOpen, kRead } what = kNone;
  int err = 0;
};

// Reads with read(), not `ss << in.rdbuf()`: that swallows a failed read (it sets
// failbit on the output stream only) and would pass a truncated or empty content off as
// the file.
Failure read_all(const std::string& path, std::string& out) {
  // A directory opens as a stream that reads nothing: that would pass for an empty file.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return {Failure::kDirectory, EISDIR};
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return {Failure::kOpen, errno != 0 ? errno : ENOENT};
  std::string text;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) text.append(buf, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) return {Failure::kRead, errno != 0 ? errno : EIO};
  out = std::move(text);
  return {};
}

}  // namespace

std::string read_file(const std::string& path, const std::string& what) {
  std::string text;
  const Failure f = read_all(path, text);
  switch (f.what) {
    case Failure::kNone: return text;
    case Failure::kDirectory: throw InputError(path, 0, "file", "cannot read " + what + ": it is a directory");
    case Failure::kOpen: throw InputError(path, 0, "file", "cannot open " + what + ": " + std::strerror(f.err));
    case Failure::kRead: break;
  }
  throw InputError(path, 0, "file", "read error in " + what + ": " + std::strerror(f.err));
}

std::optional<std::string> try_read_file(const std::string& path) {
  std::string text;
  if (read_all(path, text).what != Failure::kNone) return std::nullopt;
  return text;
}

}  // namespace polydem
