// build_membrane on jittered packings of random convex polygons (400 and 10,000 grains).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "polydem/membrane.hpp"

namespace {

using polydem::Vec2;

struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) { return a + (b - a) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

struct Packing {
  std::vector<Vec2> v;
  std::vector<std::uint32_t> off{0};
};

// side x side jittered grid of random convex polygons (4..8 vertices, radius 0.35..0.5
// of the spacing, so neighbours nearly touch or overlap slightly).
Packing packing(int side) {
  SplitMix64 rng{12345};
  Packing p;
  for (int j = 0; j < side; ++j)
    for (int i = 0; i < side; ++i) {
      const Vec2 c(i + rng.uniform(-0.1, 0.1), j + rng.uniform(-0.1, 0.1));
      const int n = 4 + static_cast<int>(rng.next() % 5);
      const double r = rng.uniform(0.35, 0.5), ph = rng.uniform(0.0, 6.283);
      for (int k = 0; k < n; ++k) {
        const double a = ph + 2.0 * M_PI * (k + rng.uniform(-0.2, 0.2)) / n;
        p.v.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
      }
      p.off.push_back(static_cast<std::uint32_t>(p.v.size()));
    }
  return p;
}

void BM_BuildMembrane(benchmark::State& state) {
  const Packing p = packing(static_cast<int>(state.range(0)));
  const double theta = static_cast<double>(state.range(1)) * M_PI / 8.0;
  polydem::MembraneOptions o{theta};
  o.boundary_band = state.range(2) != 0;
  std::size_t size = 0;
  polydem::MembraneBuildInfo info;
  for (auto _ : state) {
    const polydem::Membrane m = polydem::build_membrane(p.v, p.off, o, &info);
    size = m.vertices.size();
    benchmark::DoNotOptimize(size);
  }
  state.counters["grains"] = static_cast<double>(p.off.size() - 1);
  state.counters["membrane_vertices"] = static_cast<double>(size);
  state.counters["grains_built"] = static_cast<double>(info.grains_built);
  state.counters["band_attempts"] = static_cast<double>(info.band_attempts);
}

}  // namespace

// args: grid side (20 -> 400 grains, 100 -> 10,000 grains, 200 -> 40,000), theta_th in
// pi/8, boundary band on (1: the default) or off (0: every grain, the baseline)
BENCHMARK(BM_BuildMembrane)
    ->Args({20, 2, 1})
    ->Args({100, 2, 1})
    ->Args({200, 2, 1})
    ->Args({20, 4, 1})
    ->Args({100, 4, 1})
    ->Args({100, 1, 1})
    ->Args({20, 2, 0})
    ->Args({100, 2, 0})
    ->Args({200, 2, 0})
    ->Unit(benchmark::kMillisecond);
