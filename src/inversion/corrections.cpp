// Coordinate corrections: the sums, the greedy constrained fit of each
// point's sparse row, and the matrix they change (corrections.hpp).
//
// The sums are added frame by frame, every coefficient one chain of
// additions in frame order, so a chunked pass gives the bits of a whole one.

#include <cager/errors.hpp>
#include <cager/inversion/corrections.hpp>

#include "internal/frame_product.hpp"
#include "internal/parallel.hpp"
#include "internal/rows.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace cager {

namespace {

/// With a radius, a point may always draw on this many of the unknowns
/// nearest to it: enough freedom beyond the four constraints.
constexpr Index kNearestUnknowns = 12;

/// The m by 4 constraint matrix E of s E = 0: the vertex columns' indicator
/// (partition of unity) and the reference unknowns, their vertex rows
/// centred (s sums to zero over them, so the centre changes nothing) and all
/// scaled by the diagonal, so that the rank test compares like with like.
Eigen::MatrixXd constraint_matrix(MatrixCRef U_R, Index vertex_columns, double diagonal) {
  const Index m = U_R.rows();
  Eigen::MatrixXd E(m, 4);
  E.col(0).setZero();
  E.col(0).head(vertex_columns).setOnes();
  const Eigen::RowVector3d centre =
      vertex_columns > 0 ? Eigen::RowVector3d(U_R.topRows(vertex_columns).colwise().mean()) : Eigen::RowVector3d::Zero();
  E.rightCols(3) = U_R;
  E.topRows(vertex_columns).rightCols(3).rowwise() -= centre;
  E.rightCols(3) /= diagonal > 0 ? diagonal : 1.0;
  return E;
}

/// out (m by k) += sum over the frames t of U_t Y_t^T, U = `cages` (m by
/// 3c), Y k by 3c: column q of out gains U_t y_{q,t}^T. Each coefficient is
/// one chain of additions, frame by frame, so chunks give the bits of a
/// whole pass. Columns run in parallel (independent outputs).
void add_frame_outer_products(Eigen::MatrixXd& out, MatrixCRef cages, MatrixCRef Y) {
  const Index m = cages.rows(), c = cages.cols() / 3;
  internal::parallel_for(Y.rows(), [&](std::ptrdiff_t q) {
    double* o = out.col(q).data();
    for (Index t = 0; t < c; ++t) {
      const double y0 = Y(q, 3 * t), y1 = Y(q, 3 * t + 1), y2 = Y(q, 3 * t + 2);
      const double* a0 = cages.col(3 * t).data();
      const double* a1 = cages.col(3 * t + 1).data();
      const double* a2 = cages.col(3 * t + 2).data();
      for (Index i = 0; i < m; ++i) {
        double v = o[i];
        v += a0[i] * y0;
        v += a1[i] * y1;
        v += a2[i] * y2;
        o[i] = v;
      }
    }
  });
}

struct PointFit {
  std::vector<int> columns;
  std::vector<double> values;
};

/// One point's greedy fit: the support J grows one unknown at a time (the
/// one whose column best explains what is left, g = b - G s), and after each
/// step the ridge least squares on J under s E_J = 0 is solved again:
///   minimise s^T (G_J + lambda I) s - 2 s^T b_J  subject to  E_J^T s = 0.
/// With H = G_J + lambda I = L L^T (L grown by one row a step), Y = L^{-1} E_J
/// and y = L^{-1} b_J, s = L^{-T} w where w is the part of y orthogonal to
/// the columns of Y V (V a basis of E_J's row space, at most 4 columns; a QR
/// of that p by r matrix): O(p^2) a step, not a fresh factorisation. The
/// best support seen is kept.
PointFit fit_point(const Eigen::MatrixXd& G, Eigen::VectorXd free_weight,
                   const Eigen::Ref<const Eigen::VectorXd>& b, double rho, const Eigen::MatrixXd& E, double lambda,
                   double target_sq, Index max_nonzeros) {
  const Index m = G.rows(), limit = std::min(max_nonzeros, m);
  std::vector<int> J;
  // free_weight: 1 / G_jj of the unknowns still free (0 once taken, out of
  // reach, or where G_jj <= 0); the score of j is g_j^2 / G_jj.
  bool full_rank = false;  // E_J has rank 4: its row space is all of R^4 from then on
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(limit, limit);  // lower triangle: H = L L^T
  Eigen::MatrixXd Y(limit, 4);                              // L^{-1} E_J
  Eigen::MatrixXd GJ(m, limit);                             // G's columns J, for g = b - G_J s
  Eigen::VectorXd y(limit), bJ(limit), l(limit), s(limit);
  Eigen::Matrix4d EtE = Eigen::Matrix4d::Zero();
  Eigen::VectorXd g = b;  // b - G s: what is left to explain
  PointFit best;
  double best_f = rho;
  while (static_cast<Index>(J.size()) < limit && best_f > target_sq) {
    Index next = -1;
    const double score = (g.array().square() * free_weight.array()).maxCoeff(&next);
    if (!(score > 0)) {  // nothing left to explain (or all taken): the first free unknown, as a strict scan
      next = -1;
      for (Index j = 0; j < m && next < 0; ++j)
        if (free_weight(j) > 0) next = j;
    }
    if (next < 0) break;
    free_weight(next) = 0;
    // L's new row: l = L^{-1} H_{J,next}, d = sqrt(H_{next,next} - l.l).
    const Index p = static_cast<Index>(J.size());
    for (Index a = 0; a < p; ++a) l(a) = G(J[static_cast<std::size_t>(a)], next);
    L.topLeftCorner(p, p).triangularView<Eigen::Lower>().solveInPlace(l.head(p));
    const double d2 = G(next, next) + lambda - l.head(p).squaredNorm();
    if (!(d2 > 1e-14 * (G(next, next) + lambda))) continue;  // dependent on J already: adds nothing
    const double d = std::sqrt(d2);
    L.row(p).head(p) = l.head(p).transpose();
    L(p, p) = d;
    Y.row(p) = (E.row(next) - l.head(p).transpose() * Y.topRows(p)) / d;
    bJ(p) = b(next);
    y(p) = (b(next) - l.head(p).dot(y.head(p))) / d;
    EtE += E.row(next).transpose() * E.row(next);
    GJ.col(p) = G.col(next);
    J.push_back(static_cast<int>(next));
    const Index q = p + 1;
    // The row space of E_J (its rank r): s E_J = 0 is r constraints. Rows
    // only add to E^T E, so once it has rank 4 it keeps it: V = I.
    Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 4> V(4, 0);
    if (full_rank) {
      V = Eigen::Matrix4d::Identity();
    } else {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(EtE);
      const double top = eig.eigenvalues().maxCoeff();
      for (int k = 3; k >= 0; --k)
        if (eig.eigenvalues()(k) > 1e-20 * top) {
          V.conservativeResize(4, V.cols() + 1);
          V.col(V.cols() - 1) = eig.eigenvectors().col(k);
        }
      full_rank = V.cols() == 4;
    }
    if (q - V.cols() <= 0) continue;  // no freedom yet: keep picking
    // w = y - Y mu, the part of y orthogonal to Y's columns on that row
    // space, by a QR of Y V (not the normal equations, which square Y's
    // condition number when G_J is nearly singular).
    Eigen::VectorXd w = y.head(q);
    if (V.cols() > 0) {
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Y.topRows(q) * V);
      w.applyOnTheLeft(qr.householderQ().adjoint());
      w.head(V.cols()).setZero();
      w.applyOnTheLeft(qr.householderQ());
    }
    s.head(q) = L.topLeftCorner(q, q).triangularView<Eigen::Lower>().transpose().solve(w);
    // f = rho - 2 s.b_J + s^T G_J s, and H s = b_J - E_J mu with s^T E_J = 0
    // gives s^T G_J s = s.b_J - lambda |s|^2.
    const double sb = s.head(q).dot(bJ.head(q));
    const double f = rho - sb - lambda * s.head(q).squaredNorm();
    g = b;
    g.noalias() -= GJ.leftCols(q) * s.head(q);
    if (f < best_f && std::isfinite(f)) {
      best_f = f;
      best.columns = J;
      best.values.assign(s.data(), s.data() + q);
    }
  }
  return best;
}

}  // namespace

