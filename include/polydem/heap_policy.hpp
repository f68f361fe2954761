#pragma once
// The process's heap policy for long runs (docs/performance.md, "Memory").
namespace polydem {

/// Fixes glibc's mmap threshold at its initial 128 KiB. By default glibc raises the
/// threshold to the size of every mmapped block freed; the Verlet rebuilds, membrane
/// builds and schedule updates free blocks of a few hundred KiB each, so after a few of
/// them their successors come from the heap and stay resident when freed: the peak grew
/// with the run's length (40,000 grains: 1002 B/grain after 100 steps, 1035-1039 after
/// 200). Fixed, large transients are mapped and unmapped and the peak stays at ~983
/// B/grain. Called first thing by the `polydem` program and the benchmarks; a no-op
/// where the C library is not glibc.
void use_returning_heap();

}  // namespace polydem
