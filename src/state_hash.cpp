#include "polydem/state_hash.hpp"

#include <fmt/format.h>

#include "polydem/world.hpp"

namespace polydem {

std::uint64_t state_hash(const World& w) {
  Fnv1a f;
  const Grains& g = w.grains;
  f.add(g.lin.data(), g.lin.size() * sizeof(g.lin[0]));
  f.add(g.ang.data(), g.ang.size() * sizeof(g.ang[0]));
  // Only live contacts: a candidate pair that is not touching carries no state.
  for (std::size_t p = 0; p < w.pairs.size(); ++p)
    if (w.pairs.active[p]) {
      f.add(w.pairs.key(p));
      f.add(w.pairs.history[p].dx_t);
    }
  f.add(w.time);
  f.add(w.step_count);
  return f.h;
}

std::string hash_hex(std::uint64_t h) { return fmt::format("{:016x}", h); }

}  // namespace polydem
