// The size search: bracket by doubling or halving from the start until one
// tried size meets the goal and one misses it, then bisect between them. For
// an error target meeting gets easier as the cage grows, for a byte budget
// harder; the same loop serves both with the direction flipped. The choice is
// made over every trial, not only the bracket's ends.

#include <cager/cagegen/cage_size.hpp>
#include <cager/errors.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string>

namespace cager {

std::string to_string(CageSizeGoal goal) {
  switch (goal) {
    case CageSizeGoal::linf: return "linf";
    case CageSizeGoal::l2: return "l2";
    case CageSizeGoal::bytes: return "bytes";
  }
  return "?";
}

namespace {

bool meets_goal(const CageSizeTrial& t, const CageSizeOptions& o) {
  switch (o.goal) {
    case CageSizeGoal::linf: return t.linf_max <= o.target;
    case CageSizeGoal::l2: return t.l2_mean <= o.target;
    case CageSizeGoal::bytes: return static_cast<double>(t.bytes) <= o.target;
  }
  return false;
}

// The measure a missed goal is judged by (lower is closer).
double shortfall(const CageSizeTrial& t, const CageSizeOptions& o) {
  switch (o.goal) {
    case CageSizeGoal::linf: return t.linf_max;
    case CageSizeGoal::l2: return t.l2_mean;
    case CageSizeGoal::bytes: return static_cast<double>(t.bytes);
  }
  return 0.0;
}

void check_options(const CageSizeOptions& o) {
  if (o.min_vertices < 4 || o.max_vertices < o.min_vertices)
    throw InvalidInputError("cage size search: the range must satisfy 4 <= min <= max (got " +
                            std::to_string(o.min_vertices) + " to " + std::to_string(o.max_vertices) + ")");
  if (!(o.target > 0.0 && std::isfinite(o.target)))
    throw InvalidInputError("cage size search: the target must be finite and > 0");
  if (o.max_trials < 1) throw InvalidInputError("cage size search: at least one trial is needed");
  if (!(o.resolution >= 0.0 && o.resolution < 1.0))
    throw InvalidInputError("cage size search: the resolution must be in [0, 1)");
}

}  // namespace

bool cage_size_prefers(const CageSizeTrial& a, const CageSizeTrial& b, const CageSizeOptions& o) {
  if (a.meets != b.meets) return a.meets;
  if (!a.meets) return shortfall(a, o) < shortfall(b, o);
  if (o.goal == CageSizeGoal::bytes) {
    if (a.linf_max != b.linf_max) return a.linf_max < b.linf_max;
    return a.bytes < b.bytes;
  }
  if (a.vertices != b.vertices) return a.vertices < b.vertices;
  return a.linf_max < b.linf_max;
}

CageSizeResult search_cage_size(const CageSizeEvaluator& evaluate, const CageSizeOptions& o) {
  check_options(o);
  CageSizeResult result;
  std::map<Index, bool> tried;  // target count -> meets
  const auto budget_left = [&] { return static_cast<int>(result.trials.size()) < o.max_trials; };
  const auto try_size = [&](Index n) {
    if (const auto it = tried.find(n); it != tried.end()) return it->second;
    CageSizeTrial t = evaluate(n);
    t.target_vertices = n;
    t.meets = meets_goal(t, o);
    result.trials.push_back(t);
    tried[n] = t.meets;
    return t.meets;
  };
  // Meeting the goal gets easier with size for an error target.
  const bool easier_when_larger = o.goal != CageSizeGoal::bytes;
  std::optional<Index> good, bad;
  Index n = std::clamp(o.start_vertices, o.min_vertices, o.max_vertices);
  while (budget_left()) {
    const bool ok = try_size(n);
    (ok ? good : bad) = n;
    if (good && bad) break;
    const bool up = easier_when_larger ? !ok : ok;
    const Index next = up ? std::min(o.max_vertices, 2 * n) : std::max(o.min_vertices, n / 2);
    if (next == n) break;  // the end of the range
    n = next;
  }
  while (good && bad && budget_left()) {
    const Index lo = std::min(*good, *bad), hi = std::max(*good, *bad);
    const double width = std::max(1.0, o.resolution * static_cast<double>(hi));
    if (static_cast<double>(hi - lo) <= width) break;
    const Index mid = lo + (hi - lo) / 2;
    (try_size(mid) ? good : bad) = mid;
  }
  result.chosen = 0;
  for (std::size_t i = 1; i < result.trials.size(); ++i)
    if (cage_size_prefers(result.trials[i], result.trials[static_cast<std::size_t>(result.chosen)], o))
      result.chosen = static_cast<Index>(i);
  result.met = result.trials[static_cast<std::size_t>(result.chosen)].meets;
  return result;
}

}  // namespace cager
