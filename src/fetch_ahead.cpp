// The fetch-ahead threshold and its testing hooks (polydem/fetch_ahead.hpp).
#include "polydem/fetch_ahead.hpp"

#include <atomic>

namespace polydem {

namespace {
constexpr std::size_t kDefaultMinGrains = 8192;
std::atomic<std::size_t> g_min_grains{kDefaultMinGrains};
}  // namespace

std::size_t fetch_ahead::min_grains() { return g_min_grains.load(std::memory_order_relaxed); }

void detail::set_fetch_ahead_min_grains(std::size_t n) { g_min_grains.store(n, std::memory_order_relaxed); }

void detail::reset_fetch_ahead_min_grains() { g_min_grains.store(kDefaultMinGrains, std::memory_order_relaxed); }

}  // namespace polydem
