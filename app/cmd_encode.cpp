#include "cmd_encode.hpp"

#include "cmd_codec.hpp"
#include "cmd_report.hpp"
#ifdef CAGER_WITH_CAGEGEN
#include "cage_size_search.hpp"
#include "cmd_cage.hpp"
#endif
#include "commands.hpp"
#include "inputs.hpp"
#include "quality.hpp"
#include "report.hpp"
#include "study.hpp"

#include <cager/errors.hpp>
#include <cager/noise.hpp>
#include <cager/io/encode_folder.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include <Eigen/Sparse>
#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <memory>

namespace cager::cli {

EncodeOptions make_encode_options(const EncodeCommandOptions& o, Index cage_vertices,
                                  Index cage_faces, ProgressCallback progress) {
  EncodeOptions e;
  CoordsChoice coords = parse_coords(o.coords, o.hc_resolution);
  e.coordinates = coords.options;
  e.weights = std::move(coords.weights);
  e.solver = parse_solver(o.solver);
  e.reference_frame = o.reference;
  e.maxvol.delta = o.delta;
  e.rect_maxvol.rows = o.rows;
  e.rect_maxvol.maxvol.delta = o.delta;
  e.compute_measures = o.measures != "none";
  e.compute_validity = o.measures == "all";
  e.lawson.iterations = o.lawson_iterations;
  e.enclose.enabled = o.enclose;
  e.enclose.margin = o.enclose_margin;
  e.enclose.rounds = o.enclose_rounds;
  e.untangle.enabled = o.untangle;
  e.untangle.rounds = o.untangle_rounds;
  e.untangle.stiffness = o.untangle_stiffness;
  e.untangle.max_change = o.untangle_max_change;
  // --measures none is the frame pass alone (a long capture at the speed of
  // reading it): the corrections' two passes only when asked.
  e.corrections.linf = o.correct_linf.value_or(o.measures == "none" ? 0.0 : kDefaultCorrectLinf);
  e.corrections.max_nonzeros = o.correct_nonzeros;
  e.corrections.max_points = o.correct_points;
  e.corrections.rounds = o.correct_rounds;
  e.corrections.radius = o.correct_radius;
  e.lawson.exponent = o.lawson_exponent;
  e.lawson.frame_norm = parse_frame_norm(o.lawson_norm);
  e.lawson.rms_budget = o.lawson_budget;
  e.inversion.regularization = parse_regularization(o.reg);
  e.inversion.spectrum = o.spectrum;
  e.inversion.spectrum_tau = o.spectrum_tau;
  e.inversion.lambda = o.lambda;
  e.inversion.mu = o.mu;
  if (o.term.size() > 4 && o.term.substr(o.term.size() - 4) == ".npy") {
    const Eigen::MatrixXd D = read_npy(o.term);
    if (!D.allFinite())
      throw InvalidInputError("--term " + o.term + ": the term matrix D has NaN or infinite entries");
    const Index m = unknown_count(e.coordinates.system, cage_vertices, cage_faces);
    if (D.cols() != m)
      throw InvalidInputError(o.term + ": the term matrix D has " + std::to_string(D.cols()) +
                              " columns, expected one per cage unknown (" + std::to_string(m) + ")");
    RegularizationTerm t;
    t.D = D.sparseView();
    t.name = o.term;
    if (!o.target.empty()) {
      t.d = read_npy(o.target);
      if (!t.d.allFinite())
        throw InvalidInputError("--target " + o.target + ": the target d has NaN or infinite entries");
      if (t.d.rows() != D.rows() || t.d.cols() != 3)
        throw InvalidInputError(o.target + ": the target d must be " + std::to_string(D.rows()) +
                                " by 3 (one row per row of D)");
    }
    e.user_term = std::move(t);
  } else {
    if (!o.target.empty())
      throw InvalidInputError("--target is only used with a user term (--term D.npy)");
    e.term = parse_term_kind(o.term);
    e.local_rigid.neighbours = o.term_neighbours;
  }
  e.progress = std::move(progress);
  return e;
}

nlohmann::json noise_report(const EncodeResult& result, const Sequence& clean, const Mesh& cage,
                            double sigma, unsigned seed, Index reference) {
  const SequenceMeasures c =
      measure_sequence(result.W, result.cages, clean.X, cage.V, cage.F, clean.frame(reference));
  const SequenceMeasures& n = result.measures;
  return {{"sigma", sigma}, {"seed", seed},
          {"linf_max_clean_input", c.linf_max}, {"linf_max_noisy_input", n.linf_max},
          {"linf_mean_clean_input", c.linf_mean}, {"linf_mean_noisy_input", n.linf_mean},
          {"l2_mean_clean_input", c.l2_mean}, {"l2_mean_noisy_input", n.l2_mean},
          {"l2_max_clean_input", c.l2_max}, {"l2_max_noisy_input", n.l2_max}};
}

namespace {

/// The inputs of an encode, read and checked.
struct EncodeInputs {
  std::string mesh_path;  // --mesh, or the glTF --frames that carries the triangles
  Mesh mesh;
  Sequence seq;
  bool exact_reference = false;
  Mesh cage;
  nlohmann::json auto_cage;  // the cage builder's report under --cage auto
  nlohmann::json cage_size;  // the size search under --target-linf, --target-l2, --max-bytes
};

// `global` and `warnings` serve the automatic cage only (CAGER_WITH_CAGEGEN).
EncodeInputs read_encode_inputs(const EncodeCommandOptions& o, RunClock& clock,
                                [[maybe_unused]] const GlobalOptions& global,
                                [[maybe_unused]] Warnings& warnings) {
  if (!o.gltf.empty() && !is_gltf_path(o.gltf))
    throw InvalidInputError("--gltf " + o.gltf + ": the name must end in .gltf or .glb");
  // A glTF animation carries its triangles: --mesh may then be left out.
  const SequenceReadOptions read{.gltf_fps = o.fps};
  if (o.mesh.empty() && !is_gltf_path(o.frames))
    throw InvalidInputError("--mesh is required unless --frames is a glTF file (.gltf, .glb)");
  EncodeInputs in;
  in.mesh_path = o.mesh.empty() ? o.frames : o.mesh;
  in.mesh = clock.stage("read", [&] { return read_mesh(in.mesh_path); });
  in.seq = clock.stage("read", [&] { return read_frames_for(o.frames, in.mesh, in.mesh_path, read); });
  check_reference(o.reference, in.seq);
  // One source for the reference: the mesh's doubles when the frame is their
  // float32 rounding, as `cage --mesh` and `decode` use them.
  in.exact_reference = use_exact_reference(in.seq, in.mesh.V, o.reference);
  // `--cage auto`: build the reference cage from the reference frame.
  if (o.cage == "auto") {
#ifdef CAGER_WITH_CAGEGEN
    CageCommandOptions c;
    c.vertices = o.cage_vertices;
    // --target-linf, --target-l2, --max-bytes: the size is searched first.
    if (const std::optional<CageSizeOptions> goal = cage_size_goal(o)) {
      CageSizeChoice choice = clock.stage(
          "cage size", [&] { return choose_cage_size(o, *goal, in.mesh, in.seq, global, warnings, clock.progress()); });
      c.vertices = choice.target_vertices;
      in.cage_size = std::move(choice.report);
    }
    const CageGenOptions copt = make_cage_options(c, clock.progress());
    // Caging by example measures each cage with this encode's coordinates,
    // by full least squares unregularized (as `cager cage` does); user weights belong to one cage, so they leave it out.
    CoordsChoice coords = parse_coords(o.coords, o.hc_resolution);
    c.no_example = o.cage_no_example || coords.weights.has_value();
    c.example_iterations = o.cage_example_iterations;
    c.reference = o.reference;
    EncodeOptions measure = lsq_encode_options();  // as `cager cage` measures
    measure.coordinates = coords.options;
    nlohmann::json example;
    const CageGenResult built = clock.stage(
        "cage", [&] { return build_cage_maybe_by_example(in.mesh, in.seq, c, copt, measure, example); });
    in.cage = {built.C, built.CF};
    in.auto_cage = cage_report(built, copt);
    in.auto_cage["example"] = example;
#else
    throw InvalidInputError("--cage auto needs a build with CAGER_BUILD_CAGEGEN=ON");
#endif
  } else {
    if (o.target_linf > 0 || o.target_l2 > 0 || o.max_bytes > 0)
      throw InvalidInputError("--target-linf, --target-l2 and --max-bytes choose the size of an automatic cage: "
                              "they need --cage auto");
    in.cage = clock.stage("read", [&] { return read_cage(o.cage); });
  }
  require_components_enclose(in.cage.V, in.cage.F, in.seq.frame(o.reference), o.cage);
  return in;
}

/// What the library would refuse only after the work, named by option here,
/// and what the inputs cannot give.
void check_encode_options(const EncodeCommandOptions& o, const EncodeOptions& options, const Mesh& cage,
                          const std::string& mesh_path, Index points) {
  if (!(o.lambda >= 0.0 && o.lambda <= 1.0))
    throw InvalidInputError("--lambda " + fmt::format("{:g}", o.lambda) + ": must be in [0, 1]");
  if (!(o.mu >= 0.0 && std::isfinite(o.mu)))
    throw InvalidInputError("--mu " + fmt::format("{:g}", o.mu) + ": must be finite and >= 0");
  if (!(o.delta >= 0.0 && std::isfinite(o.delta)))
    throw InvalidInputError("--delta " + fmt::format("{:g}", o.delta) + ": must be finite and >= 0");
  if (o.spectrum && *o.spectrum < 0)
    throw InvalidInputError("--spectrum " + std::to_string(*o.spectrum) + ": must be >= 0");
  if (o.rows < 0) throw InvalidInputError("--rows " + std::to_string(o.rows) + ": must be >= 0");
  if (!(o.noise >= 0.0 && std::isfinite(o.noise)))
    throw InvalidInputError("--noise " + fmt::format("{:g}", o.noise) + ": must be finite and >= 0");
  if (!(o.spectrum_tau >= 0.0 && o.spectrum_tau < 1.0))
    throw InvalidInputError("--spectrum-tau " + fmt::format("{:g}", o.spectrum_tau) + ": must be in [0, 1)");
  if (o.chunk_frames < 0)
    throw InvalidInputError("--chunk-frames " + std::to_string(o.chunk_frames) + ": must be >= 0 (0: the whole sequence)");
  if (o.measures == "none" && (!o.pack.empty() || o.report || o.target_linf > 0 || o.target_l2 > 0 || o.max_bytes > 0))
    throw InvalidInputError("--measures none: --pack, --report and the cage size search need the errors "
                            "(use --measures errors)");
  if (options.weights)
    check_weights_shape({.options = options.coordinates, .weights = options.weights, .name = o.coords},
                        points, o.frames, cage.V.rows(), o.cage);
  const Index m = options.weights ? cage.V.rows()
                                  : unknown_count(options.coordinates.system, cage.V.rows(), cage.F.rows());
  if (points < m)
    throw InvalidInputError(fmt::format("{}: {} points, fewer than the {} unknowns of {} with {} coordinates: "
                                        "the fit is underdetermined (a coarser cage or more points)",
                                        mesh_path, points, m, o.cage, o.coords));
  if (!o.pack.empty() && options.weights)
    throw InvalidInputError("--pack: a .cager file stores no weights (the decoder recomputes them), "
                            "so it cannot hold an encoding made with user weights " + o.coords);
  if (!o.pack.empty()) {
    const std::size_t dot = o.pack.find_last_of('.');
    if (dot == std::string::npos || o.pack.substr(dot) != ".cager")
      throw InvalidInputError("--pack " + o.pack + ": the name must end in .cager");
  }
}

/// The paths an encode writes in OUT.
struct EncodePaths {
  std::string cage, cages, unknowns, report, corrections;
  bool with_unknowns = false;  // unknowns.npy: Green's face unknowns, not with user weights
  bool with_corrections = false;  // corrections.json: --correct-linf
};

/// Every output is checked and staged before the work, and all are moved
/// into place together at the end: a run that fails (a bad --pack or --gltf
/// path, an unwritable folder, a crash) leaves the previous outputs as they were.
EncodePaths stage_encode_outputs(const EncodeCommandOptions& o, const EncodeOptions& options, const Mesh& cage,
                                 OutputSet& outputs, Warnings& warnings) {
  const Index nv = cage.V.rows();
  EncodePaths paths{.cage = o.out + "/cage.obj", .cages = o.out + "/cages.pc2", .unknowns = o.out + "/unknowns.npy",
                    .report = o.out + "/report.json", .corrections = o.out + "/corrections.json",
                    .with_unknowns = unknown_count(options.coordinates.system, nv, cage.F.rows()) > nv &&
                                     !options.weights};
  outputs.stage(paths.cage);
  outputs.stage(paths.cages);
  if (paths.with_unknowns) outputs.stage(paths.unknowns);
  else outputs.remove_on_commit(paths.unknowns);  // a previous run's would contradict this report
  paths.with_corrections = options.corrections.enabled();
  if (paths.with_corrections) outputs.stage(paths.corrections);
  else outputs.remove_on_commit(paths.corrections);
  outputs.stage(paths.report);
  if (!o.pack.empty()) outputs.stage(o.pack);
  if (!o.gltf.empty()) outputs.stage(o.gltf);
  warn_unremovable(outputs, warnings);
  return paths;
}

/// corrections.json, with --correct-linf (its rows may be none).
void add_corrections_file(const EncodeResult& result, const EncodePaths& paths, const OutputSet& outputs,
                          std::vector<std::pair<std::string, std::string>>& written) {
  if (!paths.with_corrections) return;
  write_corrections_json(outputs.staged(paths.corrections), result.corrections, result.W.rows(), result.W.cols());
  written.emplace_back("corrections.json", outputs.staged(paths.corrections));
}

/// Writes the cage, the cage animation (and the unknowns, the glTF) into
/// their staged paths; returns the manifest's (name, staged path) pairs.
std::vector<std::pair<std::string, std::string>> write_encode_files(const EncodeCommandOptions& o,
                                                                    const EncodeResult& result, const Mesh& cage,
                                                                    const Sequence& seq, const EncodePaths& paths,
                                                                    OutputSet& outputs) {
  const Index nv = cage.V.rows();
  write_obj(outputs.staged(paths.cage), cage.V, cage.F, "cager reference cage");
  Eigen::MatrixXd vertices(nv, result.cages.cols());
  vertices = result.cages.topRows(nv);
  // The input's timing: PC2 counts a sample every kPc2SceneFps / fps scene frames.
  write_pc2(outputs.staged(paths.cages), vertices, seq.start_frame, kPc2SceneFps / seq.fps);
  std::vector<std::pair<std::string, std::string>> written = {{"cage.obj", outputs.staged(paths.cage)},
                                                              {"cages.pc2", outputs.staged(paths.cages)}};
  if (paths.with_unknowns) {
    write_npy(outputs.staged(paths.unknowns), result.cages);
    written.emplace_back("unknowns.npy", outputs.staged(paths.unknowns));
  }
  add_corrections_file(result, paths, outputs, written);
  if (!o.gltf.empty()) {
    // The cage vertices as a morph-target animation (Green face vectors are
    // not positions: a viewer plays the cage they span).
    Sequence cages{.X = vertices, .fps = seq.fps, .start_frame = seq.start_frame};
    write_gltf(outputs.staged(o.gltf), cages, cage.F);
  }
  return written;
}

/// The terminal summary of an encode.
std::string encode_terminal_summary(const EncodeCommandOptions& o, const EncodeResult& result,
                                    const nlohmann::json& report, const EncodePaths& paths) {
  const bool noisy = o.noise > 0.0;
  return "cager encode\n" + encode_summary(report) + encode_quality_summary(result) +
         (noisy ? fmt::format("  noise {:g}: Linf max {:.3e} against the noisy input, {:.3e} against the clean input\n",
                              o.noise, report["noise"]["linf_max_noisy_input"].get<double>(),
                              report["noise"]["linf_max_clean_input"].get<double>())
                : std::string()) +
         "  wrote " + o.out + "/{cage.obj, cages.pc2, " + (paths.with_unknowns ? "unknowns.npy, " : "") +
         (paths.with_corrections ? "corrections.json, " : "") +
         "report.json}\n";
}

/// Whether this run reads, encodes and writes its frames a chunk at a time.
/// The automatic cage, the noise study, --pack and --report work on
/// the whole sequence in memory, and so does --chunk-frames 0.
bool streams(const EncodeCommandOptions& o) {
  return o.chunk_frames > 0 && o.cage != "auto" && !(o.noise > 0.0) && o.pack.empty() && !o.report;
}

/// The frames of `base` with the reference frame replaced by the mesh's
/// doubles when it is their float32 rounding (as use_exact_reference does to
/// a sequence in memory).
class ExactReferenceSource final : public FrameSource {
 public:
  ExactReferenceSource(FrameSource& base, Index reference, MatrixCRef V) : base_(base), reference_(reference), V_(V) {
    Eigen::MatrixXd frame;
    base_.read(reference_, 1, frame);
    exact_ = is_float32_rounding(frame, V_);
  }
  bool exact() const { return exact_; }
  Index points() const override { return base_.points(); }
  // V_ replaces a frame only where it rounds to it, so only where that frame is finite.
  bool values_checked() const override { return base_.values_checked(); }
  Index frames() const override { return base_.frames(); }
  double fps() const override { return base_.fps(); }
  double start_frame() const override { return base_.start_frame(); }
  void read(Index first, Index count, Eigen::MatrixXd& out) override {
    base_.read(first, count, out);
    if (exact_ && reference_ >= first && reference_ < first + count) out.middleCols(3 * (reference_ - first), 3) = V_;
  }
  void read_rows(Index first, Index count, IndexVectorCRef rows, Eigen::MatrixXd& out) override {
    base_.read_rows(first, count, rows, out);
    if (exact_ && reference_ >= first && reference_ < first + count)
      for (Index i = 0; i < rows.size(); ++i) out.block<1, 3>(i, 3 * (reference_ - first)) = V_.row(rows(i));
  }
  std::string name() const override { return base_.name(); }

