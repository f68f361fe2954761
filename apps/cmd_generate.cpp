// `polydem generate --nx --ny --width --height --seed --subcell --shrink -o sample.txt`:
// writes a Voronoi sample file (docs/samples.md) that a scene can load with
// [sample] file = "...".
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "commands.hpp"
#include "polydem/input_error.hpp"
#include "polydem/sample_io.hpp"
#include "polydem/voronoi.hpp"

namespace {

struct Options {
  polydem::VoronoiOptions v;
  std::string output;
  bool force = false;
};

polydem::cli::RegisterCommand reg{{"generate", "Generate a Voronoi sample file (paper Sec. 2)", [](CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("--nx", o->v.nx, "Lattice cells in x")->capture_default_str();
  sub.add_option("--ny", o->v.ny, "Lattice cells in y")->capture_default_str();
  sub.add_option("--width", o->v.width, "Sample width [m]")->capture_default_str();
  sub.add_option("--height", o->v.height, "Sample height [m]")->capture_default_str();
  sub.add_option("--seed", o->v.seed, "Random seed")->check(polydem::cli::unsigned_integer())->capture_default_str();
  sub.add_option("--subcell", o->v.subcell, "Relative size of the sub-cell holding each point, (0, 1]")
      ->capture_default_str();
  sub.add_option("--shrink", o->v.shrink, "Scale each grain about its centroid, (0, 1]")->capture_default_str();
  sub.add_option("-o,--output", o->output, "Sample file to write")->required();
  sub.add_flag("-f,--force", o->force, "Overwrite an existing sample file");
  return polydem::cli::Runner([o] {
    try {
      polydem::validate(o->v);
    } catch (const std::invalid_argument& e) {
      throw polydem::InputError("(command line)", 0, "generate", e.what());
    }
    if (!o->force && std::filesystem::exists(o->output))
      throw polydem::InputError(o->output, 0, "output", "exists; pass --force to overwrite it");
    const polydem::Sample s = polydem::generate_voronoi(o->v);
    polydem::write_sample(s, o->output);
    std::cout << "wrote " << s.grains.size() << " grains (" << o->v.nx << " x " << o->v.ny << ", "
              << o->v.width << " m x " << o->v.height << " m, seed " << o->v.seed << ") to " << o->output << "\n";
    return polydem::cli::kExitOk;
  });
}}};

}  // namespace
