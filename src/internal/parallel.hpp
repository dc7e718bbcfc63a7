#pragma once
// Parallel loop indirection (never installed). The thread count is the
// caller's (OpenMP's current setting); the library never sets it.

#include <cstddef>
#include <future>
#include <system_error>
#include <utility>
#if defined(_OPENMP)
#include <omp.h>
#endif

namespace cager::internal {

/// Calls body(i) for i in [0, n), in parallel with static scheduling so that
/// each i is computed exactly as in a serial loop (deterministic output).
/// With `parallel` false the loop runs on the calling thread (for work too
/// small to pay for waking the threads; the result is the same).
template <typename Body>
void parallel_for(std::ptrdiff_t n, Body&& body, bool parallel = true) {
#pragma omp parallel for schedule(static) if (parallel)
  for (std::ptrdiff_t i = 0; i < n; ++i) body(i);
}

/// Same with dynamic chunks, for uneven work per item.
template <typename Body>
void parallel_for_dynamic(std::ptrdiff_t n, std::ptrdiff_t chunk, Body&& body) {
#pragma omp parallel for schedule(dynamic, 1)
  for (std::ptrdiff_t c = 0; c < (n + chunk - 1) / chunk; ++c) {
    const std::ptrdiff_t end = (c + 1) * chunk < n ? (c + 1) * chunk : n;
    for (std::ptrdiff_t i = c * chunk; i < end; ++i) body(i);
  }
}

/// f() beside the caller's work: on a thread of its own when the caller's
/// OpenMP setting allows more than one thread (that thread's parallel loops
/// take the caller's thread count, not the default), on the caller's thread
/// at get() otherwise, and always when called from inside a parallel region
/// (a caller running encodes on its own threads, whose loops run serially).
/// For a single-threaded stage (an SVD) that would leave cores idle; f's
/// result does not depend on which.
template <typename F>
auto run_beside(F&& f) {
#if defined(_OPENMP)
  const int threads = omp_get_max_threads();
  if (threads > 1 && !omp_in_parallel()) {
    try {
      return std::async(std::launch::async, [threads, f]() mutable {
        omp_set_num_threads(threads);
        return f();
      });
    } catch (const std::system_error&) {
      // No thread to be had (a process limit): the caller's, at get().
    }
  }
#endif
  return std::async(std::launch::deferred, [f = std::forward<F>(f)]() mutable { return f(); });
}

}  // namespace cager::internal
