// Crash diagnosis files (crash_report.hpp, docs/outputs.md "Crash files").
#include "polydem/crash_report.hpp"

#include <exception>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "polydem/atomic_file.hpp"
#include "polydem/specimen_checkpoint.hpp"
#include "polydem/vtk_writer.hpp"

namespace polydem {

namespace fs = std::filesystem;

CrashReport write_crash_report(const std::string& dir, const Checkpoint& checkpoint, const World& w,
                               const RunInfo& info, std::span<const Vec2> membrane) {
  CrashReport r;
  auto path = [&](const char* name) { return (fs::path(dir) / name).string(); };
  try {
    fs::create_directories(dir);
    // The checkpoint first: it is the complete state, the VTK files only show it.
    write_checkpoint(path(kCrashCheckpoint), checkpoint);
    r.files.push_back(kCrashCheckpoint);
    write_grains_vtp(path(kCrashGrains), w, info);
    r.files.push_back(kCrashGrains);
    const std::vector<ContactRecord> contacts = w.contact_snapshot();
    write_file_atomic(path(kCrashContacts), contacts_vtp(contacts, w.time, w.step_count, info));
    r.files.push_back(kCrashContacts);
    if (!membrane.empty()) {
      write_membrane_vtp(path(kCrashMembrane), membrane, {}, "", w.time, w.step_count, info);
      r.files.push_back(kCrashMembrane);
    }
  } catch (const std::exception& x) {
    r.failure = x.what();
  }
  return r;
}

CrashReport write_crash_report(const std::string& dir, const Specimen& s, const RunInfo& info) {
  Checkpoint c;
  std::vector<Vec2> membrane;
  try {
    c = make_specimen_checkpoint(s);
    membrane = s.membrane->positions(s.world);
  } catch (const std::exception& x) {
    return {{}, x.what()};
  }
  return write_crash_report(dir, c, s.world, info, membrane);
}

CrashReport write_crash_report(const std::string& dir, const SimulationError& e, const Specimen* current,
                               const RunInfo& info) {
  const auto* carried = dynamic_cast<const SpecimenError*>(&e);
  const Specimen* s = carried && carried->specimen() ? carried->specimen() : current;
  if (!s) return {{}, "no specimen yet (the error came while building it)"};
  return write_crash_report(dir, *s, info);
}

std::string crash_error_json(const SimulationError& e, const CrashReport& r) {
  nlohmann::ordered_json j = {{"reason", e.what()}, {"grains", e.grains()}, {"time", e.time()}, {"step", e.step()}};
  if (!r.files.empty()) j["diagnosis"] = r.files;
  if (!r.failure.empty()) j["diagnosis_failed"] = r.failure;
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

void rethrow_with_specimen(std::unique_ptr<Specimen> s) {
  try {
    throw;
  } catch (const SpecimenError&) {
    throw;
  } catch (const SimulationError& e) {
    throw SpecimenError(e, std::shared_ptr<const Specimen>(std::move(s)));
  }
}

}  // namespace polydem
