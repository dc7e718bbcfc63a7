#pragma once
/// \file
/// Choosing the size of an automatic cage from what the encoding must reach:
/// the smallest cage whose encoding meets an error target (Linf max or mean
/// L2, fractions of the diagonal), or the most accurate one whose packed file
/// fits a byte budget.
///
/// The search runs over the builder's target vertex count
/// (CageGenOptions::target_vertices). Errors fall and bytes grow with the
/// cage's size, though not strictly (the builder's simplification and the fit
/// are not monotone in the count): the search brackets the boundary by
/// doubling or halving from a start, then bisects it, and chooses among
/// every size it tried, so a non-monotone step costs at most a choice a
/// little off the true boundary, never one that misses the goal when a tried
/// size met it.
///
/// What a size gives is the caller's: a callback builds the cage, encodes and
/// (for a byte budget) packs. That keeps the search apart from the
/// encoder's options and the file format, and lets the tests drive it with
/// any function. It lives with the cage builder, whose target count it
/// searches; the core library does not depend on either.

#include <cager/types.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace cager {

enum class CageSizeGoal {
  linf,   ///< smallest cage with Linf max <= target
  l2,     ///< smallest cage with mean L2 <= target
  bytes,  ///< most accurate cage (lowest Linf max) with packed bytes <= target
};

std::string to_string(CageSizeGoal goal);

/// What one size gave. The callback fills `vertices`, the errors and (for a
/// byte budget) `bytes`; the search fills the rest.
struct CageSizeTrial {
  Index target_vertices = 0;  ///< asked of the builder
  Index vertices = 0;         ///< of the cage built
  double l2_mean = 0;         ///< fraction of the diagonal
  double linf_max = 0;        ///< fraction of the diagonal
  std::size_t bytes = 0;      ///< packed size (0 when not measured)
  bool meets = false;         ///< meets the goal
};

struct CageSizeOptions {
  CageSizeGoal goal = CageSizeGoal::linf;
  /// Linf/L2: the error to reach (fraction of the diagonal, > 0); bytes: the budget.
  double target = 0;
  /// Range of the builder's target count searched (4 <= min <= max).
  Index min_vertices = 50;
  Index max_vertices = 2000;
  /// First size tried (clamped to the range).
  Index start_vertices = 400;
  /// Sizes tried at most (each is a cage build and an encode).
  int max_trials = 8;
  /// Bisection stops when the bracket is narrower than this fraction of its
  /// upper end (or one vertex).
  double resolution = 0.1;
};

struct CageSizeResult {
  std::vector<CageSizeTrial> trials;  ///< in the order tried
  Index chosen = -1;                  ///< index into trials
  /// The chosen trial meets the goal. When no tried size does, the choice is
  /// the closest: the most accurate for an error target, the smallest file
  /// for a budget.
  bool met = false;
};

/// Evaluates one target vertex count: builds, encodes, measures.
using CageSizeEvaluator = std::function<CageSizeTrial(Index target_vertices)>;

/// Whether trial `a` is a better choice than `b` for the goal: meeting it
/// first; then, among those that meet it, fewer cage vertices for an error
/// target and lower Linf max for a budget; among those that miss it, the
/// lower error (or the smaller file).
bool cage_size_prefers(const CageSizeTrial& a, const CageSizeTrial& b, const CageSizeOptions& options);

/// Searches the target vertex count (see the file comment). Calls `evaluate`
/// at most `max_trials` times, never twice for one count.
/// Throws InvalidInputError on a bad range, target or trial budget.
CageSizeResult search_cage_size(const CageSizeEvaluator& evaluate, const CageSizeOptions& options);

}  // namespace cager
