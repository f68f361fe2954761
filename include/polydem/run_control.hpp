#pragma once
// Run control: progress reporting, clean stop on SIGINT/SIGTERM, checkpoint cadence.
// None of it touches the simulation state, so runs stay bit-identical whether or not
// progress is shown or checkpoints are written (docs/checkpoint.md, "Run control").
#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>

namespace polydem {

/// Progress of a long loop. Three modes:
///  * terminal (stderr is a tty and `out` is std::cerr/std::clog): a bar redrawn in
///    place with '\r', at most every `redraw_seconds`:
///      "label [=========>          ]  45.0%  1.23e+03/s  ETA 0:01:05"
///  * otherwise: one line every `interval_seconds` (default 10 s):
///      "label: 45.0% (450 / 1000), 1.23e+03/s, elapsed 0:00:01, ETA 0:00:05"
///    and at finish(): "label: done 1000 in 0:00:02 (5e+02/s)"
///  * quiet: nothing at all.
/// update() is cheap: it reads the clock only every `check_every` calls.
class Progress {
 public:
  struct Options {
    int terminal = -1;              ///< -1: detect; 0: line mode; 1: bar mode
    double interval_seconds = 10.0;  ///< line mode cadence
    double redraw_seconds = 0.2;     ///< bar mode cadence (~5 redraws/s)
    unsigned check_every = 16;       ///< calls between clock reads
  };
  Progress(std::string label, double total, bool quiet, std::ostream& out);
  Progress(std::string label, double total, bool quiet, std::ostream& out, Options options);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `done` in the same unit as `total` (steps, seconds of simulated time, ...).
  void update(double done);
  /// Final report (bar completed + newline, or the "done" line). Idempotent.
  void finish();
  bool terminal() const { return terminal_; }

 private:
  using Clock = std::chrono::steady_clock;
  void report(double done, double elapsed);
  std::string label_;
  double total_;
  bool quiet_;
  std::ostream& out_;
  Options opt_;
  bool terminal_ = false;
  bool finished_ = false;
  unsigned calls_ = 0;
  double done_ = 0.0;
  Clock::time_point start_, last_;
};

/// "H:MM:SS" for a number of seconds ("--:--:--" when not finite or negative).
std::string format_duration(double seconds);

/// Installs SIGINT and SIGTERM handlers that only record the signal (async-signal-safe:
/// one lock-free atomic store). SA_RESETHAND: a second signal of the same kind gets the
/// default action, so a second Ctrl-C kills a run that is stuck.
void install_stop_handlers();
/// True once SIGINT or SIGTERM arrived (or request_stop() was called).
bool stop_requested();
/// The signal that asked for the stop (SIGINT, SIGTERM), 0 when none.
int stop_signal();
/// For tests and embedding programs: behave as if `signal` had arrived; 0 clears.
void request_stop(int signal);

/// Thrown inside a unit of work (a probe, a reload, a sweep unit, a preparation) at its
/// next step once a stop was requested: the unit is abandoned, its partial result is
/// never recorded, and the command ends with exit code 128 + stop_signal() after keeping
/// what was finished (docs/checkpoint.md, "Stopping"). Not a SimulationError: no
/// crash report is written.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted by a stop signal") {}
};
/// Throws Interrupted when stop_requested().
inline void throw_if_stop_requested() {
  if (stop_requested()) throw Interrupted();
}

/// When to write periodic checkpoints: every `every_steps` steps (0 = never by step
/// count) and/or when `every_seconds` of wall-clock time passed since the last one
/// (0 = never by time).
class CheckpointSchedule {
 public:
  CheckpointSchedule(std::uint64_t every_steps = 0, double every_seconds = 0.0);
  /// True when a checkpoint is due after step number `step` (absolute step count).
  /// A true answer restarts the wall-clock interval.
  bool due(std::uint64_t step);
  bool enabled() const { return every_steps_ > 0 || every_seconds_ > 0.0; }
  std::uint64_t every_steps() const { return every_steps_; }
  double every_seconds() const { return every_seconds_; }

 private:
  std::uint64_t every_steps_;
  double every_seconds_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace polydem
