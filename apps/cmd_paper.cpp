// `polydem paper -o DIR [--quick] [-j N] [--force] [-q]`: runs the paper's experiments
// end to end (docs/paper.md) by invoking this program as a child process for each step
// (probe -> DIR/central, biaxial -> DIR/biaxial, sweep -> DIR/sweep, reload -> DIR/reload,
// plot DIR), then writes DIR/report.md: every parameter and our value beside each
// quantitative statement of the paper (Alonso-Marroquin, Herrmann & Luding).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "polydem/atomic_file.hpp"
#include "polydem/input_error.hpp"
#include "polydem/read_file.hpp"
#include "polydem/run_info.hpp"
#include "polydem/version.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Identical to examples/experiments/paper.toml (embedded so that an installed program
// does not need the source tree; keep the two identical by hand).
constexpr const char* kPaperToml = R"TOML(description = "The paper's default sample and parameters: 20 x 20 Voronoi grains (1 mm cells), k_n = 160 MPa, t_r/t_s = 0.1, t_0/t_s = 1250, mu = 0.25, k_t/k_n = gamma_t/gamma_n = 0.33, theta_th = pi/4 (docs/experiments.md)."

[simulation]
dt_factor = 0.03        # dt = 0.03 t_s (docs/physics.md, "Time step")
seed = 1

[[material]]
name = "grain"
density = 2600.0        # [kg/m^3]
kn = 160e6              # [Pa]
kt_over_kn = 0.33
mu = 0.25
tr_over_ts = 0.1
gammat_over_gamman = 0.33

[sample]
nx = 20
ny = 20
width = 0.02            # [m]
height = 0.02
seed = 1
shrink = 0.99           # opens thin initial voids (docs/samples.md, docs/experiments.md)

[membrane]
theta_th_deg = 45.0

[loading]
t0_over_ts = 1250.0

[preparation]
p0_over_kn = 1e-3       # p0 = 160 kPa

[biaxial]
mode = "constant_p"
dq_over_p = 0.05
max_q_over_p = 0.95

[probes]
directions = 24
amplitude_over_p = 1e-4
q_over_p = 0.25
)TOML";

struct Options {
  std::string output;
  bool quick = false;
  int jobs = 0;
  bool force = false;
  bool quiet = false;
  bool report_only = false;
  bool resume = false;
  std::string experiment;  // testing: this file instead of the paper's settings
};

void replace_once(std::string& s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  if (pos == std::string::npos || s.find(from, pos + 1) != std::string::npos)
    throw polydem::InputError("paper.toml (embedded)", 0, "paper", "cannot derive the quick settings: '" + from + "'");
  s.replace(pos, from.size(), to);
}

/// The experiment file: the paper's defaults, with the quick reductions when asked.
/// The [sweep] and [reload] tables are written out explicitly (their defaults are the
/// paper's full settings, docs/experiments.md).
std::string experiment_text(bool quick) {
  std::string s = kPaperToml;
  if (!quick) {
    s += "\n[sweep]\np_over_p0 = [1.0]\nq_over_p = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]\nsamples = 5\n";
    s += "\n[reload]\ndirections = 12\n";
    return s;
  }
  replace_once(s, "t0_over_ts = 1250.0", "t0_over_ts = 250.0  # --quick (paper: 1250)");
  replace_once(s, "directions = 24", "directions = 12  # --quick (paper: 24)");
  replace_once(s, "dq_over_p = 0.05", "dq_over_p = 0.1  # --quick (paper: 0.05)");
  s += "\n# --quick (paper: q_over_p = [0.0, 0.1, ..., 0.6], samples = 5)\n";
  s += "[sweep]\np_over_p0 = [1.0]\nq_over_p = [0.0, 0.2, 0.4]\nsamples = 2\n";
  s += "\n# --quick (paper: 12 directions + 45 degrees)\n[reload]\ndirections = 6\n";
  return s;
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string self_exe() {
  std::error_code ec;
  fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec || p.empty()) throw polydem::InputError("/proc/self/exe", 0, "paper", "cannot find the running program");
  return p.string();
}

bool registered(const std::string& name) {
  const auto& r = polydem::cli::registry();
  return std::any_of(r.begin(), r.end(), [&](const auto& c) { return c.name == name; });
}

struct Step {
  std::string name;     // output sub-directory (or "plot")
  std::string command;  // sub-command
  std::string cmdline;  // as run
  double seconds = 0.0;
  int rc = 0;
  bool skipped = false;
  bool done = false;  // ran to the end with exit 0 (in this run or, with --resume, an earlier one)
  std::string note;
};

