#pragma once
/// \file
/// Linear regularization terms `||D C - d||^2` over the cage unknowns
/// (m by 3, the first #V rows being the cage vertices).

#include <cager/types.hpp>

#include <Eigen/Core>
#include <Eigen/Sparse>

#include <string>
#include <string_view>

namespace cager {

/// `||D C - d||^2`; D is r by m, d is r by 3 (a 0 by 0 d means zero).
struct RegularizationTerm {
  Eigen::SparseMatrix<double> D;
  Eigen::MatrixXd d;
  /// Temporal term: the target of frame t is `d_t = D C_{t-1}` (d is ignored),
  /// so each frame's cage is pulled toward the previous one and frames chain.
  bool temporal = false;
  std::string name;  ///< for reports
};

enum class TermKind {
  laplacian,     ///< uniform cage Laplacian, d = 0 ("Laplacian minimisation")
  cotan,         ///< cotangent cage Laplacian (reference cage weights), d = 0
  differential,  ///< uniform Laplacian, d = L C_R (preserve the reference differential coordinates)
  reference,     ///< identity on the vertices, d = C_R (closeness to the reference cage)
  previous,      ///< identity on the vertices, d = C_{t-1} (temporal; frames then chain)
};

std::string to_string(TermKind kind);
TermKind parse_term_kind(std::string_view name);

/// Uniform (graph) Laplacian of a mesh with `vertex_count` vertices, #V by #V:
/// (L x)_i = x_i - mean of the neighbours of i. Rows sum to 0.
Eigen::SparseMatrix<double> uniform_laplacian(Index vertex_count, IndexMatrixCRef F);

/// Cotangent Laplacian normalised per row (rows sum to 0, diagonal 1),
/// weights clamped at 0 for obtuse configurations.
Eigen::SparseMatrix<double> cotangent_laplacian(MatrixCRef V, IndexMatrixCRef F);

/// Builds the term of `kind` for a cage (C_R #V by 3, CF) and m unknowns
/// (m >= #V; the extra unknowns, e.g. Green face vectors, get zero columns).
/// For `previous` the term is temporal (see RegularizationTerm::temporal).
RegularizationTerm make_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF, Index unknowns);

}  // namespace cager
