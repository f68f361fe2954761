#pragma once
// Sub-command registry of the `polydem` program. A sub-command is one apps/cmd_<name>.cpp
// that defines a static RegisterCommand: main.cpp never changes when one is added.
//
//   static polydem::cli::RegisterCommand reg{{"name", "one-line description",
//     [](CLI::App& sub) -> polydem::cli::Runner {
//       auto opt = std::make_shared<Options>();   // options outlive setup()
//       sub.add_option(...);
//       return [opt] { ...; return 0; };           // exit code
//     }}};
//
// Errors: throw polydem::InputError for bad input (exit 2) and let
// polydem::SimulationError propagate (exit 3); main.cpp prints them.
#include <cerrno>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace polydem::cli {

using Runner = std::function<int()>;

struct Command {
  std::string name;
  std::string description;
  std::function<Runner(CLI::App&)> setup;  ///< adds the options to `sub`, returns the action
};

inline std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

struct RegisterCommand {
  explicit RegisterCommand(Command c) { registry().push_back(std::move(c)); }
};

/// The command line as typed (recorded in every output).
inline std::string& command_line() {
  static std::string s;
  return s;
}

/// For an option read into an unsigned integer (a count of steps, a seed): digits only.
/// CLI11 2.1 reads "-1" as 2^64 - 1 and a number beyond 2^64 as 2^64 - 1, both silently.
inline CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
          return "'" + s + "' is not a whole number >= 0";
        errno = 0;
        (void)std::strtoull(s.c_str(), nullptr, 10);
        if (errno == ERANGE) return "'" + s + "' is too large (at most 18446744073709551615)";
        return "";
      },
      "UINT");
}

/// Exit codes.
inline constexpr int kExitOk = 0;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitSimulation = 3;
/// A run stopped by SIGINT / SIGTERM returns 128 + signal (130 / 143) after writing its
/// final checkpoint; --stop-after-steps (testing) exits like SIGKILL would (137).
inline constexpr int kExitKilled = 137;

}  // namespace polydem::cli