void check_correction_options(const CorrectionOptions& o) {
  if (!(o.linf > 0) || !std::isfinite(o.linf) || o.max_nonzeros < 5 || o.max_points < 0 || !(o.goal >= 0) ||
      !std::isfinite(o.goal) || !(o.ridge >= 0) || !std::isfinite(o.ridge) || o.rounds < 1 || !(o.radius >= 0) ||
      !std::isfinite(o.radius))
    throw InvalidInputError("corrections: linf must be > 0 and finite, max_nonzeros >= 5, max_points >= 0, goal, "
                            "ridge and radius >= 0 and finite, rounds >= 1");
}

CorrectionSums start_correction_sums(IndexVectorCRef points, Index unknowns) {
  CorrectionSums s;
  s.points = points;
  s.G = Eigen::MatrixXd::Zero(unknowns, unknowns);
  s.B = Eigen::MatrixXd::Zero(unknowns, points.size());
  s.rho = Eigen::VectorXd::Zero(points.size());
  return s;
}

namespace {

/// G, and B and rho of the residuals R (K by 3c, the rows of s.points).
void add_residual_sums(CorrectionSums& s, MatrixCRef cages, MatrixCRef R) {
  add_frame_outer_products(s.G, cages, cages);
  if (R.rows() > 0) {
    add_frame_outer_products(s.B, cages, R);
    internal::parallel_for(R.rows(), [&](std::ptrdiff_t k) {
      double rho = s.rho(k);
      for (Index j = 0; j < R.cols(); ++j) rho += R(k, j) * R(k, j);
      s.rho(k) = rho;
    });
  }
  s.frames += cages.cols() / 3;
}

void check_sums_inputs(const CorrectionSums& s, MatrixCRef W, MatrixCRef cages, MatrixCRef X, const char* what) {
  const Index m = s.G.rows(), K = s.points.size();
  if (W.cols() != m || cages.rows() != m || cages.cols() % 3 != 0 || X.rows() != W.rows() ||
      X.cols() != cages.cols() || s.B.cols() != K || s.rho.size() != K)
    throw InvalidInputError(std::string(what) + ": W (#P by m), cages (m by 3c), X (#P by 3c) and the sums do not agree");
  if (K > 0 && (s.points.minCoeff() < 0 || s.points.maxCoeff() >= W.rows()))
    throw InvalidInputError(std::string(what) + ": a point index is out of range");
}

void update_worst(Eigen::VectorXd& worst, const Eigen::MatrixXd& R) {
  for (Index t = 0; t < R.cols() / 3; ++t) worst = worst.cwiseMax(R.middleCols(3 * t, 3).rowwise().norm());
}

}  // namespace

