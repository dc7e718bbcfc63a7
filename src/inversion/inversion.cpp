// SPEC section 4: every regularization is folded into one affine map
// C_t = M b_t + offset (+ P C_{t-1}), computed once from the thin SVD of A.

#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>

#include "internal/enum_names.hpp"
#include "internal/frame_product.hpp"
#include "internal/panel_product.hpp"
#include "internal/parallel.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace cager {

std::string to_string(Regularization reg) {
  return internal::name_of(internal::kRegularizationNames, reg).value_or("?");
}

Regularization parse_regularization(std::string_view name) {
  return internal::parse_name(internal::kRegularizationNames, name, "regularization");
}

namespace {

// A tall A (k by m) as Q R by blocks of rows (TSQR): each block's Householder
// QR on its own thread, then one QR of their stacked triangles. The block
// count depends on k and m alone, never on the thread count, so the bytes do
// not either. Q is never formed: apply_q gives Q [Y; 0].
class TallQr {
 public:
  explicit TallQr(MatrixCRef A) : k_(A.rows()), m_(A.cols()) {
    constexpr Index kMaxBlocks = 4;
    const Index blocks = std::clamp<Index>(k_ / (4 * m_), 1, kMaxBlocks);  // each block >= 4m rows
    for (Index b = 0; b <= blocks; ++b) start_.push_back(k_ * b / blocks);
    blocks_.resize(static_cast<std::size_t>(blocks));
    internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
      blocks_[static_cast<std::size_t>(b)].compute(A.middleRows(start_[b], start_[b + 1] - start_[b]));
    });
    if (blocks == 1) {
      R_ = upper(blocks_[0]);
      return;
    }
    Eigen::MatrixXd stacked(blocks * m_, m_);
    for (Index b = 0; b < blocks; ++b) stacked.middleRows(b * m_, m_) = upper(blocks_[static_cast<std::size_t>(b)]);
    stack_.compute(stacked);
    R_ = upper(stack_);
  }

  const Eigen::MatrixXd& R() const { return R_; }

  /// Q [Y; 0] (k by c) for Y m by c.
  Eigen::MatrixXd apply_q(const Eigen::MatrixXd& Y) const {
    const Index blocks = static_cast<Index>(blocks_.size()), c = Y.cols();
    Eigen::MatrixXd tops;  // each block's m by c top: [Y; 0] through the stacked QR's Q
    if (blocks > 1) {
      tops = Eigen::MatrixXd::Zero(blocks * m_, c);
      tops.topRows(m_) = Y;
      tops.applyOnTheLeft(stack_.householderQ());
    }
    Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(k_, c);
    internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
      auto Zb = Z.middleRows(start_[b], start_[b + 1] - start_[b]);
      if (blocks > 1) Zb.topRows(m_) = tops.middleRows(b * m_, m_);
      else Zb.topRows(m_) = Y;
      Zb.applyOnTheLeft(blocks_[static_cast<std::size_t>(b)].householderQ());
    });
    return Z;
  }

 private:
  Eigen::MatrixXd upper(const Eigen::HouseholderQR<Eigen::MatrixXd>& qr) const {
    return qr.matrixQR().topRows(m_).triangularView<Eigen::Upper>();
  }

  Index k_, m_;
  std::vector<Index> start_;
  std::vector<Eigen::HouseholderQR<Eigen::MatrixXd>> blocks_;
  Eigen::HouseholderQR<Eigen::MatrixXd> stack_;
  Eigen::MatrixXd R_;
};

// The thin SVD A = U S V^T (k by m, k >= m) with U kept implicit: for tall
// matrices U = Q [U_R; 0] with Q R a TallQr of A and U_R S V^T the SVD of the
// m by m triangle R (level-3 QR first, then the small SVD); otherwise the SVD
// of A itself. The maps built from U are of the form X U^T, so U is never
// formed: (X U^T)^T = Q [U_R X^T; 0], one application of Q.
struct ThinSvd {
  std::optional<TallQr> qr;  // empty: U_R is U itself
  Eigen::MatrixXd UR;        // m by m (k by m without qr)
  Eigen::VectorXd s;         // m, descending
  Eigen::MatrixXd V;         // m by m

  /// X U^T (c by k) for X c by m.
  Eigen::MatrixXd times_u_transpose(const Eigen::MatrixXd& X) const {
    const Eigen::MatrixXd top = internal::panel_product(UR, X.transpose());  // U_R X^T
    return (qr ? qr->apply_q(top) : top).transpose();
  }
};

ThinSvd thin_svd(MatrixCRef A, bool need_vectors) {
  const Index k = A.rows(), m = A.cols();
  ThinSvd r;
  const unsigned flags = need_vectors ? Eigen::ComputeThinU | Eigen::ComputeThinV : 0;
  if (k > m + m / 2) {
    r.qr.emplace(A);
    Eigen::BDCSVD<Eigen::MatrixXd> svd(r.qr->R(), flags);
    r.s = svd.singularValues();
    if (need_vectors) r.V = svd.matrixV(), r.UR = svd.matrixU();
  } else {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(A, flags);
    r.s = svd.singularValues();
    if (need_vectors) r.V = svd.matrixV(), r.UR = svd.matrixU();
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
  if (o.spectrum && *o.spectrum < 0) throw InvalidInputError("inversion: spectrum threshold must be >= 0");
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

Index default_spectrum(Index m) { return std::max<Index>(20, (std::max<Index>(m, 0) + 19) / 20); }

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
        svd.times_u_transpose(svd.V * svd.s.cwiseInverse().asDiagonal());  // V S^{-1} U^T, m by (k + r)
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
      s = spectral_directions(options.spectrum.value_or(default_spectrum(m)), m);
    }
  }
  inv.regularized_directions = s;
  const Index l = m - s;
  if (l > 0) require_full_rank(svd.s.head(l), "inversion");

  // Low part: the plain data fit V_L S_L^{-1} U_L^T. M = X U^T, X m by m
  // built column block by column block (L, then K below), U applied once.
  const Eigen::MatrixXd VL_SLinv = svd.V.leftCols(l) * svd.s.head(l).cwiseInverse().asDiagonal();
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(m, m);
  X.leftCols(l) = VL_SLinv;
  if (s == 0) {
    inv.M = svd.times_u_transpose(X);
    return inv;
  }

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
  // G = G_U U^T maps b to the right-hand side of the normal equations
  // (s by k): G_U = [-lambda (D V_K)^T D V_L S_L^{-1} | (1 - lambda) S_K].
  const Eigen::MatrixXd VK_Ninv = llt.solve(VK.transpose()).transpose();  // m by s = V_K N^{-1}
  X.leftCols(l).noalias() -= lambda * VK_Ninv * (DVK.transpose() * DVL);
  X.rightCols(s) = (1.0 - lambda) * VK_Ninv * sK.asDiagonal();
  inv.M = svd.times_u_transpose(X);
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
