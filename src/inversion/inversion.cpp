// SPEC section 4: every regularization is folded into one affine map
// C_t = M b_t + offset (+ P C_{t-1}), computed once from the thin SVD of A.

#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>

#include "internal/enum_names.hpp"
#include "internal/frame_product.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <string>

namespace cager {

std::string to_string(Regularization reg) {
  return internal::name_of(internal::kRegularizationNames, reg).value_or("?");
}

Regularization parse_regularization(std::string_view name) {
  return internal::parse_name(internal::kRegularizationNames, name, "regularization");
}

namespace {

struct ThinSvd {
  Eigen::MatrixXd U;  // k by m
  Eigen::VectorXd s;  // m, descending
  Eigen::MatrixXd V;  // m by m
};

// For tall matrices a Householder QR first (level-3, blocked) leaves only the
// m by m triangle for the SVD; U is recovered as Q U_R.
ThinSvd thin_svd(MatrixCRef A, bool need_vectors) {
  const Index k = A.rows(), m = A.cols();
  ThinSvd r;
  const unsigned flags = need_vectors ? Eigen::ComputeThinU | Eigen::ComputeThinV : 0;
  if (k > m + m / 2) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    const Eigen::MatrixXd R = qr.matrixQR().topRows(m).triangularView<Eigen::Upper>();
    Eigen::BDCSVD<Eigen::MatrixXd> svd(R, flags);
    r.s = svd.singularValues();
    if (need_vectors) {
      r.V = svd.matrixV();
      r.U = Eigen::MatrixXd::Zero(k, m);
      r.U.topRows(m) = svd.matrixU();
      r.U.applyOnTheLeft(qr.householderQ());
    }
  } else {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(A, flags);
    r.s = svd.singularValues();
    if (need_vectors) {
      r.V = svd.matrixV();
      r.U = svd.matrixU();
    }
  }
  return r;
}

void check_inputs(MatrixCRef A, const RegularizationTerm& term, const InversionOptions& o) {
  const Index m = A.cols();
  if (m == 0 || A.rows() < m)
    throw InvalidInputError("inversion: the fitting matrix must be k by m with k >= m (got " +
                            std::to_string(A.rows()) + " by " + std::to_string(m) + ")");
  if (!A.allFinite()) throw InvalidInputError("inversion: fitting matrix has NaN or Inf");
  if (o.regularization == Regularization::none) return;
  if (term.D.cols() != m)
    throw InvalidInputError("inversion: term D has " + std::to_string(term.D.cols()) +
                            " columns, expected m = " + std::to_string(m));
  if (term.d.size() != 0 && (term.d.rows() != term.D.rows() || term.d.cols() != 3))
    throw InvalidInputError("inversion: term target d must be " + std::to_string(term.D.rows()) +
                            " by 3");
  if (term.frame_targets.size() != 0 &&
      (term.frame_targets.rows() != term.D.rows() || term.frame_targets.cols() % 3 != 0))
    throw InvalidInputError("inversion: term frame targets must be " + std::to_string(term.D.rows()) +
                            " by 3T");
  if (term.frame_targets.size() != 0 && term.temporal)
    throw InvalidInputError("inversion: a term cannot be both temporal and frame-dependent");
  if (!(o.lambda >= 0.0 && o.lambda <= 1.0))
    throw InvalidInputError("inversion: lambda must be in [0, 1]");
  if (!(o.mu >= 0.0)) throw InvalidInputError("inversion: mu must be >= 0");
  if (o.spectrum < 0) throw InvalidInputError("inversion: spectrum threshold must be >= 0");
  if (!(o.spectrum_tau >= 0.0 && o.spectrum_tau < 1.0))
    throw InvalidInputError("inversion: spectrum tau must be in [0, 1)");
}

void require_full_rank(const Eigen::VectorXd& s, const char* what) {
  const double tol = 1e-14 * s(0) * static_cast<double>(s.size());
  if (!(s(s.size() - 1) > tol))
    throw SolverError(std::string(what) + ": the fitting matrix is rank deficient (s_min = " +
                      std::to_string(s(s.size() - 1)) + ", s_max = " + std::to_string(s(0)) +
                      "); regularize or use another cage");
}

}  // namespace

