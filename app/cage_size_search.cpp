#include "cage_size_search.hpp"

#include "cmd_cage.hpp"
#include "cmd_codec.hpp"

#include <cager/errors.hpp>
#include <cager/noise.hpp>
#include <cager/pipeline.hpp>

#include <fmt/core.h>

#include <chrono>
#include <cstdio>

namespace cager::cli {

std::optional<CageSizeOptions> cage_size_goal(const EncodeCommandOptions& o) {
  const int given = (o.target_linf > 0) + (o.target_l2 > 0) + (o.max_bytes > 0);
  if (given == 0) return std::nullopt;
  if (given > 1) throw InvalidInputError("--target-linf, --target-l2 and --max-bytes: give one of them");
  if (o.cage != "auto")
    throw InvalidInputError("--target-linf, --target-l2 and --max-bytes choose the size of an automatic cage: "
                            "they need --cage auto");
  CageSizeOptions g;
  if (o.target_linf > 0) g = {.goal = CageSizeGoal::linf, .target = o.target_linf};
  else if (o.target_l2 > 0) g = {.goal = CageSizeGoal::l2, .target = o.target_l2};
  else g = {.goal = CageSizeGoal::bytes, .target = o.max_bytes};
  g.min_vertices = o.min_cage_vertices;
  g.max_vertices = o.max_cage_vertices;
  g.start_vertices = o.cage_vertices;
  g.max_trials = o.size_trials;
  return g;
}

CageSizeChoice choose_cage_size(const EncodeCommandOptions& o, const CageSizeOptions& goal, const Mesh& mesh,
                                const Sequence& seq, const GlobalOptions& global, Warnings& warnings,
                                ProgressCallback progress) {
  const bool noisy = o.noise > 0.0;
  const Sequence input = noisy ? add_noise(seq, o.noise, o.seed, o.reference) : Sequence{};
  const Sequence& frames = noisy ? input : seq;
  nlohmann::json trials = nlohmann::json::array();
  const auto evaluate = [&](Index n) {
    const auto start = std::chrono::steady_clock::now();
    CageCommandOptions c;
    c.vertices = n;
    const CageGenResult built = build_auto_cage(mesh, seq, o.reference, false, make_cage_options(c, progress));
    const Mesh cage{built.C, built.CF};
    EncodeOptions e = make_encode_options(o, cage.V.rows(), cage.F.rows(), progress);
    const EncodeResult r = encode(frames, cage.V, cage.F, e);
    CageSizeTrial t;
    t.vertices = cage.V.rows();
    t.l2_mean = r.measures.l2_mean;
    t.linf_max = r.measures.linf_max;
    if (goal.goal == CageSizeGoal::bytes)
      t.bytes = plan_pack(r, mesh.F, cage, frames, e.coordinates, o.reference, o.pack_plan).bytes.size();
    const double ms = ms_since(start);
    trials.push_back({{"target_vertices", n}, {"vertices", t.vertices}, {"l2_mean", t.l2_mean},
                      {"linf_max", t.linf_max}, {"bytes", t.bytes}, {"ms", ms}});
    if (!global.quiet)
      std::fputs(fmt::format("  cage size: {} vertices (target {}): L2 mean {:.3f}%, Linf max {:.3f}%{} ({:.1f} s)\n",
                             t.vertices, n, 100 * t.l2_mean, 100 * t.linf_max,
                             t.bytes > 0 ? fmt::format(", {} bytes", t.bytes) : "", ms / 1000)
                     .c_str(),
                 stderr);
    return t;
  };
  const CageSizeResult found = search_cage_size(evaluate, goal);
  const CageSizeTrial& chosen = found.trials[static_cast<std::size_t>(found.chosen)];
  for (std::size_t i = 0; i < found.trials.size(); ++i) trials[i]["meets"] = found.trials[i].meets;
  const std::string what = goal.goal == CageSizeGoal::bytes ? fmt::format("{:.0f} bytes", goal.target)
                                                            : fmt::format("{:.4g}%", 100 * goal.target);
  if (!global.quiet)
    std::fputs(fmt::format("  cage size: chose {} vertices (target {}) of {} tried; {} {} {}\n", chosen.vertices,
                           chosen.target_vertices, found.trials.size(), to_string(goal.goal),
                           found.met ? "meets" : "misses", what)
                   .c_str(),
               stderr);
  if (!found.met)
    warnings.warn(fmt::format("no automatic cage of {} to {} target vertices tried meets {} {} ({} tried); "
                              "using the closest, {} vertices",
                              goal.min_vertices, goal.max_vertices, to_string(goal.goal), what,
                              found.trials.size(), chosen.vertices));
  CageSizeChoice choice;
  choice.target_vertices = chosen.target_vertices;
  choice.report = {{"goal", to_string(goal.goal)}, {"target", goal.target},
                   {"min_vertices", goal.min_vertices}, {"max_vertices", goal.max_vertices},
                   {"max_trials", goal.max_trials}, {"trials", trials}, {"chosen", found.chosen},
                   {"met", found.met}};
  return choice;
}

}  // namespace cager::cli
