// Per-stage profile, memory and state hash of the whole-step scene (step_scene.hpp).
//
//   polydem_step_profile [side=20] [threads=1] [steps=300] [parallel_min_grains=4000]
//                        [fetch_ahead_min_grains=8192]
//
// Prints the state hash after 200 settling steps plus `steps` timed steps (the check
// that an optimisation leaves results bit-identical: compare the hash before and
// after), the World::profile table of the timed steps, and the memory per grain
// (VmHWM / VmRSS from /proc/self/status, relative to the process before the scene).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#ifdef POLYDEM_HAVE_OPENMP
#include <omp.h>
#endif

#include "polydem/fetch_ahead.hpp"
#include "polydem/heap_policy.hpp"
#include "polydem/state_hash.hpp"
#include "step_scene.hpp"

namespace {

long status_kib(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(f, line))
    if (line.compare(0, key.size(), key) == 0) return std::strtol(line.c_str() + key.size(), nullptr, 10);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace polydem;
  use_returning_heap();  // as the polydem program does
  bench::StepSceneOptions so;
  so.side = argc > 1 ? std::atoi(argv[1]) : 20;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
  const std::uint64_t steps = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 300;
  if (argc > 4) so.parallel_min_grains = std::strtoull(argv[4], nullptr, 10);
  // (Where fetching ahead starts: for measuring the threshold, docs/performance.md.)
  if (argc > 5) detail::set_fetch_ahead_min_grains(std::strtoull(argv[5], nullptr, 10));
#ifdef POLYDEM_HAVE_OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
  const long hwm0 = status_kib("VmHWM"), rss0 = status_kib("VmRSS");
  auto w = bench::make_step_world(so);
  const long hwm1 = status_kib("VmHWM"), rss1 = status_kib("VmRSS");
  const auto t0 = std::chrono::steady_clock::now();
  w->run(steps);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long hwm2 = status_kib("VmHWM"), rss2 = status_kib("VmRSS");
  const double n = static_cast<double>(w->grains.size());
  const StepProfile& p = w->profile;
  const double stages[] = {p.predict, p.broadphase, p.contacts, p.accumulate, p.external, p.correct, p.damping};
  const char* names[] = {"predict", "broadphase", "contacts", "accumulate", "external", "correct", "damping"};
  double total = 0.0;
  for (double s : stages) total += s;
  std::printf("grains %.0f  threads %d  steps %llu  contacts/grain %.3f  candidates/grain %.3f  rebuilds %llu\n", n,
              threads, static_cast<unsigned long long>(steps), static_cast<double>(w->pairs.active_count()) / n,
              static_cast<double>(w->pairs.size()) / n,
              static_cast<unsigned long long>(w->broadphase.rebuild_count()));
  std::printf("hash %s\n", hash_hex(state_hash(*w)).c_str());
  std::printf("pairs left out as proven apart: %.3f per grain-step\n",
              static_cast<double>(p.pairs_left_apart) / (n * static_cast<double>(p.steps)));
  std::printf("overlap kernel: %.3f eight-lane passes per grain-step, %.2f %% of their lanes empty\n",
              static_cast<double>(p.lanes.passes) / (n * static_cast<double>(p.steps)),
              p.lanes.passes ? 100.0 * (1.0 - static_cast<double>(p.lanes.pairs) / (8.0 * p.lanes.passes)) : 0.0);
  std::printf("law: %.3f eight-lane passes per grain-step (0: the scalar law)\n",
              static_cast<double>(p.law_passes) / (n * static_cast<double>(p.steps)));
  std::printf("wall %.3f s  particle-steps/s %.3g  ns/contact %.1f\n", wall, n * static_cast<double>(steps) / wall,
              wall * 1e9 / (static_cast<double>(steps) * static_cast<double>(w->pairs.active_count())));
  std::printf("| stage | ns/grain/step | share |\n|---|---|---|\n");
  for (int k = 0; k < 7; ++k)
    std::printf("| %s | %.1f | %.1f %% |\n", names[k], stages[k] * 1e9 / (n * static_cast<double>(steps)),
                100.0 * stages[k] / total);
  std::printf("| total | %.1f | |\n", total * 1e9 / (n * static_cast<double>(steps)));
  std::printf("memory: peak (VmHWM) %.0f B/grain over the process start (incl. sample generation), "
              "resident world %.0f B/grain after build, %.0f B/grain after the run; peak growth during run %ld KiB\n",
              1024.0 * static_cast<double>(hwm2 - hwm0) / n, 1024.0 * static_cast<double>(rss1 - rss0) / n,
              1024.0 * static_cast<double>(rss2 - rss0) / n, hwm2 - hwm1);
  std::printf("| container (World::memory_breakdown) | B/grain |\n|---|---|\n");
  double held = 0.0;
  for (const MemoryItem& m : w->memory_breakdown()) {
    std::printf("| %s | %.1f |\n", m.what.c_str(), static_cast<double>(m.bytes) / n);
    held += static_cast<double>(m.bytes);
  }
  std::printf("| total | %.1f |\n", held / n);
  return 0;
}
