#include "polydem/heap_policy.hpp"

#include <cstdlib>  // defines __GLIBC__ (via <features.h>) on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace polydem {

void use_returning_heap() {
#if defined(__GLIBC__)
  // Setting it at all switches glibc's dynamic adjustment off (mallopt(3)).
  mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
}

}  // namespace polydem
