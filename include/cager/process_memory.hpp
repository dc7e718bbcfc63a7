#pragma once
/// \file
/// The memory settings the `cager` program runs with, for other programs
/// built on the library (the benchmarks call it too, so that they measure
/// what the program does). Call it first thing in main().
///
/// Fresh memory is expensive on virtual machines: a page fault for every
/// 4 KiB, at 10 to 20 us apiece under some hypervisors (about 4 ms per MiB on
/// the benchmark machine, a third of the whole encode of horse-gallop), and
/// the pipeline allocates matrices of tens of MiB stage after stage. Two
/// process settings, so they belong to the program, not to the library:
/// - glibc's transparent huge pages for malloc (tunable glibc.malloc.hugetlb,
///   read only at start-up, so the program re-executes itself once with it
///   set, unless GLIBC_TUNABLES is already the user's): one fault per 2 MiB;
/// - mmap and trim thresholds at their maximum, so that blocks freed by one
///   stage are reused by the next instead of going back to the system.

#include <cstdlib>

#include <malloc.h>
#include <unistd.h>

namespace cager {

/// Sets both (glibc, Linux); `argv` is main()'s, for the one re-execution.
inline void tune_process_memory(char** argv) {
  if (std::getenv("GLIBC_TUNABLES") == nullptr && ::access("/proc/self/exe", X_OK) == 0) {
    ::setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
    ::execv("/proc/self/exe", argv);  // returns only on failure: carry on as we are
  }
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace cager
