#pragma once
// The one way library stages report progress and honour cancellation
// (never installed).

#include <cager/errors.hpp>
#include <cager/types.hpp>

#include <string>
#include <string_view>

namespace cager::internal {

/// Reports `fraction` (0 to 1) of `stage` to `progress` when it is set; when
/// the callback returns false, throws Cancelled("<who>: cancelled"), `who`
/// naming the function that stops (the stage itself when empty).
inline void report_progress(const ProgressCallback& progress, std::string_view stage, double fraction,
                            std::string_view who = {}) {
  if (progress && !progress(stage, fraction))
    throw Cancelled(std::string(who.empty() ? stage : who) + ": cancelled");
}

}  // namespace cager::internal
