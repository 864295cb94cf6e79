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
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__)
#include <time.h>
#include <unistd.h>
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

/// Seconds since the kernel started this process, so that a program's own timing holds
/// what came before main too: loading its shared libraries (0.14 s with OpenCV's
/// imgcodecs and the 79 libraries it brought, 0.04 s without). Linux only
/// (/proc/self/stat, to the kernel's clock tick, 10 ms); nullopt elsewhere or when it
/// does not make sense.
inline std::optional<double> secondsSinceExec() {
#if defined(__linux__)
  std::ifstream in("/proc/self/stat");
  const std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto name_end = stat.rfind(')');  // the command's name may hold spaces and parentheses
  if (name_end == std::string::npos) return std::nullopt;
  std::istringstream fields(stat.substr(name_end + 1));
  std::string skip;
  for (int field = 3; field < 22; ++field) fields >> skip;  // state ... itrealvalue
  unsigned long long start_ticks = 0;                       // field 22: starttime, in ticks since boot
  timespec now{};
  const long hz = sysconf(_SC_CLK_TCK);
  if (!(fields >> start_ticks) || hz <= 0 || clock_gettime(CLOCK_BOOTTIME, &now) != 0) return std::nullopt;
  const double since = static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec) -
                       static_cast<double>(start_ticks) / static_cast<double>(hz);
  if (!(since >= 0 && since < 60)) return std::nullopt;  // called long after the start: not what it is for
  return since;
#else
  return std::nullopt;
#endif
}

}  // namespace efio::examples