void add_correction_sums(CorrectionSums& s, MatrixCRef W, MatrixCRef cages, MatrixCRef X) {
  check_sums_inputs(s, W, cages, X, "add_correction_sums");
  // Each residual coefficient is one chain over the depth (frame_product.hpp),
  // so these rows are the bits of the same rows of a product of all of W.
  Eigen::MatrixXd R = internal::gather_rows(X, s.points);
  if (s.points.size() > 0) R -= internal::frame_products(internal::gather_rows(W, s.points), cages);
  add_residual_sums(s, cages, R);
}

void add_worst_errors(Eigen::VectorXd& worst, MatrixCRef W, MatrixCRef cages, MatrixCRef X) {
  if (worst.size() != W.rows() || cages.rows() != W.cols() || cages.cols() % 3 != 0 || X.rows() != W.rows() ||
      X.cols() != cages.cols())
    throw InvalidInputError("add_worst_errors: worst (#P), W (#P by m), cages (m by 3c) and X (#P by 3c) do not agree");
  update_worst(worst, X - internal::frame_products(W, cages));
}

void add_worst_errors_and_sums(Eigen::VectorXd& worst, CorrectionSums& s, MatrixCRef W, MatrixCRef cages,
                               MatrixCRef X) {
  check_sums_inputs(s, W, cages, X, "add_worst_errors_and_sums");
  if (worst.size() != W.rows()) throw InvalidInputError("add_worst_errors_and_sums: worst must have #P entries");
  Eigen::MatrixXd R = X;
  R -= internal::frame_products(W, cages);
  update_worst(worst, R);
  add_residual_sums(s, cages, internal::gather_rows(R, s.points));
}

