// Crash-safe writes: the final name only ever holds a complete file.
#include "file_util.hpp"
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "polydem/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace polydem;

namespace {

using polydem::test::slurp;  // file_util.hpp

// A fresh directory per test, removed afterwards.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("polydem_atomic_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::size_t entries() const { return static_cast<std::size_t>(std::distance(fs::directory_iterator(path), {})); }
};

}  // namespace

TEST(AtomicFile, WritesAndOverwrites) {
  TempDir d;
  const std::string p = (d.path / "a.txt").string();
  write_file_atomic(p, "first");
  EXPECT_EQ(slurp(p), "first");
  write_file_atomic(p, "second, longer");
  EXPECT_EQ(slurp(p), "second, longer");
  write_file_atomic(p, "");
  EXPECT_EQ(slurp(p), "");
  EXPECT_EQ(d.entries(), 1u);  // no temporary left behind
}

TEST(AtomicFile, KeepPreviousLeavesOldContentInPrev) {
  TempDir d;
  const std::string p = (d.path / "ckpt").string();
  write_file_atomic(p, "v1", true);  // nothing to keep yet
  EXPECT_FALSE(fs::exists(p + ".prev"));
  write_file_atomic(p, "v2", true);
  EXPECT_EQ(slurp(p), "v2");
  EXPECT_EQ(slurp(p + ".prev"), "v1");
  write_file_atomic(p, "v3", true);
  EXPECT_EQ(slurp(p), "v3");
  EXPECT_EQ(slurp(p + ".prev"), "v2");
  EXPECT_EQ(d.entries(), 2u);
}

TEST(AtomicFile, MissingDirectoryThrowsWithPathAndLeavesNothing) {
  TempDir d;
  const std::string p = (d.path / "no_such_dir" / "out.vtp").string();
  try {
    write_file_atomic(p, "data");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
  EXPECT_EQ(d.entries(), 0u);
}

// A write that fails half-way (as on a full disk) must not replace the old file. The
// file-size limit makes write(2) fail with EFBIG exactly like ENOSPC would, and works
// as root, where a read-only directory would not stop us.
TEST(AtomicFile, FailedWriteKeepsOldFileAndRemovesTemporary) {
  TempDir d;
  const std::string p = (d.path / "big.csv").string();
  write_file_atomic(p, "old complete content");
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    write_file_atomic(p, std::string(100000, 'x'));
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(error.find(p), std::string::npos) << error;
  EXPECT_EQ(slurp(p), "old complete content");
  EXPECT_EQ(d.entries(), 1u);
}

TEST(AtomicWriter, NothingBeforeCommit) {
  TempDir d;
  const std::string p = (d.path / "w.txt").string();
  {
    AtomicWriter w(p);
    w.append("abc").append("def");
    EXPECT_FALSE(fs::exists(p));
  }
  EXPECT_FALSE(fs::exists(p));  // destroyed without commit
  AtomicWriter w(p);
  w.append("abc");
  w.buffer() += "def";
  w.commit();
  EXPECT_EQ(slurp(p), "abcdef");
}

TEST(AppendingFile, EarlierFileSurvivesUntilClose) {
  TempDir d;
  const std::string p = (d.path / "series.csv").string();
  write_file_atomic(p, "earlier run\n");
  AppendingFile f(p);
  f.write("row 1\n");
  f.flush();
  EXPECT_EQ(slurp(p), "earlier run\n");         // a kill now leaves the earlier file intact
  EXPECT_EQ(slurp(f.partial_path()), "row 1\n");  // and this run's rows beside it
  f.write("row 2\n");
  f.close();
  EXPECT_FALSE(f.is_open());
  EXPECT_EQ(slurp(p), "row 1\nrow 2\n");
  EXPECT_FALSE(fs::exists(p + ".partial"));
  EXPECT_THROW(f.write("late"), std::runtime_error);
}

TEST(AppendingFile, MissingDirectoryThrows) {
  EXPECT_THROW(AppendingFile("/nonexistent_polydem_dir/x.csv"), std::runtime_error);
}

// A table whose disk fills up reports it (at flush or close) and the earlier complete
// table under the final name survives.
TEST(AppendingFile, FailedWriteThrowsAndKeepsEarlierFile) {
  TempDir d;
  const std::string p = (d.path / "rows.csv").string();
  write_file_atomic(p, "earlier\n");
  rlimit old{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  std::string error;
  {
    AppendingFile f(p);
    rlimit small = old;
    small.rlim_cur = 4096;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    try {
      f.write(std::string(10000, 'r'));
      f.close();
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    ::setrlimit(RLIMIT_FSIZE, &old);
  }
  std::signal(SIGXFSZ, old_handler);
  EXPECT_NE(error.find(p + ".partial"), std::string::npos) << error;
  EXPECT_EQ(slurp(p), "earlier\n");
}

// A resumed path or biaxial run reopens measures.csv: the rows of every earlier attempt
// must survive, whether the attempt ended closed (NAME) or was killed (NAME.partial),
// and however often it is resumed (the review found `path` and `biaxial` losing them).
TEST(KeepBeforeResume, KeepsClosedAndPartialSeriesOfEveryResume) {
  TempDir d;
  const std::string dir = d.path.string();
  auto put = [&](const std::string& name, const std::string& text) { std::ofstream(d.path / name) << text; };
  put("m.csv.partial", "killed 1");  // first run killed
  keep_before_resume(dir, "m.csv");
  put("m.csv.partial", "killed 2");  // first resume killed too
  keep_before_resume(dir, "m.csv");
  put("m.csv", "interrupted 3");  // second resume ended by SIGTERM (closed series)
  keep_before_resume(dir, "m.csv");
  keep_before_resume(dir, "m.csv");  // nothing to keep: nothing changes
  EXPECT_EQ(slurp(d.path / "m.csv.partial.before-resume"), "killed 1");
  EXPECT_EQ(slurp(d.path / "m.csv.partial.before-resume.2"), "killed 2");
  EXPECT_EQ(slurp(d.path / "m.csv.before-resume"), "interrupted 3");
  EXPECT_FALSE(fs::exists(d.path / "m.csv"));
  EXPECT_FALSE(fs::exists(d.path / "m.csv.partial"));
  EXPECT_EQ(d.entries(), 3u);
}
