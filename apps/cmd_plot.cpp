// `polydem plot DIR`: regenerates every figure from results already on disk, with the
// plotting script python/polydem_plot.py (Debian's matplotlib, /usr/bin/python3).
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.hpp"
#include "polydem/input_error.hpp"

#ifndef POLYDEM_PYTHON_DIR
#define POLYDEM_PYTHON_DIR ""
#endif

namespace {

namespace fs = std::filesystem;

std::string find_script() {
  // Installed next to the program (share/polydem) or in the source tree.
  if (const char* env = std::getenv("POLYDEM_PLOT_SCRIPT")) return env;
  for (const std::string& d : {std::string(POLYDEM_PYTHON_DIR), std::string(POLYDEM_INSTALL_PYTHON_DIR)}) {
    const fs::path p = fs::path(d) / "polydem_plot.py";
    if (!d.empty() && fs::exists(p)) return p.string();
  }
  return "";
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

polydem::cli::RegisterCommand reg{{"plot", "Regenerate every figure from results on disk (matplotlib)", [](CLI::App& sub) {
  auto dir = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  sub.add_option("dir", *dir, "Result directory (searched recursively)")->required();
  sub.add_flag("-q,--quiet", *quiet, "Do not list the figures written");
  return polydem::cli::Runner([dir, quiet] {
    if (!fs::is_directory(*dir)) throw polydem::InputError(*dir, 0, "dir", "not a directory");
    const std::string script = find_script();
    if (script.empty())
      throw polydem::InputError("polydem_plot.py", 0, "plot", "plotting script not found (set POLYDEM_PLOT_SCRIPT)");
    const int rc = std::system(("/usr/bin/python3 " + quote(script) + " " + quote(*dir) + (*quiet ? " > /dev/null" : "")).c_str());
    return rc == 0 ? polydem::cli::kExitOk : 1;
  });
}}};

}  // namespace
