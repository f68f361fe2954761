// Tests of the sample file format "polydem-sample 1" (src/sample_io.cpp).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "polydem/sample_io.hpp"

namespace {

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(POLYDEM_BINARY_DIR) / "test_tmp";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kHeader =
    "polydem-sample 1\n"
    "width 2\n"
    "height 1\n"
    "nx 2\n"
    "ny 1\n"
    "seed 7\n"
    "subcell 1\n"
    "shrink 1\n";
const std::string kSquare0 = "4 0 0 1 0 1 1 0 1\n";
const std::string kSquare1 = "4 1 0 2 0 2 1 1 1\n";
const std::string kGood = kHeader + "grains 2\n" + kSquare0 + kSquare1;

// Reads `text` and expects InputError at `line` with `key`.
void expect_error(const std::string& name, const std::string& text, int line, const std::string& key,
                  const std::string& reason_part = "") {
  const std::string path = temp_path(name + ".sample");
  write_text(path, text);
  try {
    polydem::read_sample(path);
    ADD_FAILURE() << name << ": no InputError";
  } catch (const polydem::InputError& e) {
    EXPECT_EQ(e.file(), path) << name;
    EXPECT_EQ(e.line(), line) << name << ": " << e.what();
    EXPECT_EQ(e.key(), key) << name << ": " << e.what();
    EXPECT_NE(e.reason().find(reason_part), std::string::npos) << name << ": " << e.what();
    EXPECT_EQ(std::string(e.what()), path + ":" + std::to_string(line) + ": " + key + ": " + e.reason()) << name;
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  return s.replace(p, from.size(), to);
}

}  // namespace

TEST(SampleIO, RoundTripIsBitIdentical) {
  polydem::VoronoiOptions o;
  o.seed = 123;
  o.shrink = 0.95;
  o.subcell = 0.7;
  const polydem::Sample s = polydem::generate_voronoi(o);
  const std::string path = temp_path("roundtrip.sample");
  polydem::write_sample(s, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const polydem::Sample r = polydem::read_sample(path);
  EXPECT_EQ(std::memcmp(&r.width, &s.width, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&r.height, &s.height, sizeof(double)), 0);
  EXPECT_EQ(r.options.nx, o.nx);
  EXPECT_EQ(r.options.ny, o.ny);
  EXPECT_EQ(r.options.seed, o.seed);
  EXPECT_EQ(r.options.subcell, o.subcell);
  EXPECT_EQ(r.options.shrink, o.shrink);
  ASSERT_EQ(r.grains.size(), s.grains.size());
  for (std::size_t g = 0; g < s.grains.size(); ++g) {
    ASSERT_EQ(r.grains[g].size(), s.grains[g].size());
    EXPECT_EQ(std::memcmp(r.grains[g].data(), s.grains[g].data(), s.grains[g].size() * sizeof(polydem::Vec2)), 0)
        << g;
  }
  // Writing what was read reproduces the file byte for byte.
  const std::string path2 = temp_path("roundtrip2.sample");
  polydem::write_sample(r, path2);
  EXPECT_EQ(read_text(path), read_text(path2));
  EXPECT_EQ(read_text(path).rfind("polydem-sample 1\nwidth 0.02\n", 0), 0u);
}

TEST(SampleIO, OverwriteReplacesFile) {
  const std::string path = temp_path("overwrite.sample");
  polydem::VoronoiOptions o;
  o.nx = o.ny = 3;
  polydem::write_sample(polydem::generate_voronoi(o), path);
  o.nx = 4;
  polydem::write_sample(polydem::generate_voronoi(o), path);
  EXPECT_EQ(polydem::read_sample(path).grains.size(), 12u);
}

// A write that cannot complete (here: the name is a directory) throws and leaves no
// temporary file beside it (the writer once left NAME.tmp behind).
TEST(SampleIO, FailedWriteLeavesNoTemporaryFile) {
  const std::filesystem::path dir = std::filesystem::path(temp_path("failed_write"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "taken.sample");
  polydem::VoronoiOptions o;
  o.nx = o.ny = 3;
  EXPECT_THROW(polydem::write_sample(polydem::generate_voronoi(o), (dir / "taken.sample").string()),
               std::runtime_error);
  std::size_t entries = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++entries;
    EXPECT_EQ(e.path().filename(), "taken.sample");
  }
  EXPECT_EQ(entries, 1u);
  EXPECT_TRUE(std::filesystem::is_directory(dir / "taken.sample"));
}

TEST(SampleIO, GoodHandWrittenFileAndTrailingBlankLines) {
  const std::string path = temp_path("good.sample");
  write_text(path, kGood + "\n\n");
  const polydem::Sample s = polydem::read_sample(path);
  EXPECT_EQ(s.width, 2.0);
  ASSERT_EQ(s.grains.size(), 2u);
  EXPECT_EQ(s.grains[1][2], polydem::Vec2(2.0, 1.0));
  write_text(path, replace(kGood, "\n", "\r\n"));  // CRLF on the first line is tolerated
  EXPECT_EQ(polydem::read_sample(path).grains.size(), 2u);
}

TEST(SampleIO, MissingFile) {
  const std::string path = temp_path("does_not_exist.sample");
  std::filesystem::remove(path);
  try {
    polydem::read_sample(path);
    FAIL();
  } catch (const polydem::InputError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.key(), "file");
  }
}

TEST(SampleIO, MalformedFilesRaiseInputErrorWithLineAndKey) {
  // Header and version.
  expect_error("empty", "", 1, "header");
  expect_error("bad_magic", replace(kGood, "polydem-sample", "polydem-sampel"), 1, "header");
  expect_error("bad_version", replace(kGood, "polydem-sample 1", "polydem-sample 2"), 1, "version", "version");
  expect_error("no_version", replace(kGood, "polydem-sample 1", "polydem-sample"), 1, "version");
  // Keys.
  expect_error("missing_key", replace(kGood, "height 1\n", ""), 3, "height");
  expect_error("wrong_key", replace(kGood, "seed 7", "sed 7"), 6, "seed");
  expect_error("missing_value", replace(kGood, "nx 2", "nx"), 4, "nx");
  expect_error("key_trailing", replace(kGood, "ny 1", "ny 1 x"), 5, "ny");
  expect_error("truncated_header", kHeader, 9, "grains");
  // Malformed numbers, NaN, inf, bad values.
  expect_error("bad_width", replace(kGood, "width 2", "width 2.0.1"), 2, "width");
  expect_error("nan_height", replace(kGood, "height 1", "height nan"), 3, "height");
  expect_error("inf_width", replace(kGood, "width 2", "width inf"), 2, "width");
  expect_error("neg_width", replace(kGood, "width 2", "width -2"), 2, "width");
  expect_error("bad_nx", replace(kGood, "nx 2", "nx 2.5"), 4, "nx");
  expect_error("zero_ny", replace(kGood, "ny 1", "ny 0"), 5, "ny");
  expect_error("bad_seed", replace(kGood, "seed 7", "seed -7"), 6, "seed");
  expect_error("bad_subcell", replace(kGood, "subcell 1", "subcell 0"), 7, "subcell");
  expect_error("bad_shrink", replace(kGood, "shrink 1", "shrink 1.5"), 8, "shrink");
  expect_error("bad_count", replace(kGood, "grains 2", "grains two"), 9, "grains");
  expect_error("bad_coord", replace(kGood, "4 1 0 2 0", "4 1 0 2x 0"), 11, "grain 1", "malformed");
  expect_error("nan_coord", replace(kGood, "4 1 0 2 0", "4 1 0 nan 0"), 11, "grain 1", "NaN");
  expect_error("inf_coord", replace(kGood, "4 0 0 1 0", "4 0 0 -inf 0"), 10, "grain 0", "infinite");
  expect_error("bad_vertex_count_token", replace(kGood, "4 1 0 2 0", "four 1 0 2 0"), 11, "grain 1");
  // Vertex counts.
  expect_error("too_few_numbers", replace(kGood, kSquare1, "4 1 0 2 0 2 1 1\n"), 11, "grain 1", "wrong vertex count");
  expect_error("too_many_numbers", replace(kGood, kSquare1, "3 1 0 2 0 2 1 1 1\n"), 11, "grain 1", "wrong vertex count");
  expect_error("two_vertices", replace(kGood, kSquare1, "2 1 0 2 0\n"), 11, "grain 1", "fewer than 3");
  expect_error("empty_grain_line", replace(kGood, kSquare1, "\n"), 11, "grain 1");
  // Polygon validity.
  expect_error("clockwise", replace(kGood, kSquare1, "4 1 0 1 1 2 1 2 0\n"), 11, "grain 1", "clockwise");
  expect_error("non_convex", replace(kGood, kSquare0, "5 0 0 1 0 0.5 0.5 1 1 0 1\n"), 10, "grain 0", "non-convex");
  expect_error("collinear", replace(kGood, kSquare0, "5 0 0 0.5 0 1 0 1 1 0 1\n"), 10, "grain 0", "collinear");
  expect_error("repeated_vertex", replace(kGood, kSquare0, "5 0 0 1 0 1 0 1 1 0 1\n"), 10, "grain 0", "coincide");
  expect_error("zero_area", replace(kGood, kSquare0, "3 0 0 1 0 2 0\n"), 10, "grain 0", "zero area");
  expect_error("all_same", replace(kGood, kSquare0, "3 1 1 1 1 1 1\n"), 10, "grain 0");
  expect_error("pentagram", replace(kGood, kSquare0,
                                    "5 1 0.5 0.0954915 0.793893 0.654508 0.0244717 0.654508 0.975528 0.0954915 0.206107\n"),
               10, "grain 0", "self-intersecting");
  // Grain counts and trailing garbage.
  expect_error("fewer_grains", replace(kGood, "grains 2", "grains 3"), 12, "grains");
  expect_error("more_grains", replace(kGood, "grains 2", "grains 1"), 11, "grains");
  expect_error("zero_grains", replace(kGood, "grains 2", "grains 0"), 9, "grains");
  expect_error("trailing_garbage", kGood + "hello\n", 12, "trailing");
  expect_error("trailing_after_blank", kGood + "\n\nend\n", 14, "trailing");
}