Index spectral_directions(Index spectrum, Index m) {
  // With lambda = 1 a regularized direction takes nothing from the data: the
  // count is meant for the ill-determined tail of a large cage's spectrum,
  // and regularizing most (or all) of a small cage's spectrum replaces the
  // fit by the term's minimiser (all-zero cages for the Laplacian when s >= m).
  return std::clamp<Index>(m - spectrum, 0, spectrum);
}

Eigen::VectorXd singular_values(MatrixCRef A) {
  if (A.rows() < A.cols()) return thin_svd(A.transpose(), false).s;
  return thin_svd(A, false).s;
}

LinearInverse precompute_inverse(MatrixCRef A, const RegularizationTerm& term,
                                 const InversionOptions& options) {
  check_inputs(A, term, options);
  const Index k = A.rows(), m = A.cols();
  LinearInverse inv;
  inv.offset = Eigen::MatrixXd::Zero(m, 3);

  if (options.regularization == Regularization::global) {
    // argmin ||A C - b||^2 + mu ||D C - d||^2 as the least-squares solution of
    // the stacked system [A; sqrt(mu) D] (never forming A^T A: its condition
    // number is cond(A)^2).
    const Index r = term.D.rows();
    const double w = std::sqrt(options.mu);
    Eigen::MatrixXd S(k + r, m);
    S.topRows(k) = A;
    S.bottomRows(r) = w * Eigen::MatrixXd(term.D);
    const ThinSvd svd = thin_svd(S, true);
    inv.singular_values = singular_values(A);
    require_full_rank(svd.s, "global regularization");
    const Eigen::MatrixXd pinv =
        svd.V * svd.s.cwiseInverse().asDiagonal() * svd.U.transpose();  // m by (k + r)
    inv.M = pinv.leftCols(k);
    if (term.temporal) inv.previous = w * pinv.rightCols(r) * Eigen::MatrixXd(term.D);
    else if (term.frame_targets.size() != 0) inv.frame_offsets = w * pinv.rightCols(r) * term.frame_targets;
    else if (term.d.size() != 0) inv.offset = w * pinv.rightCols(r) * term.d;
    inv.regularized_directions = m;
    return inv;
  }

  const ThinSvd svd = thin_svd(A, true);
  inv.singular_values = svd.s;
  Index s = 0;
  if (options.regularization == Regularization::spectral && options.lambda > 0.0) {
    if (options.spectrum_tau > 0.0) {
      for (Index i = 0; i < m; ++i)
        if (svd.s(i) < options.spectrum_tau * svd.s(0)) ++s;
    } else {
      s = spectral_directions(options.spectrum, m);
    }
  }
  inv.regularized_directions = s;
  const Index l = m - s;
  if (l > 0) require_full_rank(svd.s.head(l), "inversion");

  // Low part: the plain data fit V_L S_L^{-1} U_L^T.
  const Eigen::MatrixXd VL_SLinv = svd.V.leftCols(l) * svd.s.head(l).cwiseInverse().asDiagonal();
  inv.M = VL_SLinv * svd.U.leftCols(l).transpose();
  if (s == 0) return inv;

  // High part: minimise lambda ||D (V_L g_L + V_K g_K) - d||^2
  //                    + (1 - lambda) ||S_K g_K - U_K^T b||^2 over g_K.
  const double lambda = options.lambda;
  const Eigen::MatrixXd VK = svd.V.rightCols(s);
  const Eigen::VectorXd sK = svd.s.tail(s);
  const Eigen::MatrixXd DVK = term.D * VK;          // r by s
  const Eigen::MatrixXd DVL = term.D * VL_SLinv;    // r by l (already scaled by S_L^{-1})
  Eigen::MatrixXd N = lambda * DVK.transpose() * DVK;
  N.diagonal() += (1.0 - lambda) * sK.cwiseAbs2();
  Eigen::LLT<Eigen::MatrixXd> llt(N);
  const double scale = std::max(N.diagonal().maxCoeff(), 1e-300);
  // A lambda = 1 term can be blind to some high directions (D V_K rank
  // deficient): add a tiny ridge then, and report it.
  Eigen::JacobiSVD<Eigen::MatrixXd> nsvd(N);
  const Eigen::VectorXd nsv = nsvd.singularValues();
  if (llt.info() != Eigen::Success || nsv(nsv.size() - 1) <= 1e-12 * nsv(0)) {
    N.diagonal().array() += options.ridge * scale + 1e-12 * nsv(0);
    llt.compute(N);
    inv.ridge_added = true;
    if (llt.info() != Eigen::Success)
      throw SolverError("sub-spectral regularization: normal matrix is not positive definite");
  }
  // G maps b to the right-hand side of the normal equations (s by k).
  Eigen::MatrixXd G = (1.0 - lambda) * sK.asDiagonal() * svd.U.rightCols(s).transpose();
  G.noalias() -= lambda * (DVK.transpose() * DVL) * svd.U.leftCols(l).transpose();
  const Eigen::MatrixXd VK_Ninv = llt.solve(VK.transpose()).transpose();  // m by s = V_K N^{-1}
  inv.M.noalias() += VK_Ninv * G;
  const Eigen::MatrixXd to_target = lambda * VK_Ninv * DVK.transpose();  // m by r
  if (term.temporal) inv.previous = to_target * Eigen::MatrixXd(term.D);
  else if (term.frame_targets.size() != 0) inv.frame_offsets = to_target * term.frame_targets;
  else if (term.d.size() != 0) inv.offset = to_target * term.d;
  return inv;
}

