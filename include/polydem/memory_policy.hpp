#pragma once
// How the program asks the C library for memory (src/memory_policy.cpp).

namespace polydem {

/// Fixes glibc's mmap threshold at 128 KiB, so that every large array (grain and pair
/// arrays, the membrane builder's scratch) is mapped on its own and returned to the
/// system when freed. By default glibc raises the threshold after the first large free,
/// and then the transients of the broadphase and membrane rebuilds stay resident as
/// free heap: 1300 instead of 946 B/grain at 40,000 grains (docs/performance.md,
/// "Memory"). The cost is a few page faults per rebuild. Call once, at program start;
/// a no-op on other C libraries.
void return_large_frees_to_the_system();

}  // namespace polydem