CorrectionSums merge_correction_sums(const CorrectionSums& a, const CorrectionSums& b, IndexVectorCRef points) {
  CorrectionSums s = start_correction_sums(points, a.G.rows());
  s.G = a.G;
  s.frames = a.frames;
  Index ia = 0, ib = 0;
  for (Index k = 0; k < points.size(); ++k) {
    const int p = points(k);
    if (k > 0 && p <= points(k - 1)) throw InvalidInputError("merge_correction_sums: the points must increase");
    while (ia < a.points.size() && a.points(ia) < p) ++ia;
    while (ib < b.points.size() && b.points(ib) < p) ++ib;
    if (ia < a.points.size() && a.points(ia) == p) {
      s.B.col(k) = a.B.col(ia);
      s.rho(k) = a.rho(ia);
    } else if (ib < b.points.size() && b.points(ib) == p) {
      if (b.frames != a.frames || b.B.rows() != a.G.rows())
        throw InvalidInputError("merge_correction_sums: the two sums are not of the same frames and unknowns");
      s.B.col(k) = b.B.col(ib);
      s.rho(k) = b.rho(ib);
    } else {
      throw InvalidInputError("merge_correction_sums: point " + std::to_string(p) + " is in neither sum");
    }
  }
  return s;
}

Eigen::VectorXi points_to_correct(const Eigen::VectorXd& worst, double threshold, Index max_points) {
  std::vector<int> above;
  for (Index i = 0; i < worst.size(); ++i)
    if (worst(i) > threshold) above.push_back(static_cast<int>(i));
  if (max_points > 0 && static_cast<Index>(above.size()) > max_points) {
    // The worst first, ties by index; then back in increasing order.
    std::stable_sort(above.begin(), above.end(), [&](int a, int b) { return worst(a) > worst(b); });
    above.resize(static_cast<std::size_t>(max_points));
    std::sort(above.begin(), above.end());
  }
  return Eigen::Map<Eigen::VectorXi>(above.data(), static_cast<Index>(above.size()));
}

CorrectionSites correction_sites(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF, Index unknowns) {
  if (P_R.cols() != 3 || C.cols() != 3 || CF.cols() != 3 || (unknowns != C.rows() && unknowns != C.rows() + CF.rows()))
    throw InvalidInputError("correction_sites: points and cage must be by 3, and the unknowns #V or #V + #F");
  if (CF.size() > 0 && (CF.minCoeff() < 0 || CF.maxCoeff() >= C.rows()))
    throw InvalidInputError("correction_sites: a face index is out of range");
  CorrectionSites s;
  s.points = P_R;
  s.unknowns.resize(unknowns, 3);
  s.unknowns.topRows(C.rows()) = C;
  for (Index f = 0; unknowns > C.rows() && f < CF.rows(); ++f)
    s.unknowns.row(C.rows() + f) = (C.row(CF(f, 0)) + C.row(CF(f, 1)) + C.row(CF(f, 2))) / 3.0;
  return s;
}

