#include <cager/errors.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>

#include <Eigen/Cholesky>

#include "internal/panel_product.hpp"
#include "internal/rows.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cager {

namespace {

/// Mean over rows and interior frames of ||X_{t+1} - 2 X_t + X_{t-1}||, for the
/// first `rows` rows of each frame of a (rows_total by 3T) matrix.
double mean_acceleration(MatrixCRef X, Index rows) {
  const Index T = X.cols() / 3;
  if (T < 3 || rows == 0) return 0.0;
  double sum = 0.0;
  for (Index t = 1; t + 1 < T; ++t) {
    const auto acc = X.block(0, 3 * (t + 1), rows, 3) - 2.0 * X.block(0, 3 * t, rows, 3) +
                     X.block(0, 3 * (t - 1), rows, 3);
    sum += acc.rowwise().norm().sum();
  }
  return sum / (static_cast<double>(rows) * static_cast<double>(T - 2));
}

}  // namespace

SequenceMeasures measure_sequence(MatrixCRef W, MatrixCRef cages, MatrixCRef X, MatrixCRef C_R,
                                  IndexMatrixCRef CF, MatrixCRef P_R) {
  const Index n = W.rows(), m = W.cols(), nv = C_R.rows();
  const Index T = X.cols() / 3;
  if (X.rows() != n || X.cols() % 3 != 0 || cages.rows() != m || cages.cols() != X.cols() ||
      P_R.rows() != n || nv > m)
    throw InvalidInputError("measure_sequence: inconsistent shapes (F " + std::to_string(n) +
                            " by " + std::to_string(m) + ", cages " +
                            std::to_string(cages.rows()) + " by " + std::to_string(cages.cols()) +
                            ", frames " + std::to_string(X.rows()) + " by " +
                            std::to_string(X.cols()) + ")");
  SequenceMeasures r;
  r.diagonal = bounding_box_diagonal(P_R);
  const double diag = r.diagonal > 0 ? r.diagonal : 1.0;
  r.l2.resize(T);
  r.linf.resize(T);

  // Reconstruct a chunk of frames at a time: one product per chunk, bounded memory.
  const Index chunk = std::max<Index>(1, std::min<Index>(T, (Index{1} << 24) / std::max<Index>(1, 3 * n)));
  for (Index t0 = 0; t0 < T; t0 += chunk) {
    const Index tc = std::min(chunk, T - t0);
    Eigen::MatrixXd Q = internal::panel_product(W, cages.middleCols(3 * t0, 3 * tc));
    Q -= X.middleCols(3 * t0, 3 * tc);
    for (Index t = 0; t < tc; ++t) {
      const Eigen::VectorXd e2 = Q.middleCols(3 * t, 3).rowwise().squaredNorm();
      r.l2(t0 + t) = std::sqrt(e2.mean()) / diag;
      r.linf(t0 + t) = std::sqrt(e2.maxCoeff()) / diag;
    }
  }
  if (T > 0) {
    r.l2_mean = r.l2.mean();
    r.l2_max = r.l2.maxCoeff();
    r.linf_mean = r.linf.mean();
    r.linf_max = r.linf.maxCoeff();
  }

  // Jitter of the cage vertices against the motion's own acceleration.
  r.jitter = mean_acceleration(cages, nv) / diag;
  r.motion_jitter = mean_acceleration(X, n) / diag;
  r.jitter_ratio = r.motion_jitter > 0 ? r.jitter / r.motion_jitter : 0.0;

  // Edge stretch |log(len_t / len_R)| over every frame and cage edge.
  const Eigen::MatrixXi E = edges(CF);
  std::vector<double> stretch;
  stretch.reserve(static_cast<std::size_t>(E.rows() * T));
  Eigen::VectorXd len_R(E.rows());
  for (Index e = 0; e < E.rows(); ++e) len_R(e) = (C_R.row(E(e, 0)) - C_R.row(E(e, 1))).norm();
  for (Index t = 0; t < T; ++t) {
    const auto Ct = cages.middleCols(3 * t, 3);
    for (Index e = 0; e < E.rows(); ++e) {
      const double len = (Ct.row(E(e, 0)) - Ct.row(E(e, 1))).norm();
      stretch.push_back(len > 0 && len_R(e) > 0 ? std::abs(std::log(len / len_R(e)))
                                                : std::numeric_limits<double>::infinity());
    }
  }
  if (!stretch.empty()) {
    r.edge_stretch_max = *std::max_element(stretch.begin(), stretch.end());
    const auto k = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(stretch.size()))) - 1;
    std::nth_element(stretch.begin(), stretch.begin() + static_cast<std::ptrdiff_t>(k), stretch.end());
    r.edge_stretch_p95 = stretch[k];
  }

  // Laplacian growth ||L C_t|| / ||L C_R|| (uniform Laplacian of the cage).
  const Eigen::SparseMatrix<double> L = uniform_laplacian(nv, CF);
  const double ref = (L * C_R).norm();
  for (Index t = 0; t < T; ++t) {
    const double v = (L * cages.block(0, 3 * t, nv, 3)).norm();
    r.laplacian_ratio_max = std::max(r.laplacian_ratio_max, ref > 0 ? v / ref : 0.0);
  }
  return r;
}

