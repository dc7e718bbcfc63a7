#pragma once
/// \file
/// Linear regularization terms `||D C - d||^2` over the cage unknowns
/// (m by 3, the first #V rows being the cage vertices).

#include <cager/inversion/local_rigid.hpp>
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
  /// Frame-dependent target (r by 3T): frame t's target is
  /// `d_t = frame_targets.middleCols(3t, 3)` (d is then ignored). Built by
  /// make_sequence_term for the rotated and rigid kinds; the inverse
  /// precomputed with it applies to that sequence's T frames only.
  Eigen::MatrixXd frame_targets;
  std::string name;  ///< for reports
};

enum class TermKind {
  laplacian,     ///< uniform cage Laplacian, d = 0 ("Laplacian minimisation")
  cotan,         ///< cotangent cage Laplacian (reference cage weights), d = 0
  differential,  ///< uniform Laplacian, d = L C_R (preserve the reference differential coordinates)
  reference,     ///< identity on the vertices, d = C_R (closeness to the reference cage)
  previous,      ///< identity on the vertices, d = C_{t-1} (temporal; frames then chain)
  /// Uniform Laplacian, d_t = R_t (L C_R): the reference differential
  /// coordinates, each rotated by the local rigid motion of the points near
  /// its vertex in frame t (as-rigid-as-possible; local_rigid.hpp). Keeps each
  /// frame's cage locally shaped like the reference cage. Needs the sequence.
  rotated,
  /// Identity on the vertices, d_t = the vertex carried by the local rigid
  /// motion of the points near it in frame t. Needs the sequence.
  rigid,
};

std::string to_string(TermKind kind);
TermKind parse_term_kind(std::string_view name);

/// Whether the term's target depends on the frame (rotated, rigid): build it
/// with make_sequence_term.
bool needs_sequence(TermKind kind);

/// Uniform (graph) Laplacian of a mesh with `vertex_count` vertices, #V by #V:
/// (L x)_i = x_i - mean of the neighbours of i. Rows sum to 0.
Eigen::SparseMatrix<double> uniform_laplacian(Index vertex_count, IndexMatrixCRef F);

/// Cotangent Laplacian normalised per row (rows sum to 0, diagonal 1),
/// weights clamped at 0 for obtuse configurations.
Eigen::SparseMatrix<double> cotangent_laplacian(MatrixCRef V, IndexMatrixCRef F);

/// Builds the term of `kind` for a cage (C_R #V by 3, CF) and m unknowns
/// (m >= #V; the extra unknowns, e.g. Green face vectors, get zero columns).
/// For `previous` the term is temporal (see RegularizationTerm::temporal).
/// Throws InvalidInputError for the kinds that need the sequence.
RegularizationTerm make_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF, Index unknowns);

/// make_term for every kind; the rotated and rigid kinds get their
/// frame_targets from the local rigid motions of P_R (#P by 3) to every frame
/// of X (#P by 3T).
RegularizationTerm make_sequence_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF,
                                      Index unknowns, MatrixCRef P_R, MatrixCRef X,
                                      const LocalRigidOptions& options = {});

/// The same with the frames read from `frames`, `chunk_frames` at a time
/// (one pass, only for the kinds that need the sequence).
RegularizationTerm make_sequence_term(TermKind kind, MatrixCRef C_R, IndexMatrixCRef CF,
                                      Index unknowns, MatrixCRef P_R, FrameSource& frames,
                                      Index chunk_frames, const LocalRigidOptions& options = {});

}  // namespace cager
