#include "polydem/read_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "polydem/input_error.hpp"

namespace polydem {
namespace {

// 0 when read, else the errno of the failure (EIO for a read error without one).
int read_all(const std::string& path, std::string& out) {
  // A directory opens as a stream that reads nothing: that would pass for an empty file.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return EISDIR;
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) return errno != 0 ? errno : ENOENT;
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return EIO;
  out = std::move(ss).str();
  return 0;
}

}  // namespace

std::string read_file(const std::string& path, const std::string& what) {
  std::string text;
  const int err = read_all(path, text);
  if (err == EIO) throw InputError(path, 0, "file", "read error");
  if (err == EISDIR) throw InputError(path, 0, "file", "is a directory, not a " + what);
  if (err != 0) throw InputError(path, 0, "file", "cannot open " + what + ": " + std::strerror(err));
  return text;
}

std::optional<std::string> try_read_file(const std::string& path) {
  std::string text;
  if (read_all(path, text) != 0) return std::nullopt;
  return text;
}

}  // namespace polydem