namespace {

/// Singular values of W (n by m) through a square, invertible row block W_H:
/// W = B W_H with B = W W_H^{-1}, and B^T B = R^T R (Cholesky), so W = Q R W_H
/// with Q orthonormal and the singular values of W are those of the m by m
/// matrix R W_H. This is CholeskyQR preconditioned by W_H: the Gram matrix is
/// formed of B, not of W, and B is well conditioned whenever W_H is a good
/// selection: B holds the identity in the rows of W_H, so s_min(B) >= 1, and
/// s_max(B) <= ||B||_F, so cond(B) <= ||B||_F (at most sqrt(n m)(1 + delta)
/// after MaxVol). The singular values then carry a relative error of about
/// eps ||B||_F^2, and the cost is two level-3 products over W instead of a
/// Householder QR of W. Empty when ||B||_F is too large for that bound to be
/// useful or the factorisation fails: the caller falls back to QR.
Eigen::VectorXd singular_values_through(MatrixCRef W, MatrixCRef WH, const Eigen::MatrixXd& known_B) {
  const Index m = W.cols();
  Eigen::MatrixXd computed;
  if (known_B.size() == 0)
    computed = internal::times_inverse(W, WH);
  const Eigen::MatrixXd& B = known_B.size() ? known_B : computed;
  const double frobenius = B.norm();
  if (!std::isfinite(frobenius) || frobenius > 1e4) return {};
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
  G.selfadjointView<Eigen::Lower>().rankUpdate(B.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(G);
  if (llt.info() != Eigen::Success) return {};
  return singular_values(llt.matrixU() * WH);
}

}  // namespace

Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows) {
  return conditioning(W, rows, KnownSelection{});
}

Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows, const KnownSelection& known) {
  const Eigen::VectorXd& sv_WH = known.sv_WH;
  if (known.B.size() && (known.B.rows() != W.rows() || known.B.cols() != W.cols() || rows.size() != W.cols()))
    throw InvalidInputError("conditioning: the known coefficients are " + std::to_string(known.B.rows()) +
                            " by " + std::to_string(known.B.cols()) + ", expected those of a square selection of F (" +
                            std::to_string(W.rows()) + " by " + std::to_string(W.cols()) + ")");
  Conditioning c;
  auto cond = [](const Eigen::VectorXd& s) {
    return s.size() && s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1)
                                           : std::numeric_limits<double>::infinity();
  };
  Eigen::MatrixXd WH;
  if (rows.size() > 0) {
    if (rows.minCoeff() < 0 || rows.maxCoeff() >= W.rows())
      throw InvalidInputError("conditioning: row index out of range [0, " + std::to_string(W.rows()) + ")");
    WH = internal::gather_rows(W, rows);
    if (sv_WH.size() > 0 && sv_WH.size() != std::min(WH.rows(), WH.cols()))
      throw InvalidInputError("conditioning: " + std::to_string(sv_WH.size()) +
                              " singular values given for a " + std::to_string(WH.rows()) + " by " +
                              std::to_string(WH.cols()) + " selection");
    c.sv_WH = sv_WH.size() > 0 ? sv_WH : singular_values(WH);
    c.cond_WH = cond(c.sv_WH);
    if (WH.rows() == W.cols() && W.rows() > W.cols() && std::isfinite(c.cond_WH) && c.cond_WH < 1e12)
      c.sv_W = singular_values_through(W, WH, known.B);
  }
  if (c.sv_W.size() == 0) c.sv_W = singular_values(W);
  c.cond_W = cond(c.sv_W);
  c.cond_WtW = c.cond_W * c.cond_W;
  if (rows.size() > 0) {
    c.cond_gain = c.cond_W / c.cond_WH;
    c.cond_gain_normal = c.cond_WtW / c.cond_WH;
    // Normalised spectra (s_k / s_1): their ratio is scale-free, so systems
    // whose columns differ in scale (Green's face part) compare on one axis.
    const Index k = std::min(c.sv_W.size(), c.sv_WH.size());
    if (k > 0 && c.sv_W(0) > 0 && c.sv_WH(0) > 0) {
      const Eigen::ArrayXd f = c.sv_W.head(k).array() / c.sv_W(0);
      const Eigen::ArrayXd h = c.sv_WH.head(k).array() / c.sv_WH(0);
      c.gain = h / f;
      c.gain_normal = h / f.square();
    }
  }
  return c;
}

}  // namespace cager
