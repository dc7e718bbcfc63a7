#pragma once
/// \file
/// The end-to-end encoder and decoder: composes coordinates, selection,
/// inversion and measures, and adds no numerics of its own.

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>
#include <cager/selection/maxvol.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <optional>
#include <string>
#include <string_view>

namespace cager {

enum class Solver {
  maxvol,      ///< A = F_H, the m MaxVol rows (the paper)
  rect_maxvol, ///< A = F[I, :] with k > m rows by rectangular maxvol
  lsq,         ///< A = F, full least squares (the baseline)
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
  MaxVolOptions maxvol = {};
  /// Rectangular maxvol: rows to select (0: 2 m).
  Index rect_rows = 0;
  /// The paper's default: sub-spectral, s = 20, lambda = 1 (with `term` = laplacian).
  InversionOptions inversion = {.regularization = Regularization::spectral};
  TermKind term = TermKind::laplacian;
  /// A user term replacing `term` when set (D r by m, d r by 3 or empty).
  std::optional<RegularizationTerm> user_term = std::nullopt;
  bool compute_measures = true;
  ProgressCallback progress = {};
};

/// Wall-clock time per stage, milliseconds.
struct StageTimings {
  double coordinates = 0, selection = 0, factorisation = 0, inversion = 0, measures = 0,
         conditioning = 0, total = 0;
};

struct EncodeResult {
  Eigen::MatrixXd cages;               ///< m by 3T unknowns of every frame (vertices first)
  Eigen::MatrixXd reference_unknowns;  ///< m by 3
  Eigen::MatrixXd F;                   ///< #P by m fitting matrix
  Eigen::VectorXi rows;                ///< rows of F used by the solver (all for lsq)
  MaxVolResult selection;              ///< statistics of the selection (maxvol solvers)
  LinearInverse inverse;
  Conditioning conditioning;
  SequenceMeasures measures;           ///< when compute_measures
  StageTimings timings;
  double reference_residual = 0;       ///< max_i ||(F C_R)_i - P_R,i|| / diag (nonzero for HC)
};

/// Encodes a sequence (X: #P by 3T) against the reference cage (C #V by 3, CF).
/// The reference points are frame `reference_frame` of the sequence.
EncodeResult encode(const Sequence& sequence, MatrixCRef C, IndexMatrixCRef CF,
                    const EncodeOptions& options = {});

/// Rebuilds the points: F of P_R against (C, CF) times the unknowns of each
/// frame. `cages` is m by 3T (the unknowns as encoded), or, for Green
/// coordinates, #V by 3T: the standard Green deformation, whose face vectors
/// are each deformed face's unit normal times its stretch factor
/// (green_unknowns; exact for similarity transforms of the cage, but not the
/// free face vectors an encode fitted, so not what encode reconstructs).
Eigen::MatrixXd decode(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF, MatrixCRef cages,
                       const CoordinatesOptions& coordinates = {},
                       const std::optional<Eigen::MatrixXd>& weights = std::nullopt);

}  // namespace cager
