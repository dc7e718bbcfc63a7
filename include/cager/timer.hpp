#pragma once
/// \file
/// The one clock behind every stage timing: the library's (StageTimings,
/// HarmonicResult, CageGenTimings, PackPlan) and the CLI's.

#include <chrono>

namespace cager {

using Clock = std::chrono::steady_clock;

/// Milliseconds since `start`.
inline double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

/// Seconds since `start`.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace cager
