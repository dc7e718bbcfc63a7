// `cager cage`: an automatic reference cage for a mesh or a point cloud.

#include "cmd_cage.hpp"

#include "commands.hpp"
#include "inputs.hpp"

#include <cager/errors.hpp>
#include <cager/io/obj.hpp>
#include <cager/measures/contacts.hpp>
#include <cager/measures/enclosure.hpp>

#include <fmt/core.h>

#include <chrono>
#include <memory>

namespace cager::cli {

CageGenOptions make_cage_options(const CageCommandOptions& o, ProgressCallback progress) {
  CageGenOptions c;
  c.target_vertices = o.vertices;
  c.offset = o.offset;
  c.resolution = o.resolution;
  c.separate_parts = o.separate_parts;
  c.progress = std::move(progress);
  return c;
}

CageGenResult build_auto_cage(const Mesh& mesh, const Sequence& sequence, Index reference,
                              bool all_frames, const CageGenOptions& options) {
  if (all_frames) return build_cage_for_sequence(sequence, mesh.F, reference, options);
  if (sequence.frames() == 0) return build_cage(mesh.V, mesh.F, options);
  check_reference(reference, sequence);
  // One source for the reference: the mesh's doubles when the frame is their
  // float32 rounding (a point cache of them), so that `cage --mesh` and
  // `encode --cage auto` build the same cage.
  if (is_float32_rounding(sequence.frame(reference), mesh.V)) return build_cage(mesh.V, mesh.F, options);
  return build_cage(sequence.frame(reference), mesh.F, options);
}

namespace {

nlohmann::json example_report(const CageByExampleResult& r, const CageByExampleOptions& o) {
  nlohmann::json trace = nlohmann::json::array();
  for (const CageByExampleTrial& t : r.trace)
    trace.push_back({{"vertices", t.vertices},
                     {"l2_mean", t.l2_mean},
                     {"linf_max", t.linf_max},
                     {"frames_invalid", t.frames_invalid},
                     {"frames_broken", t.frames_broken},
                     {"outside_max", t.outside_max},
                     {"self_intersections_max", t.self_intersections_max},
                     {"built", t.built},
                     {"problem", t.problem},
                     {"build_ms", t.build_ms},
                     {"encode_ms", t.encode_ms},
                     {"validity_ms", t.validity_ms}});
  return {{"iterations", o.iterations},
          {"solver", to_string(o.encode.solver)},
          {"gain", o.gain},
          {"power", o.power},
          {"spread", o.spread},
          {"chosen", r.chosen},
          {"trace", trace},
          {"total_ms", r.total_ms}};
}

}  // namespace

CageGenResult build_cage_maybe_by_example(const Mesh& mesh, const Sequence& sequence,
                                          const CageCommandOptions& o, const CageGenOptions& options,
                                          const EncodeOptions& encode, nlohmann::json& example) {
  example = nullptr;
  if (o.no_example || o.all_frames || sequence.frames() == 0)
    return build_auto_cage(mesh, sequence, o.reference, o.all_frames, options);
  check_reference(o.reference, sequence);
  CageByExampleOptions e;
  e.cage = options;
  e.cage.progress = {};
  e.encode = encode;
  e.encode.reference_frame = o.reference;
  e.iterations = o.example_iterations;
  e.gain = o.example_gain;
  e.power = o.example_power;
  e.progress = options.progress;
  // The reference as build_auto_cage takes it (the mesh's doubles when the
  // frame is their float32 rounding).
  const bool exact = is_float32_rounding(sequence.frame(o.reference), mesh.V);
  const Eigen::MatrixXd P = exact ? mesh.V : Eigen::MatrixXd(sequence.frame(o.reference));
  CageByExampleResult r = cage_by_example(P, mesh.F, sequence, e);
  example = example_report(r, e);
  return std::move(r.cage);
}

std::string example_summary(const nlohmann::json& example) {
  if (example.is_null()) return "";
  const nlohmann::json& trace = example["trace"];
  const nlohmann::json& first = trace.front();
  const nlohmann::json& best = trace[example["chosen"].get<std::size_t>()];
  return fmt::format(
      "  caging by example ({} encode, {} rounds, {:.0f} ms): Linf max {:.4g} -> {:.4g}, "
      "L2 mean {:.4g} -> {:.4g}, {} -> {} vertices, invalid frames {} -> {}\n",
      example["solver"].get<std::string>(), trace.size() - 1, example["total_ms"].get<double>(),
      first["linf_max"].get<double>(), best["linf_max"].get<double>(), first["l2_mean"].get<double>(),
      best["l2_mean"].get<double>(), first["vertices"].get<Index>(), best["vertices"].get<Index>(),
      first["frames_invalid"].get<Index>(), best["frames_invalid"].get<Index>());
}

nlohmann::json cage_report(const CageGenResult& r, const CageGenOptions& options) {
  nlohmann::json j;
  j["vertices"] = r.C.rows();
  j["faces"] = r.CF.rows();
  j["target_vertices"] = options.target_vertices;
  j["components"] = r.measures.components;
  j["genus"] = r.measures.genus;
  j["component_genus"] = r.component_genus;
  j["offset"] = r.offset;
  j["offset_absolute"] = r.offset_absolute;
  j["max_vertex_distance"] = r.measures.max_vertex_distance;
  j["resolution"] = options.resolution;
  j["alpha_absolute"] = r.alpha;
  j["diagonal"] = r.diagonal;
  j["separate_parts"] = options.separate_parts;
  j["attempts"] = r.attempts;
  j["wrap_vertices"] = r.wrap_vertices;
  j["cage_volume"] = r.measures.volume;
  j["shape_volume"] = r.measures.shape_volume;
  j["hull_volume"] = r.measures.hull_volume;
  j["volume_ratio"] = r.measures.volume_ratio;
  j["volume_ratio_of"] = r.measures.ratio_to_hull ? "cage/hull" : "cage/shape";
  j["min_winding_number"] = r.enclosed_min_winding_number;
  j["enclosed_points"] = r.enclosed_points;
  j["timings_ms"] = {{"wrap", r.timings.wrap},
                     {"simplify", r.timings.simplify},
                     {"check", r.timings.check},
                     {"total", r.timings.total}};
  return j;
}

nlohmann::json cage_measures_json(const CageMeasures& m) {
  return {{"vertices", m.vertices},
          {"faces", m.faces},
          {"components", m.components},
          {"genus", m.genus},
          {"cage_volume", m.volume},
          {"shape_volume", m.shape_volume},
          {"hull_volume", m.hull_volume},
          {"volume_ratio", m.volume_ratio},
          {"volume_ratio_of", m.ratio_to_hull ? "cage/hull" : "cage/shape"},
          {"points_outside", m.points_outside},
          {"min_winding_number", m.min_winding_number},
          {"max_vertex_distance", m.max_vertex_distance},
          {"far_volume_fraction", m.far_volume_fraction}};
}

namespace {

/// The run's other stages, when the report has them (cager cage; not encode --cage auto).
std::string cage_time_tail(const nlohmann::json& t) {
  if (!t.contains("read")) return "";
  std::string s = fmt::format(" (read {:.0f} ms", t["read"].get<double>());
  if (t.contains("compare")) s += fmt::format(", compare {:.0f}", t["compare"].get<double>());
  if (t.contains("write")) s += fmt::format(", write {:.0f}", t["write"].get<double>());
  return s + ")";
}

}  // namespace

namespace {

/// report.json's "contacts" of `cager cage --frames`: where the shape touches
/// itself and the frames pull it apart (measures/contacts.hpp), per region,
/// with how many of its pairs the cage (C, CF) fails to pass between (their
/// midpoint inside it). Distances are fractions of the diagonal.
nlohmann::json contacts_json(const ContactResult& c, const ContactOptions& o, MatrixCRef P, MatrixCRef C,
                             IndexMatrixCRef CF) {
  Eigen::MatrixXd mid(static_cast<Index>(c.pairs.size()), 3);
  for (std::size_t k = 0; k < c.pairs.size(); ++k)
    mid.row(static_cast<Index>(k)) = 0.5 * (P.row(c.pairs[k].i) + P.row(c.pairs[k].j));
  const Eigen::VectorXd w = winding_numbers(C, CF, mid);
  std::vector<Index> bridged(c.regions.size(), 0);
  for (std::size_t k = 0; k < c.pairs.size(); ++k)
    if (w(static_cast<Index>(k)) > 0.5) ++bridged[static_cast<std::size_t>(c.region_of_pair[k])];
  const double d = c.diagonal > 0 ? c.diagonal : 1.0;
  nlohmann::json regions = nlohmann::json::array();
  for (std::size_t r = 0; r < c.regions.size(); ++r) {
    const ContactRegion& g = c.regions[r];
    regions.push_back({{"pairs", g.pairs},
                       {"points", g.points},
                       {"closest", g.closest / d},
                       {"widest", {{"i", g.widest.i}, {"j", g.widest.j}, {"rest", g.widest.rest / d},
                                   {"apart", g.widest.widest / d}, {"frame", g.widest.frame}}},
                       {"inside_cage", bridged[r]}});
  }
  Index inside = 0;
  for (const Index b : bridged) inside += b;
  return {{"near", o.near}, {"apart", o.apart}, {"air", o.air}, {"region", o.region},
          {"close_pairs", c.close_pairs}, {"moving_apart", c.moving_apart},
          {"pairs", c.pairs.size()}, {"inside_cage", inside}, {"regions", regions}};
}

std::string contacts_summary(const nlohmann::json& c) {
  if (c.is_null()) return "";
  if (c["regions"].empty())
    return fmt::format("  contacts: none (no points within {:.3g}% of the diagonal, with air between, that the "
                       "frames pull {:.3g}% farther apart)\n",
                       100.0 * c["near"].get<double>(), 100.0 * c["apart"].get<double>());
  const auto& w = c["regions"][0]["widest"];
  return fmt::format("  contacts: {} place(s) where the shape touches itself and the frames pull it apart ({} pairs, "
                     "the cage passes between {} of them); widest: points {} and {}, {:.2f}% of the diagonal apart "
                     "at the reference, {:.2f}% at frame {}: expect the largest errors there\n",
                     c["regions"].size(), c["pairs"].get<Index>(),
                     c["pairs"].get<Index>() - c["inside_cage"].get<Index>(), w["i"].get<Index>(),
                     w["j"].get<Index>(), 100.0 * w["rest"].get<double>(), 100.0 * w["apart"].get<double>(),
                     w["frame"].get<Index>());
}

}  // namespace

std::string cage_summary(const nlohmann::json& j) {
  return fmt::format(
      "  cage: {} vertices, {} faces, {} component(s), genus {}\n"
      "  offset {:.4g} of the diagonal ({} attempt(s)), farthest vertex {:.4g} of the diagonal\n"
      "  volume ratio {:.4g} ({}); all {} points inside (min winding number {:.4f})\n"
      "  time: wrap {:.0f} ms, simplify {:.0f} ms, check {:.0f} ms; total {:.0f} ms{}\n",
      j["vertices"].get<Index>(), j["faces"].get<Index>(), j["components"].get<Index>(),
      j["genus"].get<Index>(), j["offset"].get<double>(), j["attempts"].get<int>(),
      j["max_vertex_distance"].get<double>(), j["volume_ratio"].get<double>(),
      j["volume_ratio_of"].get<std::string>(), j["enclosed_points"].get<Index>(),
      j["min_winding_number"].get<double>(), j["timings_ms"]["wrap"].get<double>(),
      j["timings_ms"]["simplify"].get<double>(), j["timings_ms"]["check"].get<double>(),
      j["timings_ms"]["total"].get<double>(), cage_time_tail(j["timings_ms"]));
}

nlohmann::json run_cage(const CageCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  RunClock clock(global);
  if (o.all_frames && o.frames.empty()) throw InvalidInputError("--all-frames needs --frames");
  if (o.frames.empty() && o.reference != 0) throw InvalidInputError("--reference needs --frames");
  const Mesh mesh = clock.stage("read", [&] { return read_mesh(o.mesh); });
  Sequence seq;
  if (!o.frames.empty()) {
    seq = clock.stage("read", [&] { return read_frames_for(o.frames, mesh, o.mesh); });
    check_reference(o.reference, seq);
  }
  // Both outputs checked before the (long) build and moved into place together.
  std::string report_path = o.report;
  if (report_path.empty()) {
    report_path = o.out;
    if (report_path.size() > 4 && report_path.substr(report_path.size() - 4) == ".obj")
      report_path.resize(report_path.size() - 4);
    report_path += ".json";
  }
  OutputSet outputs;
  Warnings warnings(global);
  const std::string cage_out = stage_obj_output(outputs, o.out, "-o");
  const std::string report_out = outputs.stage(report_path);
  warn_unremovable(outputs, warnings);

  const CageGenOptions options = make_cage_options(o, clock.progress());
  EncodeOptions encode = lsq_encode_options();
  encode.solver = parse_solver(o.example_solver);
  nlohmann::json example;
  const CageGenResult result = clock.stage(
      "build", [&] { return build_cage_maybe_by_example(mesh, seq, o, options, encode, example); });
  nlohmann::json report = cage_report(result, options);
  report["example"] = example;
  report["mesh"] = o.mesh;
  report["points"] = mesh.V.rows();
  report["input_faces"] = mesh.F.rows();
  report["all_frames"] = o.all_frames;
  if (!o.frames.empty()) report["frames"] = o.frames;
  report["reference"] = o.reference;
  report["cage"] = o.out;
  if (seq.frames() > 0) {
    const ContactOptions co;
    const Eigen::MatrixXd P = seq.frame(o.reference);
    report["contacts"] = clock.stage("contacts", [&] {
      return contacts_json(find_contacts(P, mesh.F, seq.X, co), co, P, result.C, result.CF);
    });
  }
  if (!o.compare.empty()) {
    // Both cages measured the same way, against the same points.
    const Mesh other = clock.stage("read", [&] { return read_obj(o.compare); });
    const Eigen::MatrixXd P = seq.frames() > 0 ? Eigen::MatrixXd(seq.frame(o.reference)) : mesh.V;
    clock.stage("compare", [&] {
      report["measures"] = cage_measures_json(measure_cage(result.C, result.CF, P, mesh.F));
      report["compare"] = cage_measures_json(measure_cage(other.V, other.F, P, mesh.F));
    });
    report["compare"]["cage"] = o.compare;
  }
  clock.stage("write", [&] {
    write_obj(cage_out, result.C, result.CF,
              fmt::format("cager automatic cage of {}: {} vertices, offset {:.4g} of the diagonal",
                          o.mesh, result.C.rows(), result.offset));
  });
  // The builder's own stages (wrap, simplify, check) beside the run's, whose
  // stages and "other" add up to the wall time.
  report["timings_ms"]["build"] = report["timings_ms"]["total"];
  report["timings_ms"].update(clock.json());
  write_json(report_out, report);
  outputs.commit();
  std::string text = "cager cage\n" + cage_summary(report) + example_summary(example) +
                     contacts_summary(report.contains("contacts") ? report["contacts"] : nlohmann::json());
  if (report.contains("compare")) {
    const auto line = [](const std::string& name, const nlohmann::json& c) {
      return fmt::format("  {:<40} {:>5} vertices, {} component(s), genus {}, volume ratio {:.4g}, "
                         "far volume {:.3g}, {} points outside\n",
                         name, c["vertices"].get<Index>(), c["components"].get<Index>(),
                         c["genus"].get<Index>(), c["volume_ratio"].get<double>(),
                         c["far_volume_fraction"].get<double>(), c["points_outside"].get<Index>());
    };
    text += line(o.out, report["measures"]) + line(o.compare, report["compare"]);
  }
  say(global, text + "  wrote " + o.out + " and " + report_path + "\n");
  return report;
}

void add_cage_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<CageCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "cage",
      "Build a reference cage automatically: an enclosing offset surface (alpha wrap) simplified "
      "by quadric edge collapse, checked closed, manifold, outward, free of self-intersections "
      "and enclosing every point");
  cmd->add_option("--mesh", o->mesh, "Reference mesh or point cloud (OBJ; holes, parts and non-manifold bits are fine)")
      ->required();
  cmd->add_option("-o,--out", o->out, "Cage to write (OBJ)")->required();
  cmd->add_option("--vertices", o->vertices, "Target vertex count (about)")
      ->capture_default_str()
      ->check(positive_number());
  cmd->add_option("--offset", o->offset, "First offset, a fraction of the bounding-box diagonal (grown until the cage passes its checks)")
      ->capture_default_str()
      ->check(positive_number());
  cmd->add_option("--resolution", o->resolution, "Wrap resolution R: gaps narrower than diagonal / R are bridged")
      ->capture_default_str()
      ->check(positive_number());
  cmd->add_flag("--separate-parts", o->separate_parts, "Keep the input's separate parts in separate shells where their offsets do not overlap");
  cmd->add_option("--frames", o->frames, "Animation (.pc2, .mdd, OBJ directory or glob): the reference frame's points are enclosed, and the cage is refined where the animation's encode errs (caging by example; --no-example: not)");
  cmd->add_flag("--all-frames", o->all_frames, "Enclose every frame rigidly placed at the reference (needs --frames; "
                "builds the plain cage, not by example)");
  cmd->add_flag("--no-example", o->no_example, "With --frames: the plain automatic cage of the reference frame, "
                "not refined for the animation (caging by example)");
  cmd->add_option("--example-iterations", o->example_iterations, "Caging by example: refinement rounds")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--example-gain", o->example_gain, "Caging by example: importance added per round where the error is largest")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--example-power", o->example_power, "Caging by example: exponent of the normalised error in the importance")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--example-solver", o->example_solver, "Caging by example: the encode (unregularized) that measures each cage "
                  "(maxvol, rect-maxvol, lsq, lawson)")
      ->capture_default_str();
  cmd->add_option("--reference", o->reference, "Reference frame (with --frames)")->capture_default_str();
  cmd->add_option("--report", o->report, "JSON report (default: the cage path with .json)");
  cmd->add_option("--compare", o->compare, "Another cage of the same shape (OBJ) to measure beside the new one");
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_cage(*o, global); });
}

}  // namespace cager::cli
