#pragma once
/// \file
/// Coordinate corrections: sparse changes to the coordinates of the points a
/// cage animation cannot follow, fitted to the sequence once its cages are.
///
/// Where two parts of the shape touch at the reference frame (the armpit of
/// a galloping horse; docs/benchmarks.md, "Where the worst error is"), an
/// enclosing cage has one layer around both, so their points get nearly the
/// same coordinates and no cage animation pulls them apart: the worst error
/// of every cage size sits there. The coordinates need not be the cage's,
/// though. For a point i with coordinates w_i (a row of W, m unknowns) and
/// residual r_i = q_i - w_i C over the frames (q_i its 3T input coordinates,
/// C the m by 3T fitted cages), a sparse row s_i minimising
///
///     ||r_i - s_i C||^2 + lambda ||s_i||^2
///     subject to  sum_{j < #V} s_ij = 0  and  s_i U_R = 0
///
/// (U_R the m by 3 reference unknowns) gives the point the coordinates
/// w_i + s_i. The two constraints keep what makes them cage coordinates: they
/// still sum to one over the vertices (a translated cage translates the
/// point) and still reproduce the reference point from the reference cage
/// (linear precision), so any affine map of the cage maps the point the same
/// way. The decoded points are (W + S) C_t: one sparse product more, and the
/// cage animation itself is unchanged (its validity too).
///
/// The fit needs the sequence only through three sums, accumulated chunk by
/// chunk: G = C C^T (m by m, every frame's cage), and for each corrected
/// point b_i = C r_i^T and rho_i = ||r_i||^2. Its support grows greedily
/// (orthogonal matching pursuit in Gram form): the next unknown is the one
/// whose column of C best explains what is left of the residual, |g_j| /
/// sqrt(G_jj) with g = b_i - G s_i^T, and the constrained least squares is
/// solved again on the new support, until the point's root mean square
/// residual over the frames reaches `goal` times `linf`, or
/// `max_nonzeros` unknowns are used. Points are independent, so they run in
/// parallel; the values are rounded to multiples of kCorrectionStep, as the
/// `.cager` file stores them (integers), so what the encoder measures is
/// what a decoder rebuilds.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>

namespace cager {

/// The grid of the corrections' values, 2^-16: a value is an integer q times
/// it, |q| < 2^31 (exact in float32). Rounding moves a point by at most
/// 2^-17 sum_j |c_j - o| over its nonzeros (o the cage centroid), 1.5e-4 of
/// the cage's extent for 40 nonzeros, far below the errors it corrects, and
/// lets the file code 17-bit integers instead of float32 mantissas. The
/// rounded values still sum to zero over the vertex columns exactly (the
/// largest takes what rounding left over); linear precision holds to the
/// rounding above.
inline constexpr double kCorrectionStep = 1.0 / 65536.0;

/// The encode's default threshold (EncodeOptions::corrections): points whose
/// worst error exceeds 0.5% of the diagonal are corrected.
inline constexpr double kDefaultCorrectLinf = 0.005;

struct CorrectionOptions {
  /// Correct the points whose worst error over the frames exceeds `linf`
  /// (fraction of the reference frame's bounding-box diagonal). 0: off.
  double linf = 0.0;
  /// Unknowns of one point's correction, at most; from 5 up (the two
  /// constraints take four). 40: on horse-gallop and dance 24 left the
  /// worst points at 1.5 to 2.5% of the diagonal, 40 brings them under 1%.
  Index max_nonzeros = 40;
  /// Points corrected, at most (the worst first); 0: every point above `linf`.
  Index max_points = 0;
  /// A point's support stops growing once its root mean square residual over
  /// the frames is at most goal x linf.
  double goal = 0.35;
  /// lambda = ridge x trace(G) / m: keeps the corrections small where the
  /// cage unknowns move alike.
  double ridge = 1e-6;
  /// Encode: rounds of (fit S to the cages; fit the cages again to W + S).
  /// After the first, the cages no longer bend toward the points S corrects,
  /// so every other point's error falls a little. 1 (S alone, the cage
  /// animation exactly as without corrections): with `radius` 0.1, on the
  /// 500-vertex cages by example of horse-gallop, samba, elastic-cow and
  /// dance (lsq, --correct-linf 0.0045) a third round lowers mean L2 by 5 to
  /// 8% and max Linf by up to 13% at about the same bytes, for 1.6 to 2.4
  /// times the encode's time; one round costs 1.07 to 1.25 times.
  int rounds = 1;
  /// A point's support is drawn from the unknowns within this distance of
  /// it at the reference (fraction of the diagonal; cage vertices, and Green
  /// face unknowns at their faces' centroids), so that an edit of the cage
  /// moves it with the cage around it; the 12 nearest unknowns are always
  /// in reach (a loose cage may have none within the radius). 0: any
  /// unknown, however far.
  /// 0.1: on the 500-vertex cages by example of horse-gallop, samba,
  /// elastic-cow and dance (lsq, --correct-linf 0.0045) it lowered mean L2 by
  /// 4 to 13%, max Linf by up to 36% and the .cager by 3 to 8% against no
  /// limit, whose corrections weighed vertices across the shape (up to 3.5
  /// times a grabbed vertex's move, at points over 10% of the diagonal
  /// from it); 0.05 raised horse-gallop's max Linf from 0.57 to 0.91%.
  double radius = 0.1;

