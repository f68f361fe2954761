// The `polydem` program: a thin dispatcher over the sub-commands in apps/cmd_*.cpp
// (commands.hpp). Exit codes: 0 ok, 1 unexpected failure (I/O, ...), 2 bad input
// (scene/sample file, command line, output directory), 3 simulation error,
// 128 + n stopped by signal n (130 SIGINT, 143 SIGTERM; `paper` also 129 SIGHUP, 131
// SIGQUIT) after keeping its finished work (docs/checkpoint.md), 137 killed (testing).
#include <algorithm>
#include <iostream>
#include <map>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "polydem/heap_policy.hpp"
#include "polydem/input_error.hpp"
#include "polydem/run_info.hpp"
#include "polydem/simulation_error.hpp"

int main(int argc, char** argv) {
  using namespace polydem;
  use_returning_heap();
  for (int i = 0; i < argc; ++i) cli::command_line() += (i ? " " : "") + std::string(argv[i]);

  CLI::App app{"polydem: 2D discrete-element simulation of convex polygonal grains\n"
               "(Alonso-Marroquin, Herrmann & Luding, elasto-plastic response of a polygonal packing)",
               "polydem"};
  app.set_version_flag("--version", version_string());
  app.require_subcommand(1);

  auto& commands = cli::registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, cli::Runner> runners;
  for (const cli::Command& c : commands) {
    CLI::App* sub = app.add_subcommand(c.name, c.description);
    runners[sub] = c.setup(*sub);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "polydem: error: (command line): " << e.what() << "\n"
              << "Run 'polydem --help' or 'polydem SUBCOMMAND --help' for the options.\n";
    return cli::kExitBadInput;
  }

  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) return run();
  } catch (const InputError& e) {
    std::cerr << "polydem: error: " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const SimulationError& e) {
    std::cerr << "polydem: simulation error: " << e.what() << " (grains";
    for (auto g : e.grains()) std::cerr << " " << g;
    std::cerr << "; t = " << e.time() << " s, step " << e.step() << ")\n";
    return cli::kExitSimulation;
  } catch (const std::exception& e) {
    std::cerr << "polydem: failure: " << e.what() << "\n";
    return 1;
  }
  return cli::kExitBadInput;
}
