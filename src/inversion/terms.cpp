#include <cager/errors.hpp>
#include <cager/inversion/terms.hpp>

#include "internal/enum_names.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace cager {

std::string to_string(TermKind kind) { return internal::name_of(internal::kTermKindNames, kind).value_or("?"); }

TermKind parse_term_kind(std::string_view name) {
  return internal::parse_name(internal::kTermKindNames, name, "regularization term");
}

namespace {

void check_faces(Index vertex_count, IndexMatrixCRef F) {
  if (F.cols() != 3) throw InvalidInputError("faces must be #F by 3");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= vertex_count))
    throw InvalidInputError("face index out of range");
}

/// Row-normalises W (zero diagonal) into L = I - D^{-1} W.
Eigen::SparseMatrix<double> normalised_laplacian(Index nv,
                                                 std::vector<Eigen::Triplet<double>>& w) {
  Eigen::SparseMatrix<double> W(nv, nv);
  W.setFromTriplets(w.begin(), w.end());  // sums duplicates
  Eigen::VectorXd deg = Eigen::VectorXd::Zero(nv);
  for (Index k = 0; k < W.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(W, k); it; ++it) deg(it.row()) += it.value();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(W.nonZeros() + nv));
  for (Index k = 0; k < W.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(W, k); it; ++it)
      if (deg(it.row()) > 0) t.emplace_back(it.row(), it.col(), -it.value() / deg(it.row()));
  for (Index i = 0; i < nv; ++i)
    if (deg(i) > 0) t.emplace_back(i, i, 1.0);
  Eigen::SparseMatrix<double> L(nv, nv);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

}  // namespace

Eigen::SparseMatrix<double> uniform_laplacian(Index vertex_count, IndexMatrixCRef F) {
  check_faces(vertex_count, F);
  std::vector<Eigen::Triplet<double>> w;
  w.reserve(static_cast<std::size_t>(F.rows()) * 6);
  // Each undirected interior edge appears in two faces: weight 1 per face is
  // uniform as long as every edge has the same count, which holds on a closed
  // manifold cage; normalising per row makes it exact either way.
  for (Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      w.emplace_back(a, b, 1.0);
      w.emplace_back(b, a, 1.0);
    }
  return normalised_laplacian(vertex_count, w);
}

Eigen::SparseMatrix<double> cotangent_laplacian(MatrixCRef V, IndexMatrixCRef F) {
  check_faces(V.rows(), F);
  std::vector<Eigen::Triplet<double>> w;
  w.reserve(static_cast<std::size_t>(F.rows()) * 6);
  for (Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int o = F(f, c), a = F(f, (c + 1) % 3), b = F(f, (c + 2) % 3);
      const Eigen::Vector3d ea = V.row(a) - V.row(o), eb = V.row(b) - V.row(o);
      const double sin_angle = ea.cross(eb).norm();
      const double cot = sin_angle > 0 ? ea.dot(eb) / sin_angle : 0.0;
      // Obtuse angles give negative weights; clamp so the row stays a convex average.
      const double weight = std::max(0.5 * cot, 1e-8);
      w.emplace_back(a, b, weight);
      w.emplace_back(b, a, weight);
    }
  return normalised_laplacian(V.rows(), w);
}

bool needs_sequence(TermKind kind) { return kind == TermKind::rotated || kind == TermKind::rigid; }

namespace {

RegularizationTerm make_any_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF, Index unknowns) {
  const Index nv = C_R.rows();
  if (unknowns < nv)
    throw InvalidInputError("make_term: " + std::to_string(unknowns) +
                            " unknowns for a cage of " + std::to_string(nv) + " vertices");
  RegularizationTerm term;
  term.name = to_string(kind);
  Eigen::SparseMatrix<double> Dv;
  switch (kind) {
    case TermKind::laplacian:
    case TermKind::differential:
    case TermKind::rotated: Dv = uniform_laplacian(nv, CF); break;
    case TermKind::cotan: Dv = cotangent_laplacian(C_R, CF); break;
    case TermKind::reference:
    case TermKind::previous:
    case TermKind::rigid:
      Dv.resize(nv, nv);
      Dv.setIdentity();
      break;
  }
  // Pad with zero columns for the extra unknowns (Green face vectors).
  term.D.resize(nv, unknowns);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(Dv.nonZeros()));
  for (Index k = 0; k < Dv.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(Dv, k); it; ++it)
      t.emplace_back(it.row(), it.col(), it.value());
  term.D.setFromTriplets(t.begin(), t.end());
  if (kind == TermKind::differential) term.d = Dv * C_R;
  if (kind == TermKind::reference) term.d = C_R;
  term.temporal = kind == TermKind::previous;
  return term;
}

}  // namespace

RegularizationTerm make_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF, Index unknowns) {
  if (needs_sequence(kind))
    throw InvalidInputError("make_term: the " + to_string(kind) +
                            " term needs the sequence (make_sequence_term)");
  return make_any_term(kind, C_R, CF, unknowns);
}

RegularizationTerm make_sequence_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF,
                                      Index unknowns, MatrixCRef P_R, MatrixCRef X,
                                      const LocalRigidOptions& options) {
  RegularizationTerm term = make_any_term(kind, C_R, CF, unknowns);
  if (!needs_sequence(kind)) return term;
  const LocalRigidMotions motions = local_rigid_motions(C_R, P_R, X, options);
  if (kind == TermKind::rigid) term.frame_targets = motions.positions;
  else term.frame_targets = rotate_rows(motions, term.D.leftCols(C_R.rows()) * C_R);
  return term;
}

RegularizationTerm make_sequence_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF,
                                      Index unknowns, MatrixCRef P_R, FrameSource& frames,
                                      Index chunk_frames, const LocalRigidOptions& options) {
  RegularizationTerm term = make_any_term(kind, C_R, CF, unknowns);
  if (!needs_sequence(kind)) return term;
  const LocalRigidMotions motions = local_rigid_motions(C_R, P_R, frames, chunk_frames, options);
  if (kind == TermKind::rigid) term.frame_targets = motions.positions;
  else term.frame_targets = rotate_rows(motions, term.D.leftCols(C_R.rows()) * C_R);
  return term;
}

}  // namespace cager