 private:
  FrameSource& base_;
  Index reference_;
  Eigen::MatrixXd V_;
  bool exact_ = false;
};

/// The streaming run's inputs: the mesh, the frames (opened, not read) and the cage.
struct StreamInputs {
  std::string mesh_path;
  Mesh mesh;
  std::unique_ptr<FrameSource> file;
  std::unique_ptr<ExactReferenceSource> frames;
  Mesh cage;
};

StreamInputs open_stream_inputs(const EncodeCommandOptions& o, RunClock& clock) {
  if (o.target_linf > 0 || o.target_l2 > 0 || o.max_bytes > 0)
    throw InvalidInputError("--target-linf, --target-l2 and --max-bytes choose the size of an automatic cage: "
                            "they need --cage auto");
  if (o.mesh.empty() && !is_gltf_path(o.frames))
    throw InvalidInputError("--mesh is required unless --frames is a glTF file (.gltf, .glb)");
  StreamInputs in;
  in.mesh_path = o.mesh.empty() ? o.frames : o.mesh;
  in.mesh = clock.stage("read", [&] { return read_mesh(in.mesh_path); });
  in.file = clock.stage("read", [&] { return open_frame_source(o.frames, {.gltf_fps = o.fps}); });
  if (in.file->points() != in.mesh.V.rows())
    throw InvalidInputError(o.frames + ": " + std::to_string(in.file->points()) + " points per frame, but " +
                            in.mesh_path + " has " + std::to_string(in.mesh.V.rows()) + " vertices");
  if (o.reference < 0 || o.reference >= in.file->frames())
    throw InvalidInputError("--reference " + std::to_string(o.reference) + " is out of range: the sequence has " +
                            std::to_string(in.file->frames()) + " frames");
  in.frames = std::make_unique<ExactReferenceSource>(*in.file, o.reference, in.mesh.V);
  in.cage = clock.stage("read", [&] { return read_cage(o.cage); });
  Eigen::MatrixXd P_R;
  in.frames->read(o.reference, 1, P_R);
  require_components_enclose(in.cage.V, in.cage.F, P_R, o.cage);
  return in;
}

/// Encodes chunk by chunk into the staged cages.pc2 (and unknowns.npy).
EncodeResult encode_into_files(const EncodeCommandOptions& o, const EncodeOptions& options, StreamInputs& in,
                               const EncodePaths& paths, const OutputSet& outputs, RunClock& clock) {
  FrameSource& frames = *in.frames;
  const Index nv = in.cage.V.rows(), T = frames.frames();
  const Index m = unknown_count(options.coordinates.system, nv, in.cage.F.rows());
  const FrameSinkInfo info{.points = nv, .frames = T, .fps = frames.fps(), .start_frame = frames.start_frame()};
  std::unique_ptr<FrameSink> cages = open_frame_sink(outputs.staged(paths.cages), info, in.cage.F);
  std::unique_ptr<NpyColumnWriter> unknowns;
  if (paths.with_unknowns) unknowns = std::make_unique<NpyColumnWriter>(outputs.staged(paths.unknowns), m, 3 * T);
  // --gltf: the cage vertices again, as the whole path's write_gltf has them.
  std::unique_ptr<FrameSink> gltf;
  if (!o.gltf.empty()) gltf = open_frame_sink(outputs.staged(o.gltf), info, in.cage.F);
  bool finite = true;
  const EncodeResult result = clock.stage("encode", [&] {
    try {
      return encode(frames, in.cage.V, in.cage.F, options, [&](Index, MatrixCRef U) {
        finite = finite && U.allFinite();
        cages->write(U.topRows(nv));
        if (unknowns) unknowns->write(U);
        if (gltf) gltf->write(U.topRows(nv));
      });
    } catch (const SolverError& e) {
      throw SolverError(in.mesh_path + " in " + o.cage + " (" + o.coords + " coordinates): " + e.what());
    }
  });
  if (!finite)
    throw SolverError(in.mesh_path + " in " + o.cage + " (" + o.coords + " coordinates): the fitted cages have NaN "
                      "or infinite values; nothing was written");
  cages->commit();
  if (unknowns) unknowns->commit();
  if (gltf) gltf->commit();
  return result;
}

/// What both encode paths set up alike before the fit: the report's
/// settings, the library's options (checked against the inputs) and the
/// output paths, staged in `outputs`.
struct EncodeSetup {
  EncodeSettings settings;
  EncodeOptions options;
  EncodePaths paths;
};

EncodeSetup set_up_encode(const EncodeCommandOptions& o, const std::string& mesh_path, const Mesh& cage, Index points,
                          RunClock& clock, OutputSet& outputs, Warnings& warnings) {
  EncodeSetup s;
  s.settings = {.mesh = mesh_path, .frames = o.frames, .cage = o.cage, .coords = o.coords,
                .term = o.term, .cage_vertices = cage.V.rows(), .cage_faces = cage.F.rows()};
  s.settings.read_ms = clock.ms("read");
  s.options = make_encode_options(o, cage.V.rows(), cage.F.rows(), clock.progress());
  s.options.chunk_frames = o.chunk_frames;
  check_encode_options(o, s.options, cage, mesh_path, points);
  s.paths = stage_encode_outputs(o, s.options, cage, outputs, warnings);
  return s;
}

/// The report both encode paths write: the fit's measures and settings, the
/// manifest of `written`, the frame times, where the reference points came
/// from and the warnings. `timing` gives the fps and start frame.
nlohmann::json fit_report(const EncodeCommandOptions& o, const EncodeResult& result, const EncodeOptions& options,
                          const EncodeSettings& settings,
                          const std::vector<std::pair<std::string, std::string>>& written, const Sequence& timing,
                          bool exact_reference, const Warnings& warnings) {
  nlohmann::json report = encode_report(result, options, settings);
  // The manifest: what this run wrote, so that decode and transfer can tell
  // a stale or foreign file in the folder.
  report.update(encode_manifest(written, timing.fps, timing.start_frame));
  // An MDD's uneven frame times, which a PC2 cannot hold: decode and transfer
  // write them back into an MDD output.
  if (const std::vector<double> times = uneven_frame_times(o.frames, timing); !times.empty())
    report["frame_times"] = times;
  add_encode_quality(report, result);
  report["reference_points"] = exact_reference ? "mesh" : "frames";
  report["warnings"] = warnings.json();
  return report;
}

/// `cager encode` with its frames a chunk at a time: memory O(#P m + #P chunk).
nlohmann::json run_streaming_encode(const EncodeCommandOptions& o, const GlobalOptions& global) {
  RunClock clock(global);
  Warnings warnings(global);
  StreamInputs in = open_stream_inputs(o, clock);
  const Mesh& cage = in.cage;
  OutputSet outputs;
  // Named members, not a structured binding: clang 14 cannot capture one in a lambda.
  EncodeSetup setup = set_up_encode(o, in.mesh_path, cage, in.frames->points(), clock, outputs, warnings);
  EncodeSettings& settings = setup.settings;
  EncodeOptions& options = setup.options;
  const EncodePaths& paths = setup.paths;
  // The quality warnings come after the frames were written to the staged
  // files: under --strict nothing is put in place all the same.
  const EncodeResult result = encode_into_files(o, options, in, paths, outputs, clock);
  warn_encode_quality(warnings, result, o.cage, in.mesh_path, o.out);
  clock.stage("write", [&] { write_obj(outputs.staged(paths.cage), cage.V, cage.F, "cager reference cage"); });
  settings.write_ms = clock.ms("write");
  std::vector<std::pair<std::string, std::string>> written = {{"cage.obj", outputs.staged(paths.cage)},
                                                              {"cages.pc2", outputs.staged(paths.cages)}};
  if (paths.with_unknowns) written.emplace_back("unknowns.npy", outputs.staged(paths.unknowns));
  add_corrections_file(result, paths, outputs, written);

  Sequence timing;
  timing.fps = in.frames->fps();
  timing.start_frame = in.frames->start_frame();
  nlohmann::json report = fit_report(o, result, options, settings, written, timing, in.frames->exact(), warnings);
  if (result.measures.worst_frame >= 0) {  // its one frame, read again
    Eigen::MatrixXd worst;
    in.frames->read(result.measures.worst_frame, 1, worst);
    report["linf_worst"]["contact"] = worst_contact_json(in.mesh, result.measures, worst);
  }
  report["frames"] = in.frames->frames();
  report["timings_ms"].update(clock.json());
  write_json(outputs.staged(paths.report), report);
  outputs.commit();
  say(global, encode_terminal_summary(o, result, report, paths));
  return report;
}

}  // namespace

nlohmann::json run_encode(const EncodeCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  if (streams(o)) return run_streaming_encode(o, global);
  RunClock clock(global);
  if (o.report) require_report_viewer();  // before the work
  Warnings warnings(global);
  const EncodeInputs in = read_encode_inputs(o, clock, global, warnings);
  const Mesh& cage = in.cage;
  const Sequence& seq = in.seq;
  OutputSet outputs;
  // Named members, not a structured binding: clang 14 cannot capture one in a lambda.
  EncodeSetup setup = set_up_encode(o, in.mesh_path, cage, seq.points(), clock, outputs, warnings);
  EncodeSettings& settings = setup.settings;
  EncodeOptions& options = setup.options;
  const EncodePaths& paths = setup.paths;

  // Noise study: encode a perturbed copy, measure against both.
  const bool noisy = o.noise > 0.0;
  const Sequence input = noisy ? add_noise(seq, o.noise, o.seed, o.reference) : Sequence{};
  // A solver failure (a rank-deficient fit) is about these inputs: name them.
  const EncodeResult result = clock.stage("encode", [&] {
    try {
      return encode(noisy ? input : seq, cage.V, cage.F, options);
    } catch (const SolverError& e) {
      throw SolverError(in.mesh_path + " in " + o.cage + " (" + o.coords + " coordinates): " + e.what());
    }
  });
  // Raised before anything is written: under --strict a warning is an error.
  warn_encode_quality(warnings, result, o.cage == "auto" ? "the automatic cage" : o.cage, in.mesh_path, o.out);

  if (!result.cages.allFinite())
    throw SolverError(in.mesh_path + " in " + o.cage + " (" + o.coords + " coordinates): the fitted cages have NaN "
                      "or infinite values; nothing was written");
  // The .cager file is chosen and packed before anything is written, so that
  // a missed error budget stops a --strict run with no output left behind.
  PackPlan pack;
  if (!o.pack.empty()) {
    pack = clock.stage("pack", [&] {
      return plan_pack(result, in.mesh.F, cage, noisy ? input : seq, options.coordinates, o.reference, o.pack_plan);
    });
    if (const std::string w = pack_budget_warning(pack); !w.empty()) warnings.warn(w);
  }

  const auto written =
      clock.stage("write", [&] { return write_encode_files(o, result, cage, seq, paths, outputs); });
  settings.write_ms = clock.ms("write");

  nlohmann::json report = fit_report(o, result, options, settings, written, seq, in.exact_reference, warnings);
  if (result.measures.worst_frame >= 0)
    report["linf_worst"]["contact"] =
        worst_contact_json(in.mesh, result.measures, seq.frame(result.measures.worst_frame));
  if (!in.auto_cage.is_null()) report["auto_cage"] = in.auto_cage;
  if (!in.cage_size.is_null()) report["cage_size"] = in.cage_size;
  if (noisy) report["noise"] = noise_report(result, seq, cage, o.noise, o.seed, o.reference);
  if (!o.pack.empty()) {
    report["pack"] = clock.stage("pack", [&] { return write_pack(outputs.staged(o.pack), pack, noisy ? input : seq); });
    report["pack"]["path"] = o.pack;
    say(global, fmt::format("  packed {} bytes into {} ({:.1f}:1 against float32 frames; {} bits, {} levels, add {:.2f}% "
                            "to the mean L2 and {:.2f}% to the max Linf)\n",
                            report["pack"]["bytes"].get<std::size_t>(), o.pack,
                            report["pack"]["ratio"].get<double>(), report["pack"]["bits"].get<int>(),
                            report["pack"]["levels"].get<std::int64_t>(),
                            100.0 * report["pack"]["l2_mean_increase"].get<double>(),
                            100.0 * report["pack"]["linf_max_increase"].get<double>()));
  }
  // The run's own clock: its stages (read, cage, encode, write, pack) and the
  // wall time, beside the library's sub-stages of the encode.
  report["timings_ms"].update(clock.json());
  write_json(outputs.staged(paths.report), report);
  outputs.commit();
  say(global, encode_terminal_summary(o, result, report, paths));
  if (o.report) {
    ReportCommandOptions page;
    page.input = o.out;
    run_report(page, global);
  }
  return report;
}

void add_fit_options(CLI::App& cmd, EncodeCommandOptions& o) {
  cmd.add_option("--rows", o.rows, "Rows selected by rectmaxvol (0: 2 x unknowns)")->capture_default_str();
  cmd.add_option("--reference", o.reference, "Reference frame (the one the cage encloses)")->capture_default_str();
  cmd.add_option("--delta", o.delta, "MaxVol stopping tolerance: stop when all |B_ij| <= 1 + delta")
      ->capture_default_str();
  cmd.add_option("--spectrum", o.spectrum,
                 "Spectral: number of last singular directions regularized (at most min(s, m - s) of m unknowns; "
                 "default: 20, or 5% of the unknowns beyond 400)");
  cmd.add_option("--spectrum-tau", o.spectrum_tau,
                 "Spectral: regularize directions with s_k < tau s_1 (overrides --spectrum when > 0)")
      ->capture_default_str();
  cmd.add_option("--lambda", o.lambda, "Spectral: weight of the term against the data, in [0, 1]")
      ->capture_default_str();
  cmd.add_option("--mu", o.mu, "Global: weight of the term")->capture_default_str();
  cmd.add_option("--term", o.term, "Term: laplacian, cotan, differential, reference, previous, rotated (reference "
                 "differential coordinates rotated by the points' local motion), rigid (vertices carried by it), "
                 "or a matrix D.npy")
      ->capture_default_str();
  cmd.add_option("--term-neighbours", o.term_neighbours,
                 "rotated / rigid terms: points per cage vertex whose rigid motion carries it")
      ->capture_default_str()->check(CLI::Range(Index{3}, Index{1} << 30));
  cmd.add_option("--target", o.target, "Target d.npy of a user term (default 0)");
  cmd.add_flag("--enclose", o.enclose, "After the fit, move each frame's cage (as little as its reconstruction "
               "allows) until it encloses that frame's input points");
  cmd.add_option("--enclose-margin", o.enclose_margin, "--enclose: how far inside the cage a point outside is "
                 "brought, fraction of the diagonal")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd.add_option("--enclose-rounds", o.enclose_rounds, "--enclose: rounds of (find the points outside, move) per "
                 "frame, at most")
      ->capture_default_str()->check(CLI::Range(0, 1000));
  cmd.add_flag("--untangle", o.untangle, "After the fit (and --enclose), move each frame's cage outward and along "
               "itself until it neither crosses itself nor leaves that frame's input points outside");
  cmd.add_option("--untangle-rounds", o.untangle_rounds, "--untangle: rounds of (find the crossings and the points "
                 "outside, unfold, push out) per frame, at most")
      ->capture_default_str()->check(CLI::Range(0, 1000));
  cmd.add_option("--untangle-stiffness", o.untangle_stiffness, "--untangle: how much a move that changes the "
                 "points' reconstruction is damped (0: not at all; more frames valid, larger errors)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd.add_option("--untangle-max-change", o.untangle_max_change, "--untangle: a frame whose move would change a "
                 "point's reconstruction by more than this fraction of the diagonal keeps its fit (0: no limit)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd.add_option("--correct-linf", o.correct_linf, "After the fit, correct the coordinates of the points whose worst "
                 "error exceeds this fraction of the diagonal (sparse changes, kept affine invariant; "
                 "written to corrections.json and the .cager; 0: off; default 0.005, off with --measures none)")
      ->check(CLI::Range(0.0, 1.0));
  cmd.add_option("--correct-nonzeros", o.correct_nonzeros, "--correct-linf: unknowns of one point's correction, at most")
      ->capture_default_str()->check(CLI::Range(Index{5}, Index{1} << 20));
  cmd.add_option("--correct-points", o.correct_points, "--correct-linf: points corrected, at most, the worst first "
                 "(0: every point above the threshold)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd.add_option("--correct-radius", o.correct_radius, "--correct-linf: a point's correction uses only the cage "
                 "unknowns within this fraction of the diagonal of it, so a cage edit moves it with the cage around "
                 "it (0: any)")
      ->capture_default_str()->check(CLI::Range(0.0, 10.0));
  cmd.add_option("--correct-rounds", o.correct_rounds, "--correct-linf: rounds of (fit the corrections to the cages, "
                 "fit the cages again to the corrected coordinates); 1: the cages as fitted")
      ->capture_default_str()->check(CLI::Range(1, 16));
  cmd.add_option("--noise", o.noise,
                 "Noise study: displace every input point randomly by up to SIGMA x diagonal before encoding")
      ->capture_default_str();
  cmd.add_option("--seed", o.seed, "Seed of --noise")->capture_default_str();
}

void add_encode_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<EncodeCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "encode", "Reverse engineer a cage animation from an animated mesh and a reference cage");
  cmd->add_option("--mesh", o->mesh, "Reference mesh (OBJ, or glTF); its vertices are the sequence's points. "
                  "Optional when --frames is a glTF file");
  cmd->add_option("--frames", o->frames, "Animation: a .pc2 or .mdd point cache, a .gltf/.glb animation (baked at --fps), "
                  "a directory or a glob of OBJ frames")
      ->required();
  cmd->add_option("--fps", o->fps, "Frames per second a glTF --frames animation is baked at")
      ->capture_default_str()->check(positive_number());
  cmd->add_option("--cage", o->cage, "Reference cage (closed, outward-oriented OBJ), or auto to build one")->required();
  cmd->add_option("--cage-vertices", o->cage_vertices, "With --cage auto: target cage vertices")->capture_default_str();
  cmd->add_flag("--cage-no-example", o->cage_no_example, "With --cage auto: the plain automatic cage, not refined "
                "where this encode errs (caging by example)");
  cmd->add_option("--cage-example-iterations", o->cage_example_iterations,
                  "With --cage auto: rounds of caging by example")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
  cmd->add_option("--target-linf", o->target_linf, "With --cage auto: the smallest cage whose Linf max reaches this "
                  "fraction of the diagonal (sizes searched from --cage-vertices)")->check(CLI::PositiveNumber);
  cmd->add_option("--target-l2", o->target_l2, "With --cage auto: the smallest cage whose mean L2 reaches this "
                  "fraction of the diagonal")->check(CLI::PositiveNumber);
  cmd->add_option("--max-bytes", o->max_bytes, "With --cage auto: the most accurate cage (lowest Linf max) whose "
                  "--pack file (--bits) fits in this many bytes")->check(CLI::PositiveNumber);
  cmd->add_option("--min-cage-vertices", o->min_cage_vertices, "Size search: smallest target vertex count")
      ->capture_default_str()->check(CLI::Range(Index{4}, Index{1} << 30));
  cmd->add_option("--max-cage-vertices", o->max_cage_vertices, "Size search: largest target vertex count")
      ->capture_default_str()->check(CLI::Range(Index{4}, Index{1} << 30));
  cmd->add_option("--size-trials", o->size_trials, "Size search: cage sizes tried at most")
      ->capture_default_str()->check(CLI::Range(1, 64));
  cmd->add_option("-o,--out", o->out, "Output directory")->required();
  add_coords_options(*cmd, o->coords, o->hc_resolution,
                     "Coordinates: mvc, green, harmonic, or a weights file W.npy (#points by #cage vertices)");
  cmd->add_option("--solver", o->solver, "Inversion: maxvol (handles), rectmaxvol, lsq (full least squares), lawson (least squares reweighted toward the worst points)")
      ->capture_default_str();
  cmd->add_option("--lawson-iterations", o->lawson_iterations, "Lawson: reweighted solves after the plain least squares, at most")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--lawson-exponent", o->lawson_exponent, "Lawson: p in w <- w r^p (1: Lawson's; below 1 damps)")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--lawson-budget", o->lawson_budget, "Lawson: the rms error may grow by this fraction over least squares' "
                  "(the solves stop beyond it; inf: no limit)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--lawson-norm", o->lawson_norm, "Lawson: a point's residual over the frames, worst or rms")
      ->capture_default_str();
  cmd->add_option("--reg", o->reg, "Regularization: none, spectral (the paper's), global")->capture_default_str();
  add_fit_options(*cmd, *o);
  cmd->add_option("--pack", o->pack, "Also write the cage animation as a compressed .cager file (read back from the disk and checked before success)");
  cmd->add_option("--gltf", o->gltf, "Also write the cage animation as a morph-target glTF (.gltf or .glb)");
  cmd->add_option("--bits", o->pack_plan.bits, "Quantisation bits of --pack (0: the fewest bits, then the fewest levels, within "
                  "both budgets (--pack-l2-budget, --pack-linf-budget); a warning if 24 bits are not)")
      ->capture_default_str()->check(CLI::Range(0, 24));
  const CLI::Range at_least_zero(0.0, std::numeric_limits<double>::infinity());
  cmd->add_option("--pack-l2-budget", o->pack_plan.max_l2_increase, "Bit search of --pack: what quantisation may add to the "
                  "fit's mean L2, a fraction (0.01: 1%)")->capture_default_str()->check(at_least_zero);
  cmd->add_option("--pack-linf-budget", o->pack_plan.max_linf_increase, "Bit search of --pack: what quantisation may add to the "
                  "fit's max Linf, a fraction (inf: no limit, the mean L2 alone)")
      ->capture_default_str()->check(at_least_zero);
  cmd->add_option("--chunk-frames", o->chunk_frames, "Frames read, encoded and written at a time (0: the whole "
                  "sequence in memory; --cage auto, --noise, --pack and --report read it whole)")
      ->capture_default_str();
  cmd->add_option("--measures", o->measures, "What to measure: all; errors (no per-frame cage validity, the "
                  "costliest measure on dense captures); none (the cages alone)")
      ->capture_default_str()
      ->check(CLI::IsMember({"all", "errors", "none"}));
  cmd->add_flag("--report", o->report, "Also write OUT/report.html: the animation, cage and error in 3D (cager report)");
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_encode(*o, global); });
}

}  // namespace cager::cli
