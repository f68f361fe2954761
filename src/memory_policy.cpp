#include "polydem/memory_policy.hpp"

#include <cstdlib>  // defines __GLIBC__ (through <features.h>) on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace polydem {

void return_large_frees_to_the_system() {
#if defined(__GLIBC__)
  // Setting M_MMAP_THRESHOLD explicitly also turns off its dynamic adjustment.
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
}

}  // namespace polydem
