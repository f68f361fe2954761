#pragma once
// Checkpoints of a membrane-loaded specimen: the world (checkpoint.hpp) plus the
// sections "membrane" (vertices, applied stress, build and check steps), "gauge"
// (reference membrane and accumulated strain), and optionally "path" (the position on
// the loading path: segment, phase, start, next check; docs/checkpoint.md). A specimen
// restored from it continues bit-identically.
#include <memory>
#include <optional>
#include <string>

#include "polydem/checkpoint.hpp"
#include "polydem/experiment.hpp"

namespace polydem {

Checkpoint make_specimen_checkpoint(const Specimen& s, const PathState* path = nullptr);
/// Restores the specimen; the membrane settings come from `cfg` (they are parameters),
/// the state from the checkpoint. `path_out`, when given, receives the path section
/// (empty when the checkpoint has none).
std::unique_ptr<Specimen> restore_specimen(const Checkpoint& c, const ExperimentConfig& cfg, const std::string& file,
                                           std::optional<PathState>* path_out = nullptr);
/// Throws InputError (naming `file` and the key) when the specimen was made with other
/// physics than `cfg` would give it: materials (density, k_n, k_t, mu, gamma_n, gamma_t),
/// time step, gravity or contact law. For a specimen given by the user (`--from`): the
/// state carries its own parameters, which the run would use while its outputs report
/// the experiment's.
void check_specimen_physics(const Specimen& s, const ExperimentConfig& cfg, const std::string& file);
/// A deep copy through the checkpoint encoding (bit-identical by construction).
std::unique_ptr<Specimen> clone_specimen(const Specimen& s, const ExperimentConfig& cfg);

}  // namespace polydem