Eigen::MatrixXd apply_inverse(const LinearInverse& inverse, MatrixCRef B, MatrixCRef initial, Index first_frame) {
  const Index m = inverse.M.rows();
  if (B.rows() != inverse.M.cols() || B.cols() % 3 != 0)
    throw InvalidInputError("apply_inverse: targets must be " + std::to_string(inverse.M.cols()) +
                            " by 3T (got " + std::to_string(B.rows()) + " by " +
                            std::to_string(B.cols()) + ")");
  const Index T = B.cols() / 3;
  const bool temporal = inverse.previous.size() != 0;
  const bool per_frame = inverse.frame_offsets.size() != 0;
  if (first_frame < 0 || (per_frame && inverse.frame_offsets.cols() < 3 * (first_frame + T)))
    throw InvalidInputError("apply_inverse: the map was built for " +
                            std::to_string(inverse.frame_offsets.cols() / 3) + " frames, got frames [" +
                            std::to_string(first_frame) + ", " + std::to_string(first_frame + T) + ")");
  if (temporal && (initial.rows() != m || initial.cols() != 3))
    throw InvalidInputError("apply_inverse: a temporal map needs the initial m by 3 unknowns");
  // Frame by frame (frame_product.hpp): the unknowns of a frame are the same
  // bits whether it is mapped alone, in a chunk or with the whole sequence,
  // and a chunk's first frame chains from the `initial` its caller carried.
  Eigen::MatrixXd C = internal::frame_products(inverse.M, B);
  Eigen::MatrixXd previous = temporal ? Eigen::MatrixXd(initial) : Eigen::MatrixXd();
  Eigen::MatrixXd pushed;
  for (Index t = 0; t < T; ++t) {
    auto Ct = C.middleCols(3 * t, 3);
    Ct += inverse.offset;
    if (per_frame) Ct += inverse.frame_offsets.middleCols(3 * (first_frame + t), 3);
    if (temporal) {
      internal::frame_products(inverse.previous, previous, pushed);
      Ct += pushed;
      previous = Ct;
    }
  }
  return C;
}

}  // namespace cager
