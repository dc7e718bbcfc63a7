#pragma once
/// \file
/// The end-to-end encoder and decoder: composes coordinates, selection,
/// inversion and measures, and adds no numerics of its own.

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/corrections.hpp>
#include <cager/inversion/enclose.hpp>
#include <cager/inversion/untangle.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/lawson.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/measures/measures.hpp>
#include <cager/measures/validity.hpp>
#include <cager/mesh.hpp>
#include <cager/selection/maxvol.hpp>
#include <cager/selection/rect_maxvol.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace cager {

enum class Solver {
  maxvol,      ///< A = W_H, the m MaxVol rows (the paper)
  rect_maxvol, ///< A = W[I, :] with k > m rows by rectangular maxvol
  lsq,         ///< A = W, full least squares (the baseline)
  lawson,      ///< A = W, reweighted toward the worst points (lawson.hpp)
};

std::string to_string(Solver solver);
Solver parse_solver(std::string_view name);

struct EncodeOptions {
  CoordinatesOptions coordinates = {};
  /// User weights (#P by m) used instead of computing coordinates; the
  /// reference unknowns are then the cage vertices (m must equal #V) unless
  /// `coordinates.system` is green (m = #V + #T).
  std::optional<Eigen::MatrixXd> weights = std::nullopt;
  Solver solver = Solver::maxvol;
  Index reference_frame = 0;
  /// The maxvol solver's selection.
  MaxVolOptions maxvol = {};
  /// The rect_maxvol solver's selection: rows to select (0: 2 m), and its
  /// own options for the square MaxVol it starts from.
  RectMaxVolOptions rect_maxvol = {};
  /// The paper's default: sub-spectral, s = 20 (5% of the unknowns beyond 400:
  /// default_spectrum), lambda = 1 (with `term` = laplacian).
  InversionOptions inversion = {.regularization = Regularization::spectral};
  TermKind term = TermKind::laplacian;
  /// The rotated and rigid terms: the neighbourhoods of their local rigid motions.
  LocalRigidOptions local_rigid = {};
  /// Solver::lawson: its iterations (`lawson.inversion` is replaced by `inversion`).
  LawsonOptions lawson = {};
  /// A user term replacing `term` when set (D r by m, d r by 3 or empty).
  std::optional<RegularizationTerm> user_term = std::nullopt;
  bool compute_measures = true;
  /// With compute_measures: also the per-frame validity of the cage animation
  /// (winding numbers of every point against every deformed cage,
  /// self-intersections), the costliest measure on dense captures.
  bool compute_validity = true;
  /// After the fit, each frame's cage moved until it encloses that frame's
  /// input points (enclose.hpp). Off by default: it costs a few percent of
  /// mean L2 and rounds of winding numbers per frame (docs/benchmarks.md,
  /// "Points outside the cage animation").
  EncloseOptions enclose = {};
  /// After the fit (and the enclosure), each frame's cage moved outward and
  /// along itself until it neither crosses itself nor leaves any of that
  /// frame's points outside (untangle.hpp). Off by default: it costs rounds
  /// of self-intersections and winding numbers per invalid frame
  /// (docs/benchmarks.md, "Untangled cages").
  UntangleOptions untangle = {};
  /// After the fit (and the enclosure), sparse corrections of the
  /// coordinates of the points whose worst error exceeds `corrections.linf`
  /// (corrections.hpp): two more passes over the frames; the measures are
  /// then those of W + S. On by default, at kDefaultCorrectLinf (0.5% of the
  /// diagonal): max Linf 2.3 to 11 times lower on the provided cages, for 1.06
  /// to 1.32 times the encode's time (docs/benchmarks.md, "Corrected
  /// coordinates by default"); linf = 0: off, the cages' own coordinates.
  CorrectionOptions corrections = {.linf = kDefaultCorrectLinf};
  /// Frames read, mapped and measured at a time (0: all at once). The
  /// outputs are the same bits whatever the chunk; memory is O(#P m + #P chunk).
  Index chunk_frames = kDefaultChunkFrames;
  ProgressCallback progress = {};
};

/// Takes the unknowns of frames [first, first + unknowns.cols() / 3) (m by
/// 3c), called in frame order once per chunk.
using EncodeSink = std::function<void(Index first, MatrixCRef unknowns)>;

/// Wall-clock time per stage, milliseconds.
struct StageTimings {
  double coordinates = 0, selection = 0, factorisation = 0, inversion = 0, measures = 0,
         validity = 0, conditioning = 0, enclose = 0, untangle = 0, corrections = 0, total = 0;
};