CoordinateCorrections fit_corrections(const CorrectionSums& s, MatrixCRef U_R, Index vertex_columns,
                                      double diagonal, const CorrectionOptions& o, const CorrectionSites& sites) {
  const Index m = s.G.rows(), K = s.points.size();
  if (s.G.cols() != m || s.B.rows() != m || s.B.cols() != K || s.rho.size() != K)
    throw InvalidInputError("fit_corrections: the sums do not agree in size");
  if (U_R.rows() != m || U_R.cols() != 3 || vertex_columns < 1 || vertex_columns > m)
    throw InvalidInputError("fit_corrections: the reference unknowns must be m by 3 and the vertex columns in [1, m]");
  check_correction_options(o);
  if (o.radius > 0 && (sites.unknowns.rows() != m || sites.unknowns.cols() != 3 || sites.points.cols() != 3 ||
                       (K > 0 && s.points.maxCoeff() >= sites.points.rows())))
    throw InvalidInputError("fit_corrections: a radius needs the sites of the points and of the m unknowns");
  const Eigen::MatrixXd E = constraint_matrix(U_R, vertex_columns, diagonal);
  const double lambda = o.ridge * s.G.trace() / static_cast<double>(std::max<Index>(m, 1));
  const double target = o.goal * o.linf * diagonal;
  const double target_sq = target * target * static_cast<double>(s.frames);
  Eigen::VectorXd inverse_diagonal(m);
  for (Index j = 0; j < m; ++j) inverse_diagonal(j) = s.G(j, j) > 0 ? 1.0 / s.G(j, j) : 0.0;
  std::vector<PointFit> fits(static_cast<std::size_t>(K));
  internal::parallel_for_dynamic(K, 4, [&](std::ptrdiff_t k) {
    Eigen::VectorXd free_weight = inverse_diagonal;
    if (o.radius > 0) {
      // The unknowns within reach, and at least the kNearestUnknowns nearest
      // (a cage standing off farther than the radius leaves none within it).
      const double reach = o.radius * diagonal;
      const Eigen::RowVector3d p = sites.points.row(s.points(k));
      const Eigen::VectorXd d2 = (sites.unknowns.rowwise() - p).rowwise().squaredNorm();
      const Index keep = std::min<Index>(kNearestUnknowns, m);
      std::vector<double> sorted(d2.data(), d2.data() + m);
      std::nth_element(sorted.begin(), sorted.begin() + (keep - 1), sorted.end());
      const double limit = std::max(reach * reach, sorted[static_cast<std::size_t>(keep - 1)]);
      for (Index j = 0; j < m; ++j)
        if (d2(j) > limit) free_weight(j) = 0.0;
    }
    fits[static_cast<std::size_t>(k)] =
        fit_point(s.G, std::move(free_weight), s.B.col(k), s.rho(k), E, lambda, target_sq, o.max_nonzeros);
  });
  CoordinateCorrections c;
  std::vector<int> points, offsets{0}, columns;
  std::vector<float> values;
  for (Index k = 0; k < K; ++k) {
    PointFit& f = fits[static_cast<std::size_t>(k)];
    // On the file's grid; a correction too large for it (|s| >= 2^15, which
    // no sane fit reaches) is dropped rather than clamped.
    const bool fits_grid = std::all_of(f.values.begin(), f.values.end(), [](double v) { return std::abs(v) < 32768.0; });
    if (f.columns.empty() || !fits_grid) continue;
    std::vector<std::size_t> order(f.columns.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f.columns[a] < f.columns[b]; });
    // The integers of the grid; their sum over the vertex columns is made
    // zero again (the largest takes the difference), so that the rows still
    // sum to one exactly.
    std::vector<double> q(f.values.size());
    double sum = 0;
    std::size_t largest = f.values.size();
    for (std::size_t a = 0; a < q.size(); ++a) {
      q[a] = std::round(f.values[a] / kCorrectionStep);
      if (f.columns[a] < vertex_columns) {
        sum += q[a];
        if (largest == q.size() || std::abs(q[a]) > std::abs(q[largest])) largest = a;
      }
    }
    if (largest < q.size()) q[largest] -= sum;
    // Entries that round to zero are left out (and so no -0.0 is kept).
    if (std::all_of(q.begin(), q.end(), [](double v) { return v == 0.0; })) continue;
    points.push_back(s.points(k));
    for (std::size_t a : order) {
      if (q[a] == 0.0) continue;
      columns.push_back(f.columns[a]);
      values.push_back(static_cast<float>(q[a] * kCorrectionStep));
    }
    offsets.push_back(static_cast<int>(columns.size()));
  }
  c.points = Eigen::Map<Eigen::VectorXi>(points.data(), static_cast<Index>(points.size()));
  c.offsets = Eigen::Map<Eigen::VectorXi>(offsets.data(), static_cast<Index>(offsets.size()));
  c.columns = Eigen::Map<Eigen::VectorXi>(columns.data(), static_cast<Index>(columns.size()));
  c.values = Eigen::Map<Eigen::VectorXf>(values.data(), static_cast<Index>(values.size()));
  return c;
}

