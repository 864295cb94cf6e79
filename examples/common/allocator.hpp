#pragma once
// The programs' setting of glibc's allocator. Each batch of events read, and each bundle of
// a frame's events, is a vector of a few hundred KB to a few MB, allocated and freed at
// the data's rate; with glibc's defaults such blocks are mapped and unmapped, or trimmed
// off the heap, so every one of them page-faults its memory in afresh (11 % of the CPU
// time of reading a 15 s ECD folder went to page faults). Keeping freed memory in the
// heap makes them reuse it: on that folder efio_run's reading took 8-14 % less time and
// its system time fell by a fifth, for 5 MB more peak memory (docs/performance.md). A
// program that embeds efio can do the same.
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace efio::examples {

inline void keepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // blocks below 32 MB (glibc's most) from the heap, not mmap
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // and the heap trimmed only beyond 256 MB free
#endif
}

}  // namespace efio::examples
