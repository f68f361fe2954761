#include "polydem/sincos.hpp"

namespace polydem {

namespace {

// The loop over a block, compiled once for the x86-64 baseline (two lanes) and once for
// AVX-512 (eight): the same IEEE operations per lane either way, so the same bits.
__attribute__((always_inline)) inline void block(const double* x, double* s, double* c, std::size_t n) {
  for (std::size_t k = 0; k < n; ++k) sincos_detail::kernel(x[k], s[k], c[k]);
  for (std::size_t k = 0; k < n; ++k)
    if (!(std::fabs(x[k]) <= kSinCosMaxAngle)) sincos(x[k], s[k], c[k]);
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f"))) void block_avx512(const double* x, double* s, double* c, std::size_t n) {
  block(x, s, c, n);
}
const bool g_avx512 = __builtin_cpu_supports("avx512f");
#endif

}  // namespace

void sincos_block(const double* x, double* s, double* c, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (g_avx512) return block_avx512(x, s, c, n);
#endif
  block(x, s, c, n);
}

}  // namespace polydem