struct EncodeResult {
  /// m by 3T unknowns of every frame (vertices first); empty when an
  /// EncodeSink took them.
  Eigen::MatrixXd cages;
  Eigen::MatrixXd reference_unknowns;  ///< m by 3
  Eigen::MatrixXd W;                   ///< #P by m fitting matrix
  Eigen::VectorXi rows;                ///< rows of W used by the solver (all for lsq)
  MaxVolResult selection;              ///< statistics of the selection (maxvol solvers)
  LinearInverse inverse;
  LawsonTrace lawson;                  ///< Solver::lawson: its iterations (else empty)
  Conditioning conditioning;
  SequenceMeasures measures;           ///< when compute_measures
  StageTimings timings;
  double reference_residual = 0;       ///< max_i ||(W C_R)_i - P_R,i|| / diag (nonzero for HC)
  /// When compute_measures: the reference points against the reference cage
  /// (winding numbers, points outside and how far).
  EnclosureResult enclosure;
  /// When compute_measures: the deformed cage of every frame (its vertex
  /// rows) against the input frames: points outside, points in folds,
  /// self-intersections (no point errors: `measures` has them).
  ValidityResult validity;
  /// When compute_measures with Green coordinates: the measures of the cage
  /// vertices alone, decoded by the standard Green deformation (face vectors
  /// from each deformed cage, green_unknowns), which is not the model encode
  /// fitted (free face vectors): what a decode of the vertices (cages.pc2)
  /// rebuilds. Its l2/linf are infinite when a fitted cage has a face of zero
  /// area (the deformation is undefined there).
  std::optional<SequenceMeasures> green_vertex_only;
  /// When options.enclose.enabled: points outside each frame's cage before
  /// and after the move (empty otherwise). `validity` and `measures` are
  /// those of the moved cages, which are the ones returned.
  EncloseResult enclose;
  /// When options.untangle.enabled: crossing pairs and points outside each
  /// frame's cage before and after the move (empty otherwise); `validity`,
  /// `measures` and `cages` are those of the moved cages.
  UntangleResult untangle;
  /// When options.corrections is on: the sparse changes S of the
  /// coordinates; every decoder rebuilds (W + S) C_t, and `measures` are of
  /// that. Empty otherwise.
  CoordinateCorrections corrections;
  /// When options.corrections is on: the worst point error over the frames
  /// of the first round's cages with their own coordinates W (what a tool
  /// that deforms by the cage alone shows), a fraction of the diagonal. With
  /// one round (the default) those are the cages returned.
  double uncorrected_linf_max = 0;
  /// True when the cages were fitted again to W + S (corrections.rounds >
  /// 1): `inverse` is then the map of W + S.
  bool refit = false;
};

/// Encodes a sequence (X: #P by 3T) against the reference cage (C #V by 3, CF).
/// The reference points are frame `reference_frame` of the sequence.
/// Runs the streaming encode below, keeping every frame's unknowns in `cages`.
EncodeResult encode(const Sequence& sequence, MatrixCRef C, IndexMatrixCRef CF,
                    const EncodeOptions& options = {});

/// Encodes the frames of `frames`, read `options.chunk_frames` at a time:
/// the reference frame first (coordinates, selection, factorisation need
/// only it), then one pass per Lawson solve (Solver::lawson), with
/// corrections two passes a round (each point's worst error, then the sums
/// of the points to correct; the cages fitted again to W + S between rounds),
/// then one pass that maps every chunk (a temporal term chains across chunks), hands its
/// unknowns to `sink` and accumulates the measures. With a sink, `cages` is
/// left empty; without one (an empty function) it holds every frame. Every
/// output is the same bits whatever the chunk size. Throws as the overload
/// above; a NaN or infinite frame is found when its chunk is read.
EncodeResult encode(FrameSource& frames, MatrixCRef C, IndexMatrixCRef CF, const EncodeOptions& options,
                    const EncodeSink& sink);

/// Where an encode is usable but suspect. The defaults come from the provided
/// datasets (docs/benchmarks.md): their cages give cond(W) from 287 to 1.9e3
/// (horse-gallop, horse-collapse, samba, elastic-cow), 9.8e5 (dance, still
/// usable) and 5.5e5 to 1.6e6 with Green coordinates, against 2.9e7
/// (chicken-crossing) and 3.5e8 (elephant-gallop), whose cages blow up; MVC
/// and harmonic jitter ratios are 1.4 to 4.1 on the good cages, 32 to 1,600
/// on those two.
struct QualityThresholds {
  /// Reference points the reference cage may leave outside (w <= 1/2).
  Index points_outside = 0;
  /// cond(W) above which the fit is called ill-conditioned.
  double cond_W = 1e7;
  /// jitter_ratio (cage acceleration over the motion's) above which the cage jitters.
  double jitter_ratio = 10.0;
  /// Green: the vertex-only decode's Linf max over the encoding's, above which
  /// the cage vertices alone are said not to reproduce the animation.
  double green_vertex_only_ratio = 2.0;
  /// Errors below this fraction of the diagonal count as exact (no ratio is taken).
  double error_floor = 1e-6;
};

enum class QualityIssue {
  points_outside,     ///< the reference cage leaves reference points outside
  ill_conditioned,    ///< cond(W) above the threshold
  jitter,             ///< jitter ratio above the threshold
  green_vertex_only,  ///< Green: the cage vertices alone do not reproduce the encoding
};

struct QualityWarning {
  QualityIssue issue;
  std::string text;  ///< one sentence with the measured value and the threshold
};

/// One warning per threshold an encode exceeds (empty when none; nothing for
/// measures that were not computed). The library never prints: the caller
/// shows them.
std::vector<QualityWarning> quality_warnings(const EncodeResult& result,
                                             const QualityThresholds& thresholds = {});

/// Rebuilds the points: W of P_R against (C, CF) times the unknowns of each
/// frame. `cages` is m by 3T (the unknowns as encoded), or, for Green
/// coordinates, #V by 3T: the standard Green deformation, whose face vectors
/// are each deformed face's unit normal times its stretch factor
/// (green_unknowns; exact for similarity transforms of the cage, but not the
/// free face vectors an encode fitted, so not what encode reconstructs).
/// With `corrections` (an encode's EncodeResult::corrections), the weights
/// are W + S.
Eigen::MatrixXd decode(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef cages,
                       const CoordinatesOptions& coordinates = {},
                       const std::optional<Eigen::MatrixXd>& weights = std::nullopt,
                       const CoordinateCorrections& corrections = {});

}  // namespace cager