  bool enabled() const { return linf > 0; }
};

/// Where the points and the unknowns are, for CorrectionOptions::radius.
struct CorrectionSites {
  Eigen::MatrixXd points;    ///< #P by 3, the points at the reference
  Eigen::MatrixXd unknowns;  ///< m by 3: the cage vertices, then (Green) each face's centroid
  bool empty() const { return points.size() == 0; }
};

/// The sites of the points P_R (#P by 3) and of the m unknowns of the cage
/// (C, CF): its vertices, then, when m = #V + #F (Green), its faces' centroids.
CorrectionSites correction_sites(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF, Index unknowns);

/// Throws InvalidInputError unless linf > 0 and finite, max_nonzeros >= 5,
/// max_points >= 0, goal, ridge and radius >= 0 and finite, rounds >= 1.
void check_correction_options(const CorrectionOptions& options);

/// The corrections S, a sparse #P by m matrix stored by rows: point
/// `points(k)` gets the values `values(offsets(k) .. offsets(k+1)-1)` at the
/// unknowns `columns(...)`. Points increase; within a point, columns increase.
struct CoordinateCorrections {
  Eigen::VectorXi points = Eigen::VectorXi();   ///< K point indices
  Eigen::VectorXi offsets = Eigen::VectorXi::Zero(1);  ///< K + 1
  Eigen::VectorXi columns = Eigen::VectorXi();  ///< nnz unknown indices
  Eigen::VectorXf values = Eigen::VectorXf();   ///< nnz values, multiples of kCorrectionStep

  Index size() const { return points.size(); }
  Index nonzeros() const { return columns.size(); }
  bool empty() const { return points.size() == 0; }
};

/// The sums a correction fit reads, for the points `points`.
struct CorrectionSums {
  Eigen::VectorXi points;  ///< K point indices, increasing
  Eigen::MatrixXd G;       ///< m by m, sum over frames of C_t C_t^T
  Eigen::MatrixXd B;       ///< m by K, b_i = sum_t C_t r_{i,t}^T
  Eigen::VectorXd rho;     ///< K, ||r_i||^2 over every frame
  Index frames = 0;
};

/// Starts the sums for `points` (increasing, in [0, #P)) and m unknowns.
CorrectionSums start_correction_sums(IndexVectorCRef points, Index unknowns);

/// Adds frames to the sums: `cages` m by 3c (their unknowns), `X` #P by 3c
/// (the input points of the same frames), W the #P by m coordinates.
void add_correction_sums(CorrectionSums& sums, MatrixCRef W, MatrixCRef cages, MatrixCRef X);

/// Frames [t0, t0 + c) of the worst error of every point: worst(i) = max of
/// itself and ||x_{i,t} - w_i C_t|| over the frames (`worst` #P, W #P by m,
/// `cages` m by 3c, X #P by 3c), the errors points_to_correct reads.
void add_worst_errors(Eigen::VectorXd& worst, MatrixCRef W, MatrixCRef cages, MatrixCRef X);

/// add_worst_errors and add_correction_sums of the same frames from one
/// product of W with the cages: `sums` may be of any points (its B and rho
/// are the bits add_correction_sums gives them). An encode's later rounds
/// accumulate the last round's points this way while they find this round's.
void add_worst_errors_and_sums(Eigen::VectorXd& worst, CorrectionSums& sums, MatrixCRef W, MatrixCRef cages,
                               MatrixCRef X);

/// The sums of `points` (increasing), each point's B column and rho taken
/// from `a` if it has the point, else from `b`; G and the frame count are
/// a's. Throws InvalidInputError if a point is in neither, or if one comes
/// from `b` and b's frame count differs from a's.
CorrectionSums merge_correction_sums(const CorrectionSums& a, const CorrectionSums& b, IndexVectorCRef points);

/// The points whose worst error `worst` (#P, over the frames, the same unit
/// as `threshold`) exceeds `threshold`, the worst `max_points` of them when
/// nonzero, in increasing order.
Eigen::VectorXi points_to_correct(const Eigen::VectorXd& worst, double threshold, Index max_points);

/// Fits the corrections from the sums. `reference_unknowns` (m by 3) and
/// `vertex_columns` (#V: the columns that sum to one) give the constraints;
/// `diagonal` the unit of `options.linf`. Throws InvalidInputError on
/// inconsistent shapes or options out of range.
/// With options.radius > 0, `sites` is required.
CoordinateCorrections fit_corrections(const CorrectionSums& sums, MatrixCRef reference_unknowns,
                                      Index vertex_columns, double diagonal, const CorrectionOptions& options,
                                      const CorrectionSites& sites = {});

/// The whole fit in memory: W (#P by m), the fitted cages (m by 3T) and the
/// input points X (#P by 3T); the points corrected are those whose worst
/// error over the frames exceeds options.linf x diagonal. Without `sites`
/// and with no face unknowns (vertex_columns = m), the sites are W U_R and U_R.
CoordinateCorrections fit_corrections(MatrixCRef W, MatrixCRef cages, MatrixCRef X, MatrixCRef reference_unknowns,
                                      Index vertex_columns, double diagonal, const CorrectionOptions& options,
                                      const CorrectionSites& sites = {});

/// Throws InvalidInputError unless `c` is a well-formed correction of a
/// `points` by `unknowns` matrix (sizes, increasing points and columns,
/// indices in range, values multiples of kCorrectionStep below 2^15 in
/// magnitude). `what` prefixes the message.
void check_corrections(const CoordinateCorrections& c, Index points, Index unknowns, const std::string& what);

/// F += S (F #P by m).
void add_corrections(const CoordinateCorrections& c, Eigen::MatrixXd& F);

}  // namespace cager