// The running step and the stop signal received, for the forwarding handlers. Each step
// runs in its own process group, so a Ctrl-C or a signal to paper's group reaches paper
// only, and paper forwards exactly one copy to the step's group: a step's handlers are
// one-shot (run_control.cpp), and a second copy would kill it before its clean stop. A
// signal sent to paper alone (kill PID) reaches the step the same way, instead of leaving
// it running, orphaned, beside a later --resume. Job control is passed on as a shell
// does: Ctrl-Z stops the step with paper, and fg / bg continue both.
volatile std::sig_atomic_t g_child = 0;
volatile std::sig_atomic_t g_signal = 0;

void signal_step(int sig) {
  if (g_child > 0) kill(-static_cast<pid_t>(g_child), sig);  // the step leads its group
}

extern "C" void forward_stop(int sig) {
  const int saved = errno;
  g_signal = sig;
  // The steps stop cleanly on SIGINT and SIGTERM; hangup and quit are passed on as SIGTERM.
  signal_step(sig == SIGINT ? SIGINT : SIGTERM);
  signal_step(SIGCONT);  // a stopped step must run to see it
  errno = saved;
}

extern "C" void forward_suspend(int) {  // SIGTSTP: stop the step, then paper itself
  const int saved = errno;
  signal_step(SIGSTOP);
  std::signal(SIGTSTP, SIG_DFL);
  raise(SIGTSTP);  // pending until this handler returns; then paper stops
  errno = saved;
}

extern "C" void forward_continue(int) {  // SIGCONT (fg, bg): continue the step too
  const int saved = errno;
  signal_step(SIGCONT);
  std::signal(SIGTSTP, forward_suspend);
  errno = saved;
}

void catch_signal(int sig, void (*handler)(int)) {
  struct sigaction sa{};
  sa.sa_handler = handler;
  sa.sa_flags = SA_RESTART;  // an interrupted write to std::cerr must not set its badbit
  sigemptyset(&sa.sa_mask);
  sigaction(sig, &sa, nullptr);
}

/// Installs the forwarding. A stop signal that paper was started ignoring (`nohup`, a
/// background job) is left ignored. SIGTTOU and SIGTTIN are ignored, so that a step
/// outside the terminal's foreground group can still write its progress there; SIGCHLD
/// is reset to its default, so that waitid sees the steps' ends.
void install_forwarding() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) {
    struct sigaction old{};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    catch_signal(sig, forward_stop);
  }
  catch_signal(SIGTSTP, forward_suspend);
  catch_signal(SIGCONT, forward_continue);
  std::signal(SIGTTOU, SIG_IGN);
  std::signal(SIGTTIN, SIG_IGN);
  std::signal(SIGCHLD, SIG_DFL);
}

/// Runs `cmd` through /bin/sh (exec'd, so the signal reaches the step itself) in a new
/// process group and returns its exit code, 128 + n when it died of signal n, -1 when it
/// cannot be started. The stop signals are blocked while g_child is set and cleared, and
/// the child is reaped only after g_child is cleared, so the handler never signals a pid
/// that is not (or no longer) our step's.
int run_child(const std::string& cmd) {
  const std::string line = "exec " + cmd;
  char sh[] = "/bin/sh", dash_c[] = "-c";
  std::vector<char> text(line.begin(), line.end());
  text.push_back('\0');
  char* argv[] = {sh, dash_c, text.data(), nullptr};
  sigset_t stops, before, none;
  sigemptyset(&stops);
  sigemptyset(&none);
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGTSTP, SIGCONT}) sigaddset(&stops, sig);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setsigmask(&attr, &none);  // the child must not inherit the block below
  sigprocmask(SIG_BLOCK, &stops, &before);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/bin/sh", nullptr, &attr, argv, environ);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    sigprocmask(SIG_SETMASK, &before, nullptr);
    return -1;
  }
  g_child = pid;
  if (g_signal != 0) signal_step(g_signal == SIGINT ? SIGINT : SIGTERM);  // came before the spawn
  sigprocmask(SIG_SETMASK, &before, nullptr);
  siginfo_t info{};
  while (waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT) < 0 && errno == EINTR) {
  }
  sigprocmask(SIG_BLOCK, &stops, &before);
  g_child = 0;
  sigprocmask(SIG_SETMASK, &before, nullptr);
  int st = 0;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) return -1;
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return st;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return json();
  try {
    return json::parse(in);
  } catch (...) {
    return json();
  }
}

