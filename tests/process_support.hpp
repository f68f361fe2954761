#pragma once
// Starting the built `polydem` as a child process, for the tests that signal or kill it
// (test_kill_resume.cpp, test_stop_resume.cpp).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace polydem::test {

/// Runs `cmd` through the shell; its exit code (-1 when it did not exit normally).
inline int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/// Starts `polydem ARGS...` with stdout and stderr to `log`; returns its pid, or -1 (and
/// a test failure) when it cannot be started. With `own_group` it leads a new process
/// group (pgid = pid), as a shell's job does, so that kill(-pid, sig) reaches the group.
inline pid_t spawn_polydem(const std::vector<std::string>& args, const std::filesystem::path& log,
                           bool own_group = false) {
  const std::string exe = std::string(POLYDEM_BINARY_DIR) + "/polydem";
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // Default stop signals and an empty mask, whatever the test runner inherited (a
  // runner started with SIGINT ignored would pass that on, and the tests that signal the
  // child would test nothing).
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults, none;
  sigemptyset(&defaults);
  sigemptyset(&none);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setsigmask(&attr, &none);
  short flags = POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK;
  if (own_group) {
    flags |= POSIX_SPAWN_SETPGROUP;
    posix_spawnattr_setpgroup(&attr, 0);
  }
  posix_spawnattr_setflags(&attr, flags);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << exe;
    return -1;
  }
  return pid;
}

}  // namespace polydem::test
