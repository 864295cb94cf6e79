#pragma once
// How efio's programs set up their process: glibc's allocator and OpenCV's threads.
//
// The allocator. Each batch of events read, and each bundle of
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

#include <opencv2/core/utility.hpp>

namespace efio::examples {

inline void keepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);   // blocks below 32 MB (glibc's most) from the heap, not mmap
  mallopt(M_TRIM_THRESHOLD, 256 << 20);  // and the heap trimmed only beyond 256 MB free
#endif
}

/// The allocator as above, and no OpenCV worker threads: its TBB workers would split each
/// KLT call and spin between calls, more CPU for no gain on these small images, and not
/// the one thread a run asks for (efio_run single-threaded: wall 4.32 -> 3.75 s, user time
/// 4.75 -> 3.47 s on a 15 s sequence). The programs that run several estimators at once
/// (efio_suite's jobs) get their parallelism from their own threads.
inline void setUpProcess() {
  keepFreedMemory();
  cv::setNumThreads(0);
}

}  // namespace efio::examples