/// DIR/steps.json: every step's command line, exit code and wall time. Written after each
/// step, so that a killed run leaves the record of the steps it finished (--resume).
void write_steps_json(const fs::path& d, const Options& o, const std::vector<Step>& steps, double total) {
  json sj;
  sj["command"] = polydem::cli::command_line();
  sj["version"] = polydem::version_string();
  sj["quick"] = o.quick;
  sj["total_seconds"] = total;
  sj["steps"] = json::array();
  for (const auto& s : steps)
    sj["steps"].push_back({{"name", s.name}, {"command", s.command}, {"cmdline", s.cmdline}, {"seconds", s.seconds},
                           {"rc", s.rc}, {"skipped", s.skipped}, {"done", s.done}, {"note", s.note}});
  polydem::write_file_atomic((d / "steps.json").string(), sj.dump(2) + "\n");
}

std::vector<Step> read_steps_json(const json& sj, double* total) {
  std::vector<Step> steps;
  if (!sj.is_object() || !sj.contains("steps") || !sj["steps"].is_array()) return steps;
  for (const json& x : sj["steps"]) {
    Step s;
    s.name = x.value("name", "");
    s.command = x.value("command", "");
    s.cmdline = x.value("cmdline", "");
    s.seconds = x.value("seconds", 0.0);
    s.rc = x.value("rc", 0);
    s.skipped = x.value("skipped", false);
    s.done = x.value("done", false);  // files from before --resume: not known, so run it again
    s.note = x.value("note", "");
    steps.push_back(s);
  }
  if (total && sj.contains("total_seconds") && sj["total_seconds"].is_number()) *total = sj["total_seconds"].get<double>();
  return steps;
}

std::string num(const json& v, int prec = 3) {
  if (v.is_number()) return fmt::format("{:.{}g}", v.get<double>(), prec);
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) {  // RunInfo parameters are text: shorten the numbers
    const std::string t = v.get<std::string>();
    try {
      std::size_t used = 0;
      const double x = std::stod(t, &used);
      if (used == t.size()) return fmt::format("{:.{}g}", x, prec);
    } catch (...) {
    }
    return t;
  }
  return "n/a";
}

const json& at(const json& j, std::initializer_list<const char*> keys) {
  static const json null;
  const json* p = &j;
  for (const char* k : keys) {
    if (!p->is_object() || !p->contains(k)) return null;
    p = &(*p)[k];
  }
  return *p;
}

std::string verdict(bool ok) { return ok ? "**agrees**" : "**differs**"; }

std::string link_if(const fs::path& dir, const std::string& rel, const std::string& caption) {
  if (fs::exists(dir / rel)) return fmt::format("- [{}]({}) — {}\n", rel, rel, caption);
  return fmt::format("- {} — {} (not produced)\n", rel, caption);
}

