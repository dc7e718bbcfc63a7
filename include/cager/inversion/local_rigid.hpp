#pragma once
/// \file
/// The local rigid motion of the points around each cage vertex, frame by
/// frame: the targets of the frame-dependent regularization terms
/// (TermKind::rotated, TermKind::rigid).
///
/// Each cage vertex i gets a neighbourhood N_i, its `neighbours` nearest
/// points of the reference frame P_R. In frame t the best rotation R_ti of
/// N_i from P_R to P_t (Kabsch: least squares over rotations, det +1) and
/// the centroids pbar_i (reference) and qbar_ti (frame t) give the vertex's
/// rigidly carried position `R_ti (c_i - pbar_i) + qbar_ti`. Both come from
/// the input points alone, not from a cage fit, so a cage that tangles in a
/// first solve does not corrupt them. A rigid motion of the whole shape is
/// recovered exactly (every R_ti is its rotation).
///
/// Cost: O(#V #P) for the neighbourhoods (once), O(T #V k) for the motions.
/// Deterministic (ties broken by point index), whatever the thread count.

#include <cager/io/frame_stream.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

struct LocalRigidOptions {
  /// Points per cage vertex's neighbourhood (clamped to #P; at least 3).
  Index neighbours = 32;
};

struct LocalRigidMotions {
  /// R_ti, index t * #V + i: maps reference offsets to frame t (column vectors).
  std::vector<Eigen::Matrix3d> rotations;
  /// The rigidly carried vertex positions, #V by 3T (frame t in columns [3t, 3t+3)).
  Eigen::MatrixXd positions;
  /// The neighbourhoods: #V by k point indices, nearest first.
  Eigen::MatrixXi neighbourhoods;
};

/// Local rigid motions of the cage vertices C_R (#V by 3) carried by the
/// points: P_R (#P by 3) the reference frame, X (#P by 3T) every frame.
/// Throws InvalidInputError on bad shapes or options.
LocalRigidMotions local_rigid_motions(MatrixCRef C_R, MatrixCRef P_R, MatrixCRef X,
                                      const LocalRigidOptions& options = {});

/// The same, reading the frames from `frames` `chunk_frames` at a time (0:
/// all at once): one pass, memory O(#P chunk) for the frames. Each frame's
/// motions are computed alone, so the result has the same bits whatever the
/// chunk.
LocalRigidMotions local_rigid_motions(MatrixCRef C_R, MatrixCRef P_R, FrameSource& frames, Index chunk_frames,
                                      const LocalRigidOptions& options = {});

/// Rows of `reference` (#V by 3, e.g. L C_R) rotated frame by frame:
/// row i of frame t is R_ti reference_i. #V by 3T.
Eigen::MatrixXd rotate_rows(const LocalRigidMotions& motions, MatrixCRef reference);

}  // namespace cager
