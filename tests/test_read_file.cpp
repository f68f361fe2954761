// read_file / try_read_file (src/read_file.cpp): the bytes as they are, and errors that
// name the file, for every reader of a user's file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "polydem/input_error.hpp"
#include "polydem/read_file.hpp"

namespace fs = std::filesystem;

namespace polydem {
namespace {

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("polydem_read_file_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TEST(ReadFile, ReturnsTheBytesAsTheyAre) {
  const fs::path p = scratch() / "bytes.bin";
  const std::string bytes("a\0b\r\n\xff end", 10);
  std::ofstream(p, std::ios::binary) << bytes;
  EXPECT_EQ(read_file(p.string()), bytes);
  EXPECT_EQ(try_read_file(p.string()).value_or(""), bytes);
  std::ofstream(p, std::ios::binary | std::ios::trunc).close();
  EXPECT_EQ(read_file(p.string()), "");  // empty is not an error
  fs::remove_all(scratch());
}

TEST(ReadFile, ErrorsNameTheFileAndTheProblem) {
  const fs::path missing = scratch() / "missing.toml";
  try {
    read_file(missing.string(), "scene file");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), missing.string());
    EXPECT_EQ(e.key(), "file");
    EXPECT_EQ(e.reason(), "cannot open scene file: No such file or directory");
  }
  EXPECT_FALSE(try_read_file(missing.string()).has_value());
  // A directory opens as a stream that reads nothing: not an empty file.
  try {
    read_file(scratch().string(), "checkpoint");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.reason(), "cannot read checkpoint: it is a directory");
  }
  EXPECT_FALSE(try_read_file(scratch().string()).has_value());
  // A file that opens but fails while being read (/proc/self/mem: reading offset 0
  // fails) is an error, not an empty file.
  if (fs::exists("/proc/self/mem")) {
    try {
      read_file("/proc/self/mem", "sample file");
      FAIL() << "no error";
    } catch (const InputError& e) {
      EXPECT_EQ(e.reason().rfind("read error in sample file: ", 0), 0u) << e.reason();
    }
    EXPECT_FALSE(try_read_file("/proc/self/mem").has_value());
  }
  fs::remove_all(scratch());
}

}  // namespace
}  // namespace polydem
