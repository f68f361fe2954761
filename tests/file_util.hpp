#pragma once
// Reading a whole file, for tests that compare outputs.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace polydem::test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every regular file under `dir`, recursively: relative path -> content (to show that a
/// command left a directory as it was).
inline std::map<std::string, std::string> file_tree(const std::filesystem::path& dir) {
  std::map<std::string, std::string> t;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) t[std::filesystem::relative(e.path(), dir).string()] = slurp(e.path());
  return t;
}

/// Writes `bytes` to `p` (replacing it).
inline void spit(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

/// Data rows of a CSV text (without the '#' provenance header, which names the command).
inline std::vector<std::string> csv_rows(const std::string& csv) {
  std::vector<std::string> out;
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(line);
  return out;
}

/// A copy of the file `src` with each `from` replaced (first occurrence) by `to`, then
/// `append` added, written to `dest`; returns dest. Throws if a `from` is missing, so an
/// example that changes under a test is noticed.
inline std::string edited_copy(const std::filesystem::path& src,
                               const std::vector<std::pair<std::string, std::string>>& edits,
                               const std::string& append, const std::filesystem::path& dest) {
  std::string text = slurp(src);
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    if (at == std::string::npos) throw std::runtime_error(src.string() + " lacks " + from);
    text.replace(at, from.size(), to);
  }
  std::ofstream(dest, std::ios::binary) << text << append;
  return dest.string();
}

/// An empty directory POLYDEM_BINARY_DIR/ROOT/NAME (removed and made again): each test
/// file keeps its scratch files under its own ROOT.
inline std::filesystem::path fresh_dir(const std::string& root, const std::string& name) {
  const std::filesystem::path d = std::filesystem::path(POLYDEM_BINARY_DIR) / root / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace polydem::test