std::string make_report(const Options& o, const std::vector<Step>& steps, double total) {
  const fs::path d(o.output);
  const json central = read_json(d / "central" / "summary.json");
  const json biax = read_json(d / "biaxial" / "run.json");
  const json sweep = read_json(d / "sweep" / "sweep_summary.json");
  const json reload = read_json(d / "reload" / "summary.json");
  // sweep_summary.json has no RunInfo: the parameters of the first unit stand for the sweep.
  json sweep_unit;
  std::string sweep_unit_name = "sweep/units/*/summary.json";
  std::set<std::string> sweep_versions;  // the git revisions that made the sweep's units
  {
    std::error_code ec;
    std::vector<fs::path> units;
    for (const auto& e : fs::directory_iterator(d / "sweep" / "units", ec))
      if (fs::exists(e.path() / "summary.json")) units.push_back(e.path());
    std::sort(units.begin(), units.end());
    for (const fs::path& u : units) {
      const json j = read_json(u / "summary.json");
      if (j.contains("git") && j["git"].is_string()) sweep_versions.insert(j["git"].get<std::string>());
    }
    if (!units.empty()) {
      sweep_unit = read_json(units.front() / "summary.json");
      sweep_unit_name = "sweep/units/" + units.front().filename().string() + "/summary.json";
    }
  }
  std::ostringstream r;
  r << "# polydem paper report\n\n";
  r << "Reproduction of Alonso-Marroquin, Herrmann & Luding, \"Analysis of the elasto-plastic "
       "response of a polygonal packing\". Generated by `polydem paper` (docs/paper.md).\n\n";
  // The revisions that made the results, step by step (RunInfo "git" of each summary): a
  // report rewritten by another build, or a run resumed with one, says so.
  std::map<std::string, std::string> made_by;
  std::set<std::string> all_versions;
  auto git_of = [](const json& j) { return j.contains("git") && j["git"].is_string() ? j["git"].get<std::string>() : ""; };
  for (const auto& [name, j] : std::vector<std::pair<std::string, const json*>>{{"central", &central}, {"biaxial", &biax}, {"reload", &reload}})
    if (!git_of(*j).empty()) made_by[name] = git_of(*j), all_versions.insert(git_of(*j));
  for (const std::string& v : sweep_versions) {
    made_by["sweep"] += (made_by["sweep"].empty() ? "" : ", ") + v;
    all_versions.insert(v);
  }
  std::string results_by;
  for (const std::string& v : all_versions) results_by += (results_by.empty() ? "" : ", ") + v;
  r << "- results made by: polydem " << polydem::kVersion << " (git " << (results_by.empty() ? "unknown" : results_by)
    << ")" << (all_versions.size() > 1 ? " (**more than one build**: see the steps)" : "") << "\n";
  r << "- report written by: " << polydem::version_string() << "\n";
  r << "- command line: `" << polydem::cli::command_line() << "`\n";
  // The settings the results were made with, from the experiment file the run wrote
  // (also for --report-only): the paper's, --quick, or a user's (--experiment FILE).
  // With --report-only the command line says nothing about the run: only the file does.
  const std::optional<std::string> used = polydem::try_read_file((d / "experiments" / "central.toml").string());
  std::string settings;
  if (!used)
    settings = "not known (no experiments/central.toml)";
  else if (*used == experiment_text(false))
    settings = "full (the paper's)";
  else if (*used == experiment_text(true))
    settings = "**--quick** (reduced: see docs/paper.md)";
  else
    settings = "**custom**: `experiments/central.toml` differs from this build's paper and --quick settings" +
               (o.experiment.empty() || o.report_only ? std::string() : " (from --experiment `" + o.experiment + "`)");
  r << "- settings: " << settings << "\n";
  if (steps.empty())
    r << "- report rewritten with --report-only: steps and wall times not known (no steps.json)\n";
  else
    r << fmt::format("- total wall time: {:.0f} s ({:.1f} min)\n", total, total / 60.0);
  r << "- experiment files: `experiments/*.toml`\n\n";

  r << "## Steps\n\n| step | command | exit | wall time [s] | made by (git) |\n|---|---|---|---|---|\n";
  for (const auto& s : steps) {
    const auto m = made_by.find(s.name);
    r << fmt::format("| {} | `{}` | {} | {} | {} |\n", s.name, s.skipped ? "(skipped: " + s.note + ")" : s.cmdline,
                     s.skipped ? "-" : std::to_string(s.rc), s.skipped ? "-" : fmt::format("{:.0f}", s.seconds),
                     m == made_by.end() ? "-" : m->second);
  }
  r << "\n";

  r << "## Paper statements and our values\n\n";
  r << "Tolerances used for the verdicts are written beside each one; the values are read "
       "from the summaries of this run.\n\n";
  r << "| paper | ours | verdict |\n|---|---|---|\n";
  // Fig. 2: directions at q = p/4.
  {
    const json& phi = at(central, {"yield_direction_deg"});
    const json& psi = at(central, {"flow_direction_deg"});
    const json& ephi = at(central, {"yield_direction_err_deg"});
    const json& epsi = at(central, {"flow_direction_err_deg"});
    auto wrapdiff = [](double a, double b) { return std::abs(std::remainder(a - b, 360.0)); };
    if (phi.is_number()) {
      const double dv = wrapdiff(phi.get<double>(), 90.0);
      r << fmt::format("| yield direction φ ≈ 90° at q = p/4 (Fig. 2) | φ = {} ± {}° (q/p = {}) | {} (\\|φ − 90°\\| = {:.1f}°; tolerance 15°) |\n",
                       num(phi), num(ephi, 2), num(at(central, {"q_over_p"})), verdict(dv <= 15.0), dv);
    } else {
      r << "| yield direction φ ≈ 90° at q = p/4 | n/a (central step missing) | - |\n";
    }
    if (psi.is_number()) {
      const double dv = wrapdiff(psi.get<double>(), 70.0);
      r << fmt::format("| flow direction ψ ≈ 70° at q = p/4 (Fig. 2) | ψ = {} ± {}° | {} (\\|ψ − 70°\\| = {:.1f}°; tolerance 15°) |\n",
                       num(psi), num(epsi, 2), verdict(dv <= 15.0), dv);
    } else {
      r << "| flow direction ψ ≈ 70° at q = p/4 | n/a | - |\n";
    }
    const json& na = at(central, {"non_associated"});
    if (na.is_boolean())
      r << fmt::format("| φ ≠ ψ: non-associated flow rule | non_associated = {} | {} |\n", num(na), verdict(na.get<bool>()));
    const json& er = at(central, {"elastic_residual_rel"});
    if (er.is_number())
      r << fmt::format("| elastic envelopes are ellipses (Eq. 14) | relative residual of the Eq. 14 fit = {} | {} (tolerance 0.15) |\n",
                       num(er), verdict(er.get<double>() <= 0.15));
    const json& pr = at(central, {"plastic_residual_rel"});
    if (pr.is_number())
      r << fmt::format("| plastic envelopes nearly straight lines along the flow direction (Eq. 13) | relative residual of the Eq. 13 fit = {} | {} (tolerance 0.15) |\n",
                       num(pr), verdict(pr.get<double>() <= 0.15));
  }
  // Fig. 3: surfaces.
  const json& pressures = at(sweep, {"pressures"});
  if (pressures.is_array() && !pressures.empty()) {
    for (const json& P : pressures) {
      const json& iso = at(P, {"isotropy_limit", "q_over_p"});
      const std::string pp = "p/p0 = " + num(at(P, {"p_over_p0"}));
      if (iso.is_number()) {
        const double dv = std::abs(iso.get<double>() - 0.18);
        r << fmt::format("| limit of isotropic elasticity q ≈ 0.18 p (Fig. 3) | q = {} p ({}; grid-limited) | {} (\\|Δ\\| = {:.2f}; tolerance: one grid step, 0.1) |\n",
                         num(iso), pp, verdict(dv <= 0.1 + 1e-9), dv);
      } else {
        r << fmt::format("| limit of isotropic elasticity q ≈ 0.18 p (Fig. 3) | none found ({}: already the lowest q/p is anisotropic, or too few samples) | **differs** |\n", pp);
      }
      const json& reached = at(P, {"failure", "reached_in_grid"});
      const bool in_grid = reached.is_boolean() && reached.get<bool>();
      r << fmt::format("| failure surface (Fig. 3, drawn; no number in the text) | q {} {} p ± {} (se{}; {}) | (no number to compare) |\n",
                       in_grid ? "=" : "≥", num(at(P, {"failure", "q_over_p"})), num(at(P, {"failure", "se"}), 2),
                       in_grid ? "" : "; no sample failed inside the grid: a lower bound", pp);
      r << fmt::format("| plastic limit surface h → 0 (Fig. 3, drawn; no number) | q = {} p (fraction criterion: {}; {}) | (no number to compare) |\n",
                       num(at(P, {"plastic_limit", "q_over_p"})), num(at(P, {"plastic_limit", "fraction_criterion_q_over_p"})), pp);
    }
  } else {
    r << "| Fig. 3 surfaces | n/a (sweep step missing) | - |\n";
  }
  if (biax.is_object())
    r << fmt::format("| biaxial test at constant p: peak q/p | peak q/p = {} ({}; stage dq/p = {}) | (no number to compare) |\n",
                     num(at(biax, {"peak_q_over_p"})), num(at(biax, {"status"})),
                     num(at(biax, {"parameters", "biaxial.dq_over_p"})));
  // Figs. 4-5: reload.
  if (reload.is_object()) {
    const json& s45 = at(reload, {"sharp_at_45"});
    const json& sel = at(reload, {"sharp_elsewhere"});
    std::string dirs;
    for (const json& t : at(reload, {"sharp_directions_deg"})) dirs += (dirs.empty() ? "" : ", ") + num(t) + "°";
    const bool ok = s45.is_boolean() && s45.get<bool>() && sel.is_number() && sel.get<int>() == 0;
    r << fmt::format("| reload: sharp yield only along the original loading direction (45°), smooth elsewhere (Figs. 4–5) | sharp at 45°: {}; sharp elsewhere: {} (sharp directions: {}) | {} |\n",
                     num(s45), num(sel), dirs.empty() ? "none" : dirs, verdict(ok));
    for (const json& x : at(reload, {"directions"}))
      if (std::abs(at(x, {"theta_deg"}).is_number() ? at(x, {"theta_deg"}).get<double>() - 45.0 : 1.0) < 1e-9)
        r << fmt::format("| 45° reload yields sharply near the old yield point, \\|Δσ\\| ≈ √2 δp | breakpoint s_b / (√2 δp) = {}, stiffness ratio = {}, sharp: {} | {} (needs sharp and s_b within ±30 % of √2 δp) |\n",
                         num(at(x, {"stress_at_yield_over_old"})), num(at(x, {"ratio"})), num(at(x, {"sharp"})),
                         verdict(at(x, {"sharp"}).is_boolean() && at(x, {"sharp"}).get<bool>() &&
                                 at(x, {"stress_at_yield_over_old"}).is_number() &&
                                 std::abs(at(x, {"stress_at_yield_over_old"}).get<double>() - 1.0) <= 0.3));
  } else {
    r << "| reload (Figs. 4–5) | n/a (reload step skipped or missing) | - |\n";
  }
  r << "\nCentral experiment (Fig. 2) further: E = " << num(at(central, {"E"})) << " Pa, ν = " << num(at(central, {"nu"}))
    << ", α = " << num(at(central, {"alpha"})) << ", h = " << num(at(central, {"hardening_modulus"}))
    << " Pa, probes completed " << num(at(central, {"probes_completed"})) << " / " << num(at(central, {"directions"}))
    << ".\n\n";
  if (pressures.is_array()) {
    r << "φ and ψ against q/p (sweep, mean ± se over samples):\n\n| p/p0 | q/p | φ [°] | ψ [°] | α | isotropic |\n|---|---|---|---|---|---|\n";
    for (const json& P : pressures)
      for (const json& st : at(P, {"states"}))
        r << fmt::format("| {} | {} | {} ± {} | {} ± {} | {} ± {} | {} |\n", num(at(P, {"p_over_p0"})), num(at(st, {"q_over_p"})),
                         num(at(st, {"phi_deg", "mean"})), num(at(st, {"phi_deg", "se"}), 2), num(at(st, {"psi_deg", "mean"})),
                         num(at(st, {"psi_deg", "se"}), 2), num(at(st, {"alpha", "mean"})), num(at(st, {"alpha", "se"}), 2),
                         num(at(st, {"isotropic"})));
    r << "\n";
  }

  r << "## Figures\n\n";
  r << link_if(d, "central/fig2_envelope.png", "Fig. 2: stress and strain envelopes at q = p/4");
  r << link_if(d, "biaxial/biaxial.png", "biaxial test: q/p and ε_v against ε_γ");
  r << link_if(d, "sweep/fig3_stress_space.png", "Fig. 3: envelopes over stress space and the three surfaces");
  r << link_if(d, "sweep/fig3_directions.png", "Fig. 3 (directions): φ and ψ against q/p");
  r << link_if(d, "reload/fig5_reload.png", "Figs. 4–5: load-unload-reload responses");
  r << "\n";

  r << "## Parameters\n\nFrom the RunInfo `parameters` of each summary (every value used).\n\n";
  const std::vector<std::pair<std::string, const json*>> srcs = {
      {"central/summary.json", &central}, {"biaxial/run.json", &biax}, {sweep_unit_name, &sweep_unit},
      {"reload/summary.json", &reload}};
  std::map<std::string, std::map<std::string, std::string>> table;  // key -> source -> value
  for (const auto& [name, j] : srcs) {
    const json& p = at(*j, {"parameters"});
    if (p.is_object())
      for (auto it = p.begin(); it != p.end(); ++it) table[it.key()][name] = num(it.value(), 6);
  }
  r << "| parameter |";
  for (const auto& s : srcs) r << " " << s.first << " |";
  r << "\n|---|";
  for (std::size_t i = 0; i < srcs.size(); ++i) r << "---|";
  r << "\n";
  for (const auto& [k, m] : table) {
    r << "| " << k << " |";
    for (const auto& s : srcs) {
      auto it = m.find(s.first);
      r << " " << (it == m.end() ? "" : it->second) << " |";
    }
    r << "\n";
  }
  return r.str();
}

