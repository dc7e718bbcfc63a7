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

/// Singular values of W (n by m) through a square, invertible row block W_H
/// (singular_values_through in the header). CholeskyQR preconditioned by W_H:
/// the Gram matrix is formed of B, not of W, and B is well conditioned
/// whenever W_H is a good selection: B holds the identity in the rows of W_H,
/// so s_min(B) >= 1, and s_max(B) <= ||B||_F, so cond(B) <= ||B||_F (at most
/// sqrt(n m)(1 + delta) after MaxVol). The cost is two level-3 products over
/// W instead of a Householder QR of W.
Eigen::VectorXd spectrum_through(MatrixCRef W, MatrixCRef WH, MatrixCRef known_B) {
  Eigen::MatrixXd computed;
  if (known_B.size() == 0)
    computed = internal::times_inverse(W, WH);
  const MatrixCRef B = known_B.size() ? known_B : MatrixCRef(computed);
  const double frobenius = B.norm();
  if (!std::isfinite(frobenius) || frobenius > 1e4) return {};
  const Eigen::LLT<Eigen::MatrixXd> llt(internal::gram_lower(B));  // LLT reads the lower triangle
  if (llt.info() != Eigen::Success) return {};
  return singular_values(llt.matrixU() * WH);
}

void check_known_B(MatrixCRef W, IndexVectorCRef rows, MatrixCRef B, const char* what) {
  if (B.size() && (B.rows() != W.rows() || B.cols() != W.cols() || rows.size() != W.cols()))
    throw InvalidInputError(std::string(what) + ": the known coefficients are " + std::to_string(B.rows()) +
                            " by " + std::to_string(B.cols()) + ", expected those of a square selection of F (" +
                            std::to_string(W.rows()) + " by " + std::to_string(W.cols()) + ")");
}

void check_rows(MatrixCRef W, IndexVectorCRef rows, const char* what) {
  if (rows.size() > 0 && (rows.minCoeff() < 0 || rows.maxCoeff() >= W.rows()))
    throw InvalidInputError(std::string(what) + ": row index out of range [0, " + std::to_string(W.rows()) + ")");
}

}  // namespace

Eigen::VectorXd singular_values_through(MatrixCRef W, IndexVectorCRef rows, MatrixCRef B) {
  if (rows.size() != W.cols() || W.rows() <= W.cols())
    throw InvalidInputError("singular_values_through: expected a square selection (" + std::to_string(W.cols()) +
                            " rows) of a taller F, got " + std::to_string(rows.size()) + " rows of " +
                            std::to_string(W.rows()) + " by " + std::to_string(W.cols()));
  check_rows(W, rows, "singular_values_through");
  check_known_B(W, rows, B, "singular_values_through");
  return spectrum_through(W, internal::gather_rows(W, rows), B);
}

Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows) {
  return conditioning(W, rows, KnownSelection{});
}

Conditioning conditioning(MatrixCRef W, IndexVectorCRef rows, const KnownSelection& known) {
  const Eigen::VectorXd& sv_WH = known.sv_WH;
  check_known_B(W, rows, known.B, "conditioning");
  if (known.sv_W_through && rows.size() != W.cols())
    throw InvalidInputError("conditioning: a spectrum through the selection is given for " +
                            std::to_string(rows.size()) + " rows, expected a square selection (" +
                            std::to_string(W.cols()) + ")");
  Conditioning c;
  auto cond = [](const Eigen::VectorXd& s) {
    return s.size() && s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1)
                                           : std::numeric_limits<double>::infinity();
  };
  Eigen::MatrixXd WH;
  if (rows.size() > 0) {
    check_rows(W, rows, "conditioning");
    WH = internal::gather_rows(W, rows);
    if (sv_WH.size() > 0 && sv_WH.size() != std::min(WH.rows(), WH.cols()))
      throw InvalidInputError("conditioning: " + std::to_string(sv_WH.size()) +
                              " singular values given for a " + std::to_string(WH.rows()) + " by " +
                              std::to_string(WH.cols()) + " selection");
    c.sv_WH = sv_WH.size() > 0 ? sv_WH : singular_values(WH);
    c.cond_WH = cond(c.sv_WH);
    if (WH.rows() == W.cols() && W.rows() > W.cols() && std::isfinite(c.cond_WH) && c.cond_WH < 1e12)
      c.sv_W = known.sv_W_through ? *known.sv_W_through : spectrum_through(W, WH, known.B);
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