CoordinateCorrections fit_corrections(MatrixCRef W, MatrixCRef cages, MatrixCRef X, MatrixCRef U_R,
                                      Index vertex_columns, double diagonal, const CorrectionOptions& o,
                                      const CorrectionSites& sites) {
  if (cages.rows() != W.cols() || cages.cols() % 3 != 0 || X.rows() != W.rows() || X.cols() != cages.cols())
    throw InvalidInputError("fit_corrections: W (#P by m), cages (m by 3T) and X (#P by 3T) do not agree");
  Eigen::VectorXd worst = Eigen::VectorXd::Zero(W.rows());
  add_worst_errors(worst, W, cages, X);
  CorrectionSums s = start_correction_sums(points_to_correct(worst, o.linf * diagonal, o.max_points), W.cols());
  add_correction_sums(s, W, cages, X);
  // Without sites, and with no face unknowns, they follow from W and the
  // reference cage: linear precision puts the points at W U_R.
  if (o.radius > 0 && sites.empty() && vertex_columns == W.cols() && U_R.rows() == W.cols() && U_R.cols() == 3) {
    CorrectionSites derived;
    derived.points = W * U_R;
    derived.unknowns = U_R;
    return fit_corrections(s, U_R, vertex_columns, diagonal, o, derived);
  }
  return fit_corrections(s, U_R, vertex_columns, diagonal, o, sites);
}

void check_corrections(const CoordinateCorrections& c, Index points, Index unknowns, const std::string& what) {
  const Index K = c.points.size();
  const auto fail = [&](const std::string& why) { throw InvalidInputError(what + ": " + why); };
  if (c.offsets.size() != K + 1 || c.offsets(0) != 0 || c.offsets(K) != c.columns.size() ||
      c.values.size() != c.columns.size())
    fail("the offsets must be K + 1 from 0 to the nonzero count, one value per column");
  for (Index k = 0; k < K; ++k) {
    if (c.points(k) < 0 || c.points(k) >= points) fail("point " + std::to_string(c.points(k)) + " out of range");
    if (k > 0 && c.points(k) <= c.points(k - 1)) fail("the points must increase");
    if (c.offsets(k + 1) < c.offsets(k)) fail("the offsets must not decrease");
    for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e) {
      if (c.columns(e) < 0 || c.columns(e) >= unknowns)
        fail("column " + std::to_string(c.columns(e)) + " out of range [0, " + std::to_string(unknowns) + ")");
      if (e > c.offsets(k) && c.columns(e) <= c.columns(e - 1)) fail("a point's columns must increase");
      const double q = static_cast<double>(c.values(e)) / kCorrectionStep;
      if (!(std::abs(q) < 2147483648.0) || q != std::round(q))
        fail("value " + std::to_string(c.values(e)) + " is not a multiple of 2^-16 below 2^15 in magnitude");
    }
  }
}

void add_corrections(const CoordinateCorrections& c, Eigen::MatrixXd& F) {
  check_corrections(c, F.rows(), F.cols(), "add_corrections");
  for (Index k = 0; k < c.size(); ++k)
    for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e)
      F(c.points(k), c.columns(e)) += static_cast<double>(c.values(e));
}

}  // namespace cager