polydem::cli::RegisterCommand reg{{"paper", "Run the paper's experiments end to end and write DIR/report.md", [](CLI::App& sub) {
  auto o = std::make_shared<Options>();
  sub.add_option("-o,--output", o->output, "Output directory")->required();
  sub.add_flag("--quick", o->quick, "Reduced settings (minutes on 2 cores; docs/paper.md)");
  sub.add_option("-j,--jobs", o->jobs, "Jobs passed to probe / sweep / reload (0 = one per core)")->check(CLI::Range(0, 4096));
  sub.add_flag("-f,--force", o->force, "Overwrite an earlier run in DIR (passed to every step)");
  sub.add_flag("-q,--quiet", o->quiet, "No progress output (passed to every step)");
  sub.add_flag("--resume", o->resume,
               "Continue an interrupted run in DIR: keep the steps it finished, resume the others (docs/paper.md)");
  sub.add_option("--experiment", o->experiment, "Testing: run FILE's settings instead of the paper's")->group("");
  sub.add_flag("--report-only", o->report_only, "Run nothing: rewrite DIR/report.md from the results already in DIR");
  return polydem::cli::Runner([o] {
    const auto t_start = std::chrono::steady_clock::now();
    const fs::path d(o->output);
    if (fs::exists(d) && !fs::is_directory(d)) throw polydem::InputError(o->output, 0, "output", "exists and is not a directory");
    if (o->report_only) {
      if (!fs::is_directory(d)) throw polydem::InputError(o->output, 0, "output", "not a directory");
      // The steps and wall times of the run that produced DIR (DIR/steps.json), if any.
      double total = 0.0;
      const std::vector<Step> steps = read_steps_json(read_json(d / "steps.json"), &total);
      polydem::write_file_atomic((d / "report.md").string(), make_report(*o, steps, total));
      return polydem::cli::kExitOk;
    }
    if (o->quick && !o->experiment.empty())
      throw polydem::InputError("(command line)", 0, "--experiment", "--experiment replaces the settings: no --quick with it");
    if (o->resume && o->force)
      throw polydem::InputError("(command line)", 0, "--resume", "--resume keeps the finished work and --force drops it: give one");
    if (!o->force && !o->resume && (fs::exists(d / "report.md") || fs::exists(d / "steps.json")))
      throw polydem::InputError((d / (fs::exists(d / "report.md") ? "report.md" : "steps.json")).string(), 0, "output",
                                "the output directory holds an earlier paper run: continue it with --resume, or "
                                "choose another -o DIR, or start again with --force");
    fs::create_directories(d / "experiments");
    const std::string exe = self_exe();
    std::string text = experiment_text(o->quick);
    if (!o->experiment.empty()) {
      const std::optional<std::string> t = polydem::try_read_file(o->experiment);
      if (!t) throw polydem::InputError(o->experiment, 0, "--experiment", "cannot read the file");
      text = *t;
    }
    install_forwarding();
    // --resume: the steps an earlier run of DIR finished are kept (DIR/steps.json); the
    // others continue from their own resumable state (probe and reload units, the
    // biaxial checkpoint, the sweep's units). The experiment files must be unchanged.
    double earlier_total = 0.0;
    std::map<std::string, Step> earlier;
    if (o->resume) {
      const json sj = read_json(d / "steps.json");
      // One build per run: its results would otherwise mix builds that may differ at
      // round-off level (probe and reload units do not record their build).
      if (sj.is_object() && sj.contains("version") && sj["version"].is_string() &&
          sj["version"].get<std::string>() != polydem::version_string())
        throw polydem::InputError((d / "steps.json").string(), 0, "version",
                                  "DIR was run by " + sj["version"].get<std::string>() + ", this is " +
                                      polydem::version_string() +
                                      ": resume with the same build, or start again with --force");
      for (const Step& s : read_steps_json(sj, &earlier_total)) earlier[s.name] = s;
      for (const char* name : {"central", "biaxial", "sweep", "reload"}) {
        const fs::path toml = d / "experiments" / (std::string(name) + ".toml");
        const std::optional<std::string> written = polydem::try_read_file(toml.string());
        if (written && *written != text)
          throw polydem::InputError(toml.string(), 0, "--resume",
                                    std::string("DIR was run with other settings (") +
                                        (o->quick ? "not --quick" : "--quick") + "?): resume with the same options");
      }
    }

    std::vector<Step> steps;
    auto add = [&](const std::string& name, const std::string& cmd, bool jobs) {
      const fs::path toml = d / "experiments" / (name + ".toml");
      if (!fs::exists(toml) || !o->resume) polydem::write_file_atomic(toml.string(), text);
      Step s;
      s.name = name;
      s.command = cmd;
      s.cmdline = quote(exe) + " " + cmd + " " + quote(toml.string()) + " -o " + quote((d / name).string());
      if (jobs) s.cmdline += " -j " + std::to_string(o->jobs);
      // A checkpoint every 20000 steps (a few seconds of a 400-grain run) lets a killed
      // biaxial test continue; checkpointing does not change the results (docs/checkpoint.md).
      if (cmd == "biaxial") {
        s.cmdline += " --checkpoint-every 20000";
        // Killed before its first checkpoint, the test starts again (its run.json, from
        // that attempt, would otherwise make the directory count as taken).
        if (o->resume) s.cmdline += fs::exists(d / name / "checkpoint.bin") ? " --resume" : " --force";
      }
      if (o->resume && (cmd == "probe" || cmd == "reload")) s.cmdline += " --resume";  // the sweep resumes by itself
      if (o->force) s.cmdline += " --force";
      if (o->quiet) s.cmdline += " -q";
      steps.push_back(s);
    };
    add("central", "probe", true);
    add("biaxial", "biaxial", false);
    add("sweep", "sweep", true);
    if (registered("reload")) {
      add("reload", "reload", true);
    } else {
      Step s;
      s.name = "reload";
      s.command = "reload";
      s.skipped = true;
      s.note = "the reload sub-command is not in this build";
      steps.push_back(s);
    }
    Step plot;
    plot.name = "plot";
    plot.command = "plot";
    plot.cmdline = quote(exe) + " plot " + quote(d.string()) + (o->quiet ? " -q" : "");
    steps.push_back(plot);

    // A new run replaces the record of an earlier one before anything runs, so a kill in
    // its first step cannot leave that record for a --resume to trust.
    if (!o->resume) write_steps_json(d, *o, steps, 0.0);
    std::string failed;
    int failed_rc = 0;
    auto elapsed = [&] {
      return earlier_total + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    };
    for (auto& s : steps) {
      if (g_signal != 0) {
        failed = fmt::format("stopped by signal {} before step '{}'", static_cast<int>(g_signal), s.name);
        failed_rc = 128 + g_signal;
        break;
      }
      if (s.skipped) {
        if (!o->quiet) std::cerr << "polydem paper: skipping " << s.name << ": " << s.note << "\n";
        continue;
      }
      const auto e = earlier.find(s.name);
      const bool was_done = e != earlier.end() && e->second.done && s.name != "plot";
      double before = 0.0;  // wall time an earlier, interrupted run spent on this step
      if (e != earlier.end()) before = e->second.seconds;
      if (was_done) {
        s = e->second;
        s.note = "finished by an earlier run (--resume)";
        if (!o->quiet) std::cerr << "polydem paper: [" << s.name << "] finished earlier, kept\n";
        continue;
      }
      if (!o->quiet) std::cerr << "polydem paper: [" << s.name << "] " << s.cmdline << "\n" << std::flush;
      const auto t0 = std::chrono::steady_clock::now();
      s.rc = run_child(s.cmdline);
      s.seconds = before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      s.done = s.rc == 0;
      if (before > 0.0) s.note = "resumed (--resume); seconds include the interrupted runs";
      if (!o->quiet) std::cerr << fmt::format("polydem paper: [{}] exit {} after {:.0f} s\n", s.name, s.rc, s.seconds);
      write_steps_json(d, *o, steps, elapsed());
      if (s.rc != 0) {
        failed = fmt::format("step '{}' failed (exit {}): {}", s.name, s.rc, s.cmdline);
        failed_rc = s.rc;
        break;
      }
    }
    const double total = elapsed();
    write_steps_json(d, *o, steps, total);
    std::string report = make_report(*o, steps, total);
    if (!failed.empty()) report = "> **Incomplete run**: " + failed + "\n\n" + report;
    polydem::write_file_atomic((d / "report.md").string(), report);
    if (!failed.empty()) {
      std::cerr << "polydem paper: error: " << failed << "\n";
      // Stopped (a signal to paper, or a step that stopped cleanly on SIGINT/SIGTERM):
      // exit 128 + n, to be continued with --resume. A step that crashed (a segfault, an
      // abort, SIGKILL) is a failure: exit 3; --resume still continues it.
      const bool stopped = g_signal != 0 || failed_rc == 128 + SIGINT || failed_rc == 128 + SIGTERM;
      std::cerr << "polydem paper: continue with the same command and --resume\n";
      if (stopped) return g_signal != 0 ? 128 + static_cast<int>(g_signal) : failed_rc;
      return polydem::cli::kExitSimulation;
    }
    if (!o->quiet) std::cerr << fmt::format("polydem paper: done in {:.0f} s; report: {}\n", total, (d / "report.md").string());
    return polydem::cli::kExitOk;
  });
}}};

}  // namespace
