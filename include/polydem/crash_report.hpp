#pragma once
// Diagnosis of a run that stopped on a SimulationError (docs/outputs.md, "Crash
// files"): the failing state as a checkpoint and as VTK snapshots, written beside
// run.json by `polydem run` and by every experiment command, and the "error" object
// that run.json records. One writer for all of them, so the files are the same
// whichever command failed.
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "polydem/checkpoint.hpp"
#include "polydem/experiment.hpp"
#include "polydem/run_info.hpp"
#include "polydem/simulation_error.hpp"
#include "polydem/world.hpp"

namespace polydem {

/// File names inside the output directory.
inline constexpr const char* kCrashCheckpoint = "crash.ckpt";
inline constexpr const char* kCrashGrains = "crash_grains.vtp";
inline constexpr const char* kCrashContacts = "crash_contacts.vtp";
inline constexpr const char* kCrashMembrane = "crash_membrane.vtp";

struct CrashReport {
  std::vector<std::string> files;  ///< written, relative to the directory, in writing order
  std::string failure;             ///< why the rest was not written (empty: all written)
};

/// Writes DIR/crash.ckpt (`checkpoint`), DIR/crash_grains.vtp and DIR/crash_contacts.vtp
/// (the contacts recomputed from the state, World::contact_snapshot) and, when
/// `membrane` is not empty, DIR/crash_membrane.vtp (the closed polyline). Best effort:
/// the SimulationError is what the user must see, so an exception while writing (a
/// state too broken to snapshot, a full disk) is caught and reported in `failure`.
CrashReport write_crash_report(const std::string& dir, const Checkpoint& checkpoint, const World& world,
                               const RunInfo& info, std::span<const Vec2> membrane = {});
/// The same for a specimen: crash.ckpt is a specimen checkpoint (specimen_checkpoint.hpp;
/// `polydem probe --from` or restore_specimen read it), plus the membrane polyline.
CrashReport write_crash_report(const std::string& dir, const Specimen& specimen, const RunInfo& info);

/// The same for the specimen that failed with `e`: the one `e` carries when it is a
/// SpecimenError (below), else `current`; nothing but a `failure` note when neither exists.
CrashReport write_crash_report(const std::string& dir, const SimulationError& e, const Specimen* current,
                               const RunInfo& info);

/// The "error" object of run.json as JSON text: reason, grains, time, step, and
/// "diagnosis" (the files) or "diagnosis_failed" (the reason none or not all were written).
std::string crash_error_json(const SimulationError& e, const CrashReport& report);

/// A SimulationError raised in a specimen that the catching code does not hold (a
/// probe's or a reload's private copy, a sweep state being prepared): it carries that
/// specimen, in its failing state, to the command that writes the diagnosis.
class SpecimenError : public SimulationError {
 public:
  SpecimenError(const SimulationError& e, std::shared_ptr<const Specimen> s)
      : SimulationError(e), specimen_(std::move(s)) {}
  const Specimen* specimen() const { return specimen_.get(); }

 private:
  std::shared_ptr<const Specimen> specimen_;
};

/// Inside a catch block of a SimulationError: rethrows it as a SpecimenError carrying
/// `s`, unless it already carries a specimen (then it is rethrown unchanged).
[[noreturn]] void rethrow_with_specimen(std::unique_ptr<Specimen> s);

}  // namespace polydem
