#pragma once
/// \file
/// The measures of SPEC section 5. All distances are fractions of the
/// bounding-box diagonal of the reference points.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <memory>
#include <optional>

namespace cager {

struct SequenceMeasures {
  double diagonal = 0;           ///< bounding-box diagonal of P_R (the unit)
  Eigen::VectorXd l2;            ///< per frame: sqrt(mean_i e_ti^2) / diag
  Eigen::VectorXd linf;          ///< per frame: max_i e_ti / diag
  Eigen::VectorXi linf_point;    ///< per frame: the point i of that largest error (the first such)
  double l2_mean = 0, l2_max = 0, linf_mean = 0, linf_max = 0;
  /// Where linf_max is: its point (a row of the points) and frame (the
  /// first frame of the largest error); -1 when no frame was measured.
  Index worst_point = -1, worst_frame = -1;
  double jitter = 0;             ///< mean ||C_{t+1} - 2C_t + C_{t-1}|| / diag over cage vertices, interior frames
  double motion_jitter = 0;      ///< the same measure of the input points
  double jitter_ratio = 0;       ///< jitter / motion_jitter (0 if the motion has none)
  double edge_stretch_max = 0;   ///< max over frames and cage edges of |log(len_t / len_R)|
  double edge_stretch_p95 = 0;   ///< 95th percentile of the same
  double laplacian_ratio_max = 0;///< max over frames of ||L C_t||_F / ||L C_R||_F (uniform L)
};

/// Measures a cage animation.
/// \param W        #P by m fitting matrix
/// \param cages    m by 3T unknowns of every frame (the first #V rows of each frame are vertices)
/// \param X        #P by 3T input frames
/// \param C_R      #V by 3 reference cage
/// \param CF       cage faces
/// \param P_R      #P by 3 reference points (for the diagonal)
/// Frames are reconstructed in chunks, never all at once.
SequenceMeasures measure_sequence(MatrixCRef W, MatrixCRef cages, MatrixCRef X, MatrixCRef C_R,
                                  IndexMatrixCRef CF, MatrixCRef P_R);

/// measure_sequence over frames given a chunk at a time, in order: the same
/// bits whatever the chunks (measure_sequence is this with one chunk). Holds
/// O(#P + #edges x T) besides W, and the last two frames for the jitter.
class SequenceMeasuresAccumulator {
 public:
  /// W (kept by reference: it must outlive the accumulator), C_R, CF, P_R as
  /// measure_sequence; `frames`: the T frames that add() will be given.
  SequenceMeasuresAccumulator(MatrixCRef W, MatrixCRef C_R, IndexMatrixCRef CF, MatrixCRef P_R,
                              Index frames);
  ~SequenceMeasuresAccumulator();
  SequenceMeasuresAccumulator(SequenceMeasuresAccumulator&&) noexcept;
  SequenceMeasuresAccumulator& operator=(SequenceMeasuresAccumulator&&) noexcept;
  /// The next frames: cages m by 3c, X #P by 3c. InvalidInputError on bad
  /// shapes or more frames than announced.
  void add(MatrixCRef cages, MatrixCRef X);
  /// The measures, once every frame was added (InvalidInputError before).
  SequenceMeasures result() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Conditioning of W and of a row selection W_H = W[rows, :]: the numbers of
/// the paper's Figs. 6 and 9 (SPEC section 5).
///
/// Two comparisons, kept apart because they say different things. Against
/// W itself (`cond_gain`, `gain`): how much better conditioned the square
/// system is than the least-squares problem solved stably (QR or SVD); since
/// W_H is a row subset of W, interlacing gives s_k(W_H) <= s_k(W), so this
/// gain is below 1 as often as not. Against W^T W (`cond_gain_normal`,
/// `gain_normal`): the matrix the paper's Eq. 1 inverts, cond(W)^2; this is
/// the comparison of the paper's Fig. 9, where MaxVol always wins.
struct Conditioning {
  double cond_W = 0;      ///< s_1 / s_m of W
  double cond_WtW = 0;    ///< cond(W)^2: the matrix the normal equations invert
  double cond_WH = 0;     ///< s_1 / s_m of W_H (0 when no selection)
  Eigen::VectorXd sv_W;   ///< singular values of W, descending
  Eigen::VectorXd sv_WH;  ///< singular values of W_H, descending (empty when no selection)
  /// cond(W) / cond(W_H) (0 when no selection).
  double cond_gain = 0;
  /// cond(W^T W) / cond(W_H) (0 when no selection).
  double cond_gain_normal = 0;
  /// Per index k, the normalised spectra's ratio (s_k(W_H) / s_1(W_H)) / (s_k(W) / s_1(W)):
  /// 1 at k = 1, `cond_gain` at k = m (the paper's Fig. 9, bottom row; empty when no selection).
  Eigen::VectorXd gain;
  /// The same against W^T W: (s_k(W_H) / s_1(W_H)) / (s_k(W) / s_1(W))^2; `cond_gain_normal` at k = m.
  Eigen::VectorXd gain_normal;
};

/// Condition numbers, spectra and gains of W (#P by m, #P >= m) and of its
/// row selection W[rows, :] (rows: indices into W, any count >= m; empty: W alone).
/// Costs one thin SVD of W (O(#P m^2)) and one of the selection.
/// Throws InvalidInputError on a row index out of range.
Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows);

/// The singular values of W (#P by m, #P > m) through a square row selection
/// W_H = W[rows, :] (m rows), as conditioning() takes them when W_H is well
/// conditioned: W = B W_H with B = W W_H^{-1}, B^T B = R^T R (Cholesky), so
/// they are those of the m by m matrix R W_H (CholeskyQR preconditioned by
/// W_H; relative error about eps ||B||_F^2). `B`: W W_H^{-1} when known
/// (MaxVol's coefficients; empty: computed). Empty when ||B||_F exceeds 1e4
/// or the Cholesky factorisation fails: conditioning() then takes the SVD of
/// W itself. It is conditioning()'s costliest part besides the selection's
/// own SVD, given apart so that a caller can run it beside other work (the
/// pipeline does, beside the inversion's SVD) and hand the result over in
/// KnownSelection::sv_W_through. Throws InvalidInputError on bad shapes or rows.
Eigen::VectorXd singular_values_through(MatrixCRef W, IndexVectorCRef rows, MatrixCRef B);

/// What the pipeline already knows about a square selection W_H = W[rows, :],
/// so that conditioning() need not compute it again. Empty members are computed.
struct KnownSelection {
  Eigen::VectorXd sv_WH;  ///< singular values of W_H, descending (the inversion takes its SVD)
  Eigen::MatrixXd B;      ///< W W_H^{-1}, #P by m (MaxVol's coefficients, MaxVolOptions::keep_coefficients)
  /// singular_values_through(W, rows, B), computed beforehand (empty is one
  /// of its results); used, as conditioning() would compute it, only where
  /// W_H is well conditioned (cond(W_H) < 1e12).
  std::optional<Eigen::VectorXd> sv_W_through;
};

/// The same, reusing what is known of the selection.
Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows, const KnownSelection& known);

}  // namespace cager
