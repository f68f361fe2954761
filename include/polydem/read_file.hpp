#pragma once
// Whole-file input, the counterpart of atomic_file.hpp: every reader of a user's file
// (scene, experiment, sample, checkpoint) gets the same errors, which name the file.
#include <optional>
#include <string>

namespace polydem {

/// The whole content of `path` (bytes as they are). Throws InputError(path, 0, "file",
/// ...) when the file cannot be opened ("cannot open <what>: <strerror>"), is a
/// directory ("cannot read <what>: it is a directory") or fails while being read ("read
/// error in <what>: <strerror>").
std::string read_file(const std::string& path, const std::string& what = "file");

/// The whole content of `path`, or nothing when it cannot be opened or read.
std::optional<std::string> try_read_file(const std::string& path);

}  // namespace polydem
