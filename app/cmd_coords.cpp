// `cager coords`: compute a coordinate system's weight matrix and summarise it.

#include "commands.hpp"
#include "inputs.hpp"

#include <cager/coordinates/coordinates.hpp>
#include <cager/errors.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/measures/measures.hpp>
#include <cager/selection/maxvol.hpp>

#include <fmt/core.h>

#include <memory>

namespace cager::cli {

struct CoordsCommandOptions {
  std::string mesh, cage, out, coords = "mvc";
  int hc_resolution = CoordinatesOptions{}.harmonic.resolution;
  std::string json;
};

void run_coords(const CoordsCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  RunClock clock(global);
  const Mesh mesh = clock.stage("read", [&] { return read_mesh(o.mesh); });
  const Mesh cage = clock.stage("read", [&] { return read_cage(o.cage); });
  CoordsChoice c = parse_coords(o.coords, o.hc_resolution);
  if (c.weights) throw InvalidInputError("--coords: give a coordinate system (mvc, green, harmonic), not a weights file");
  const Index m = unknown_count(c.options.system, cage.V.rows(), cage.F.rows());
  if (mesh.V.rows() < m)
    throw InvalidInputError(fmt::format("{}: {} points, fewer than the {} unknowns of {} with {} coordinates "
                                        "(the conditioning needs at least as many)",
                                        o.mesh, mesh.V.rows(), m, o.cage, o.coords));
  // Both outputs checked before the work and moved into place together.
  if (o.out.size() < 4 || o.out.substr(o.out.size() - 4) != ".npy")
    throw InvalidInputError("-o " + o.out + ": the weights are written as NumPy: the name must end in .npy");
  OutputSet outputs;
  Warnings warnings(global);
  const std::string out = outputs.stage(o.out);
  const std::string json = o.json.empty() ? "" : outputs.stage(o.json);
  warn_unremovable(outputs, warnings);
  c.options.progress = clock.progress();
  const Eigen::MatrixXd W =
      clock.stage("coordinates", [&] { return compute_coordinates(cage.V, cage.F, mesh.V, c.options); });
  const Index nv = cage.V.rows();
  const double diag = bounding_box_diagonal(mesh.V);
  const double row_sum = (W.leftCols(nv).rowwise().sum().array() - 1.0).abs().maxCoeff();
  const Eigen::MatrixXd U = cage_unknowns(c.options.system, cage.V, cage.F);
  const double precision = (W * U - mesh.V).rowwise().norm().maxCoeff() / diag;
  MaxVolResult mv = clock.stage("maxvol selection", [&] {
    return maxvol(W, {.delta = MaxVolOptions{}.delta,
                   .max_iterations = 0,
                   .keep_coefficients = true,
                   .progress = clock.progress()});
  });
  const Conditioning cond = clock.stage("conditioning", [&] {
    return conditioning(W, mv.rows, {.sv_WH = {}, .B = std::move(mv.coefficients), .sv_W_through = {}});  // reuses MaxVol's B
  });
  clock.stage("write", [&] { write_npy(out, W); });
  nlohmann::json j = {{"coords", o.coords}, {"rows", W.rows()}, {"cols", W.cols()},
                      {"time_ms", clock.ms("coordinates")}, {"row_sum_error", row_sum},
                      {"linear_precision_error", precision}, {"min_entry", W.minCoeff()},
                      {"cond_F", cond.cond_W}, {"cond_FtF", cond.cond_WtW}, {"cond_FH", cond.cond_WH},
                      {"maxvol_iterations", mv.iterations}};
  j["timings_ms"] = clock.json();
  if (!json.empty()) write_json(json, j);
  outputs.commit();
  say(global, fmt::format("cager coords ({})\n  F is {} by {} ({} unknowns), computed in {:.0f} ms, written to {}\n"
                          "  row-sum error {:.2e} (vertex part), linear precision error {:.2e} of the diagonal, min entry {:.3g}\n"
                          "  cond(F) {:.4g}, cond(F^T F) {:.4g}, cond(F_H) {:.4g} after {} MaxVol swaps\n"
                          "  time: {}\n",
                          o.coords, W.rows(), W.cols(), W.cols(), clock.ms("coordinates"), o.out, row_sum,
                          precision, W.minCoeff(), cond.cond_W, cond.cond_WtW, cond.cond_WH, mv.iterations,
                          clock.line()));
}

void add_coords_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<CoordsCommandOptions>();
  CLI::App* cmd = app.add_subcommand("coords", "Write a coordinate system's weight matrix (.npy) and summarise it");
  cmd->add_option("--mesh", o->mesh, "Points to encode (OBJ)")->required();
  cmd->add_option("--cage", o->cage, "Cage (OBJ)")->required();
  cmd->add_option("--coords", o->coords, "mvc, green or harmonic")->capture_default_str();
  cmd->add_option("--hc-resolution", o->hc_resolution, "Harmonic coordinates grid resolution")->capture_default_str();
  cmd->add_option("-o,--out", o->out, "Output weights W.npy (#points by unknowns)")->required();
  cmd->add_option("--json", o->json, "Also write the summary as JSON");
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_coords(*o, global); });
}

}  // namespace cager::cli
