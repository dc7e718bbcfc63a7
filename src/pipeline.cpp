#include <cager/codec/decoder.hpp>
#include <cager/coordinates/green.hpp>
#include <cager/errors.hpp>
#include <cager/pipeline.hpp>
#include <cager/selection/rect_maxvol.hpp>

#include "internal/enum_names.hpp"
#include "internal/matrix_source.hpp"
#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"
#include "internal/progress.hpp"
#include "internal/rows.hpp"
#include <cager/timer.hpp>

#include <algorithm>
#include <future>
#include <iterator>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>
#include <string>

namespace cager {

std::string to_string(Solver solver) { return internal::name_of(internal::kSolverNames, solver).value_or("?"); }

Solver parse_solver(std::string_view name) {
  if (name == "rect_maxvol") return Solver::rect_maxvol;  // the enum's own spelling, accepted too
  return internal::parse_name(internal::kSolverNames, name, "solver");
}

namespace {


std::string fmt_g(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}


Eigen::MatrixXd fitting_matrix(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF,
                               const CoordinatesOptions& coordinates,
                               const std::optional<Eigen::MatrixXd>& weights) {
  if (!weights) return compute_coordinates(C, CF, P_R, coordinates);
  const Index m = unknown_count(coordinates.system, C.rows(), CF.rows());
  if (weights->rows() != P_R.rows() || weights->cols() != m)
    throw InvalidInputError("user weights are " + std::to_string(weights->rows()) + " by " +
                            std::to_string(weights->cols()) + ", expected " +
                            std::to_string(P_R.rows()) + " (points) by " + std::to_string(m) +
                            " (cage unknowns)");
  require_finite(*weights, "user weights");
  return *weights;
}

std::string percent(double fraction) { return fmt_g(100.0 * fraction) + "%"; }

}  // namespace

std::vector<QualityWarning> quality_warnings(const EncodeResult& r, const QualityThresholds& t) {
  std::vector<QualityWarning> w;
  const EnclosureResult& e = r.enclosure;
  if (e.winding.size() > 0 && e.outside > t.points_outside)
    w.push_back({QualityIssue::points_outside, "the reference cage leaves " + std::to_string(e.outside) + " of " +
                std::to_string(e.winding.size()) +
                " reference points outside (winding number <= 1/2), the farthest (point " +
                std::to_string(e.worst_point) + ") " + percent(e.worst_distance_fraction) +
                " of the diagonal away: their coordinates are extrapolated"});
  const double cond = r.conditioning.cond_W;
  if (r.conditioning.sv_W.size() > 0 && !(cond <= t.cond_W))
    w.push_back({QualityIssue::ill_conditioned, "ill-conditioned fit: cond(F) = " + fmt_g(cond) + " (above " + fmt_g(t.cond_W) +
                "): some cage directions are barely constrained by the points; expect jitter "
                "(global regularization or another cage)"});
  if (r.measures.l2.size() > 0 && !(r.measures.jitter_ratio <= t.jitter_ratio))
    w.push_back({QualityIssue::jitter, "jittery cage: jitter ratio " + fmt_g(r.measures.jitter_ratio) + " (above " +
                fmt_g(t.jitter_ratio) + "): the cage vertices accelerate that many times more "
                "than the points"});
  if (r.green_vertex_only && r.measures.l2.size() > 0 &&
      !(r.green_vertex_only->linf_max <=
        t.green_vertex_only_ratio * std::max(r.measures.linf_max, t.error_floor)))
    w.push_back({QualityIssue::green_vertex_only, "the cage vertices alone do not reproduce this Green encoding: decoded by the "
                "standard Green deformation (face vectors from each deformed cage) they give Linf max " +
                percent(r.green_vertex_only->linf_max) + " of the diagonal, against " +
                percent(r.measures.linf_max) + " with the fitted face vectors; decode the full unknowns"});
  return w;
}

namespace {

void check_encode_inputs(const Sequence& sequence, MatrixCRef C, IndexMatrixCRef CF, const EncodeOptions& options) {
  const Index n = sequence.points(), T = sequence.frames();
  if (T == 0 || n == 0) throw InvalidInputError("encode: the sequence has no frames or no points");
  if (sequence.X.cols() != 3 * T)
    throw InvalidInputError("encode: sequence matrix must be n by 3T");
  if (options.reference_frame < 0 || options.reference_frame >= T)
    throw InvalidInputError("encode: reference frame " + std::to_string(options.reference_frame) +
                            " out of range [0, " + std::to_string(T) + ")");
  require_finite(sequence.X, "encode: sequence");
  require_valid_cage(C, CF, "encode: reference cage");
}

/// Stage 2, the rows of W the solver uses (all of them for lsq and lawson),
/// with MaxVol's statistics.
void select_rows(EncodeResult& r, const EncodeOptions& options) {
  const Index n = r.W.rows();
  switch (options.solver) {
    case Solver::maxvol: {
      MaxVolOptions mo = options.maxvol;
      if (!mo.progress) mo.progress = options.progress;
      if (options.compute_measures) mo.keep_coefficients = true;  // for conditioning()
      r.selection = maxvol(r.W, mo);
      r.rows = r.selection.rows;
      break;
    }
    case Solver::rect_maxvol: {
      RectMaxVolOptions ro = options.rect_maxvol;
      if (!ro.progress) ro.progress = options.progress;
      if (!ro.maxvol.progress) ro.maxvol.progress = options.progress;
      RectMaxVolResult rect = rect_maxvol(r.W, ro);
      r.selection = std::move(rect.square);  // statistics of the square start
      r.rows = std::move(rect.rows);
      break;
    }
    case Solver::lsq:
    case Solver::lawson:
      r.rows = Eigen::VectorXi::LinSpaced(static_cast<int>(n), 0, static_cast<int>(n) - 1);
      break;
  }
}

bool uses_all_rows(Solver solver) { return solver == Solver::lsq || solver == Solver::lawson; }

/// Stage 3, the whole map b_t -> C_t, once (Lawson's reweighted solves too).
/// `W` is r.W, or W + S when the cages are fitted again to corrected coordinates.
void factorise(EncodeResult& r, MatrixCRef W, FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P_R,
               const EncodeOptions& options) {
  internal::report_progress(options.progress, "factorisation", 0.0);
  const RegularizationTerm term =
      options.user_term ? *options.user_term
                        : make_sequence_term(options.term, C, CF, r.W.cols(), P_R, frames,
                                             options.chunk_frames, options.local_rigid);
  const Eigen::MatrixXd A = uses_all_rows(options.solver) ? Eigen::MatrixXd(W) : internal::gather_rows(W, r.rows);
  if (options.solver == Solver::lawson) {
    LawsonOptions lo = options.lawson;
    lo.inversion = options.inversion;
    if (!lo.progress) lo.progress = options.progress;
    LawsonResult lawson = lawson_inverse(A, frames, options.chunk_frames, term, r.reference_unknowns, lo);
    r.inverse = std::move(lawson.inverse);
    r.lawson = std::move(lawson.trace);
  } else {
    r.inverse = precompute_inverse(A, term, options.inversion);
  }
  internal::report_progress(options.progress, "factorisation", 1.0);
}

/// The measures of the mapping pass, accumulated chunk by chunk: errors,
/// the Green vertex-only decode and the per-frame validity.
struct StreamMeasures {
  StreamMeasures(MatrixCRef W, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P_R, Index T)
      : measures(W, C, CF, P_R, T) {}
  SequenceMeasuresAccumulator measures;
  std::optional<SequenceMeasuresAccumulator> green;  // Green coordinates: the vertices decoded alone
  bool green_undefined = false;  // a fitted cage had a face of zero area
  ValidityResult validity;
  bool validity_started = false;
  double measures_ms = 0, validity_ms = 0;
};

void add_chunk_measures(StreamMeasures& s, MatrixCRef U, MatrixCRef X, MatrixCRef C, IndexMatrixCRef CF,
                        bool validity) {
  auto t0 = Clock::now();
  s.measures.add(U, X);
  // A fitted frame whose cage has a face of zero area has no Green
  // deformation: its error is reported as infinite rather than thrown, since
  // the encode itself is fine.
  if (s.green && !s.green_undefined) {
    try {
      s.green->add(green_unknowns(C, CF, U.topRows(C.rows())), X);
    } catch (const InvalidInputError&) {
      s.green_undefined = true;
    }
  }
  s.measures_ms += ms_since(t0);
  if (!validity) return;
  t0 = Clock::now();
  ValidityResult v = cage_validity(U.topRows(C.rows()), CF, X);
  if (s.validity_started) {
    append_validity(s.validity, v);
  } else {
    s.validity = std::move(v);
    s.validity_started = true;
  }
  s.validity_ms += ms_since(t0);
}

/// Stage 5's end: the accumulated measures, the enclosure and the conditioning.
void finish_measures(EncodeResult& r, StreamMeasures& s, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P_R,
                     const Eigen::VectorXd& sv_WH, std::future<Eigen::VectorXd>& spectrum,
                     const EncodeOptions& options) {
  auto t0 = Clock::now();
  r.measures = s.measures.result();
  r.enclosure = enclosure(C, CF, P_R);
  if (s.green && !s.green_undefined) r.green_vertex_only = s.green->result();
  if (s.green && s.green_undefined) {
    SequenceMeasures m = r.measures;
    const double inf = std::numeric_limits<double>::infinity();
    m.l2.setConstant(inf);
    m.linf.setConstant(inf);
    m.l2_mean = m.l2_max = m.linf_mean = m.linf_max = inf;
    m.linf_point.setConstant(-1);
    m.worst_point = m.worst_frame = -1;
    r.green_vertex_only = std::move(m);
  }
  r.timings.measures = s.measures_ms + ms_since(t0);
  r.timings.validity = s.validity_ms;
  r.validity = std::move(s.validity);
  t0 = Clock::now();
  // With MaxVol the inversion has taken the SVD of W_H (`sv_WH`: the first
  // factorisation's, since a refit's is of W + S), MaxVol has computed
  // B = W W_H^{-1}, and the spectrum of W through W_H may have been taken
  // beside the factorisation: conditioning() reuses them.
  KnownSelection known;
  if (options.solver == Solver::maxvol) {
    if (spectrum.valid()) known.sv_W_through = spectrum.get();
    known.sv_WH = sv_WH;
    known.B = std::move(r.selection.coefficients);
  }
  r.conditioning = conditioning(r.W, uses_all_rows(options.solver) ? Eigen::VectorXi() : r.rows, known);
  r.timings.conditioning = ms_since(t0);
  internal::report_progress(options.progress, "measures", 1.0);
}

/// frames.read, its values checked unless the source has checked them.
void read_checked(FrameSource& frames, Index first, Index count, Eigen::MatrixXd& X) {
  frames.read(first, count, X);
  if (!frames.values_checked()) require_finite(X, "encode: sequence");
}

/// The per-frame moves of the fitted cages that an encode may make after the
/// fit, each with its factor-once part: the enclosure, then the untangling.
struct FrameMoves {
  std::optional<EnclosePrecomputation> enclose;
  std::optional<UntanglePrecomputation> untangle;
  /// The untangled vertex rows of each chunk (by its first frame) and their
  /// outcome, from the first pass over the frames: the corrections' passes
  /// and the last one map the same fits, so they reuse them (#V by 3T in
  /// all) instead of untangling every frame again. Cleared when the cages
  /// are fitted again.
  mutable std::map<Index, std::pair<Eigen::MatrixXd, UntangleResult>> untangled;
  bool any() const { return enclose.has_value() || untangle.has_value(); }
};

/// Stage 4 over every chunk, in frame order: each chunk is read and mapped
/// (a temporal map chains from the previous chunk's last fit), its cages
/// moved when enclose or untangle is on (recorded in r.enclose and
/// r.untangle when `record` is set), and handed to visit(t0, U, X): X is
/// every point of the chunk, or, when the visit does not read it
/// (`visit_reads_points` false), may be the solver's rows only.
/// Deterministic: a second pass over the frames gives the same unknowns bit
/// for bit.
template <typename Visit>
void for_each_chunk(EncodeResult& r, FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF,
                    const FrameMoves& moves, const EncodeOptions& options,
                    bool record, bool visit_reads_points, Visit&& visit) {
  const Index T = frames.frames();
  const Index chunk = options.chunk_frames > 0 ? std::min(options.chunk_frames, T) : T;
  const bool all_rows = uses_all_rows(options.solver);
  // When only the solver's rows of the frames are used (MaxVol's handles and
  // no measure, enclosure or correction), only they are read.
  const bool rows_only = !all_rows && !moves.any() && !visit_reads_points;
  Eigen::MatrixXd X, previous = r.reference_unknowns;
  for (Index t0 = 0; t0 < T; t0 += chunk) {
    const Index c = std::min(chunk, T - t0);
    if (rows_only) frames.read_rows(t0, c, r.rows, X);
    else read_checked(frames, t0, c, X);
    const auto t1 = Clock::now();
    Eigen::MatrixXd U = all_rows || rows_only ? apply_inverse(r.inverse, X, previous, t0)
                                              : apply_inverse(r.inverse, internal::gather_rows(X, r.rows), previous, t0);
    previous = U.rightCols(3);  // the fit, not the moved cage: a temporal map chains the fits
    r.timings.inversion += ms_since(t1);
    if (moves.enclose) {
      const auto t2 = Clock::now();
      EncloseResult e = enclose_frames(*moves.enclose, CF, U.topRows(C.rows()), X);
      if (record && t0 == 0) r.enclose = std::move(e);
      else if (record) append_enclose(r.enclose, e);
      r.timings.enclose += ms_since(t2);
    }
    if (moves.untangle) {
      const auto t2 = Clock::now();
      auto cached = moves.untangled.find(t0);
      if (cached == moves.untangled.end()) {
        UntangleResult e = untangle_frames(*moves.untangle, r.W.leftCols(C.rows()), CF, U.topRows(C.rows()), X);
        cached = moves.untangled.emplace(t0, std::pair(Eigen::MatrixXd(U.topRows(C.rows())), std::move(e))).first;
      } else {
        U.topRows(C.rows()) = cached->second.first;
      }
      if (record && t0 == 0) r.untangle = cached->second.second;
      else if (record) append_untangle(r.untangle, cached->second.second);
      r.timings.untangle += ms_since(t2);
    }
    visit(t0, U, X);
  }
}

/// The coordinate corrections (corrections.hpp) from passes over the
/// frames before the one that writes them: the worst error of every point,
/// then the sums of the points above the threshold. `candidates` (the last
/// round's points, increasing; empty in the first round) have their sums
/// accumulated in the first pass, so a second is needed only for the points
/// among this round's that are not among them (the same bits either way).
/// Returns this round's points.
Eigen::VectorXi correct_coordinates(EncodeResult& r, FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF,
                                    MatrixCRef P_R, const FrameMoves& moves,
                                    const Eigen::VectorXi& candidates, const EncodeOptions& options) {
  const auto start = Clock::now();
  const double inversion_ms = r.timings.inversion, enclose_ms = r.timings.enclose,
               untangle_ms = r.timings.untangle;
  internal::report_progress(options.progress, "corrections", 0.0);
  const Index m = r.W.cols();
  Eigen::VectorXd worst = Eigen::VectorXd::Zero(r.W.rows());
  CorrectionSums first = start_correction_sums(candidates, m);
  for_each_chunk(r, frames, C, CF, moves, options, false, true, [&](Index, MatrixCRef U, MatrixCRef X) {
    if (candidates.size() > 0) add_worst_errors_and_sums(worst, first, r.W, U, X);
    else add_worst_errors(worst, r.W, U, X);
  });
  internal::report_progress(options.progress, "corrections", 0.4);
  const double diag = bounding_box_diagonal(P_R);
  if (candidates.size() == 0 && worst.size() > 0 && diag > 0) r.uncorrected_linf_max = worst.maxCoeff() / diag;
  const CorrectionOptions& o = options.corrections;
  const Eigen::VectorXi points = points_to_correct(worst, o.linf * diag, o.max_points);
  r.corrections = CoordinateCorrections{};  // a round's S replaces the last one's (none when no point is above)
  if (points.size() > 0) {
    std::vector<int> missing;
    std::set_difference(points.data(), points.data() + points.size(), candidates.data(),
                        candidates.data() + candidates.size(), std::back_inserter(missing));
    CorrectionSums second =
        start_correction_sums(Eigen::Map<const Eigen::VectorXi>(missing.data(), static_cast<Index>(missing.size())), m);
    if (!missing.empty())
      for_each_chunk(r, frames, C, CF, moves, options, false, true,
                     [&](Index, MatrixCRef U, MatrixCRef X) { add_correction_sums(second, r.W, U, X); });
    const CorrectionSums sums = candidates.size() > 0 ? merge_correction_sums(first, second, points) : std::move(second);
    const CorrectionSites sites = o.radius > 0 ? correction_sites(P_R, C, CF, m) : CorrectionSites{};
    r.corrections = fit_corrections(sums, r.reference_unknowns, C.rows(), diag, o, sites);
  }
  // Their passes' mapping is the corrections' time, not the inversion's.
  r.timings.inversion = inversion_ms;
  r.timings.enclose = enclose_ms;
  // The untangling is done once, in the first pass, and kept: its time stays its own.
  r.timings.corrections += ms_since(start) - (r.timings.untangle - untangle_ms);
  internal::report_progress(options.progress, "corrections", 1.0);
  return points;
}

/// The corrections' rounds: fit S to the cages, then (rounds > 1) fit the
/// cages again to W + S, which no longer bend toward the points S follows,
/// and S again to them, from scratch.
void correct_in_rounds(EncodeResult& r, FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P_R,
                       const FrameMoves& moves, const EncodeOptions& options) {
  Eigen::VectorXi points;
  for (int round = 0; round < options.corrections.rounds; ++round) {
    if (round > 0) {
      if (r.corrections.empty()) break;
      const auto start = Clock::now();
      Eigen::MatrixXd F = r.W;
      add_corrections(r.corrections, F);
      factorise(r, F, frames, C, CF, P_R, options);
      moves.untangled.clear();  // other fits: untangled again in the next pass
      r.timings.corrections += ms_since(start);
      r.refit = true;
    }
    points = correct_coordinates(r, frames, C, CF, P_R, moves, points, options);
  }
}

/// Stages 4 and 5 in one pass over the frames: each chunk is mapped,
/// measured and handed to the sink (or kept in r.cages). With corrections,
/// two passes before it fit them, and this one measures W + S.
void map_frames(EncodeResult& r, FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P_R,
                CoordinateSystem system, std::future<Eigen::VectorXd>& spectrum, const EncodeOptions& options,
                const EncodeSink& sink) {
  const Index T = frames.frames(), m = r.W.cols();
  FrameMoves moves;
  if (options.enclose.enabled) {
    const auto t1 = Clock::now();
    moves.enclose.emplace(precompute_enclose(r.W.leftCols(C.rows()), bounding_box_diagonal(P_R), options.enclose));
    r.timings.enclose += ms_since(t1);
  }
  if (options.untangle.enabled)
    moves.untangle.emplace(
        precompute_untangle(r.W.leftCols(C.rows()), CF, bounding_box_diagonal(P_R), options.untangle));
  Eigen::MatrixXd corrected;  // W + S, what the decoders rebuild (outlives the measures)
  const Eigen::VectorXd sv_WH = r.inverse.singular_values;  // of W_H, before any refit
  if (options.corrections.enabled()) {
    correct_in_rounds(r, frames, C, CF, P_R, moves, options);
    if (!r.corrections.empty()) {
      corrected = r.W;
      add_corrections(r.corrections, corrected);
    }
  }
  const Eigen::MatrixXd& F = r.corrections.empty() ? r.W : corrected;
  std::optional<StreamMeasures> acc;
  if (options.compute_measures) {
    internal::report_progress(options.progress, "measures", 0.0);
    acc.emplace(F, C, CF, P_R, T);
    if (system == CoordinateSystem::green && m == C.rows() + CF.rows()) acc->green.emplace(F, C, CF, P_R, T);
  }
  if (!sink) r.cages.resize(m, 3 * T);
  for_each_chunk(r, frames, C, CF, moves, options, true, acc.has_value(), [&](Index t0, MatrixCRef U, MatrixCRef X) {
    if (acc) add_chunk_measures(*acc, U, X, C, CF, options.compute_validity);
    if (sink) sink(t0, U);
    else r.cages.middleCols(t0 * 3, U.cols()) = U;
  });
  if (acc) finish_measures(r, *acc, C, CF, P_R, sv_WH, spectrum, options);
}

void check_stream_inputs(Index n, Index T, MatrixCRef C, IndexMatrixCRef CF, const EncodeOptions& options) {
  if (T == 0 || n == 0) throw InvalidInputError("encode: the sequence has no frames or no points");
  if (options.reference_frame < 0 || options.reference_frame >= T)
    throw InvalidInputError("encode: reference frame " + std::to_string(options.reference_frame) +
                            " out of range [0, " + std::to_string(T) + ")");
  if (options.chunk_frames < 0)
    throw InvalidInputError("encode: chunk frames must be >= 0 (0: all at once), got " +
                            std::to_string(options.chunk_frames));
  require_valid_cage(C, CF, "encode: reference cage");
  if (options.corrections.enabled()) check_correction_options(options.corrections);
}

}  // namespace

EncodeResult encode(FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF, const EncodeOptions& options,
                    const EncodeSink& sink) {
  const auto start = Clock::now();
  const Index n = frames.points();
  check_stream_inputs(n, frames.frames(), C, CF, options);
  EncodeResult r;
  Eigen::MatrixXd P_R;
  read_checked(frames, options.reference_frame, 1, P_R);
  const double diag = bounding_box_diagonal(P_R);
  // A component with no point inside leaves its vertices undetermined: say
  // so here rather than as a rank-deficient selection.
  require_components_enclose(C, CF, P_R, "encode: reference cage");

  // 1. Coordinates.
  auto t0 = Clock::now();
  CoordinatesOptions coords = options.coordinates;
  if (!coords.progress) coords.progress = options.progress;
  r.W = fitting_matrix(P_R, C, CF, coords, options.weights);
  r.reference_unknowns = cage_unknowns(coords.system, C, CF);
  const Index m = r.W.cols();
  if (n < m)
    throw InvalidInputError("encode: " + std::to_string(n) + " points cannot determine " +
                            std::to_string(m) + " cage unknowns");
  r.reference_residual =
      (r.W * r.reference_unknowns - P_R).rowwise().norm().maxCoeff() / (diag > 0 ? diag : 1.0);
  r.timings.coordinates = ms_since(t0);

  // 2. Selection.
  t0 = Clock::now();
  select_rows(r, options);
  r.timings.selection = ms_since(t0);

  // The conditioning's spectrum of W through W_H (stage 5's costliest part)
  // needs only W and the selection: on a core of its own, it runs beside the
  // factorisation, whose SVD takes one. Declared after r, so that an
  // exception waits for it before r goes.
  std::future<Eigen::VectorXd> spectrum;
  if (options.compute_measures && options.solver == Solver::maxvol && r.rows.size() == m && n > m)
    spectrum = internal::run_beside([&] { return singular_values_through(r.W, r.rows, r.selection.coefficients); });

  // 3. Factorisation (Lawson's passes over the frames included).
  t0 = Clock::now();
  factorise(r, r.W, frames, C, CF, P_R, options);
  r.timings.factorisation = ms_since(t0);

  // 4 and 5. Inversion and measures, chunk by chunk.
  map_frames(r, frames, C, CF, P_R, coords.system, spectrum, options, sink);
  r.timings.total = ms_since(start);
  return r;
}

EncodeResult encode(const Sequence& sequence, MatrixCRef C, IndexMatrixCRef CF,
                    const EncodeOptions& options) {
  check_encode_inputs(sequence, C, CF, options);
  internal::MatrixFrameSource source(sequence.X, sequence.fps, sequence.start_frame, "sequence",
                                     /*checked=*/true);  // by check_encode_inputs
  return encode(source, C, CF, options, EncodeSink());
}

Eigen::MatrixXd decode(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef cages,
                       const CoordinatesOptions& coordinates,
                       const std::optional<Eigen::MatrixXd>& weights, const CoordinateCorrections& corrections) {
  require_valid_cage(C, CF, "decode: reference cage");
  Eigen::MatrixXd W = fitting_matrix(P_R, C, CF, coordinates, weights);
  add_corrections(corrections, W);
  // Green coordinates from vertex positions alone: the standard Green
  // deformation (frame_unknowns, the rule every decoder shares).
  const Eigen::MatrixXd U = frame_unknowns(coordinates.system, W.cols(), C, CF, cages);
  if (U.rows() != W.cols() || U.cols() % 3 != 0)
    throw InvalidInputError("decode: cage frames are " + std::to_string(cages.rows()) + " by " +
                            std::to_string(cages.cols()) + ", expected " +
                            std::to_string(W.cols()) + " (unknowns) by 3T");
  return internal::panel_product(W, U);
}

}  // namespace cager
