#pragma once
/// \file
/// Caging by example (the paper's future work): a reference cage whose
/// geometry and connectivity follow the sequence it is to encode, at the
/// vertex count of the plain automatic cage.
///
/// Error-driven refinement. The plain automatic cage (build_cage) spreads its
/// vertices evenly; the reconstruction error of an encode concentrates where
/// the shape bends (joints), where a cage with few vertices cannot follow the
/// fold. The refinement:
/// 1. builds the plain cage at the target count, keeping its alpha wrap;
/// 2. encodes the sequence against the cage and takes each point's largest
///    error over the frames, e_i = max_t ||(W C_t)_i - X_ti||;
/// 3. gives each wrap vertex the largest error of the points near it (within
///    its distance to the nearest point plus `spread`), and adds
///    gain (e / max e)^power to its importance (starting at 1);
/// 4. simplifies the same wrap again with collapse costs scaled by that
///    importance, so that the vertex budget goes where the error is; the new
///    cage passes the builder's checks (closed, 2-manifold, outward, free of
///    self-intersections, every point inside);
/// 5. repeats 2 to 4 from the last cage and keeps, among every cage tried,
///    the one with the lowest Linf max among those whose fit has no more
///    frames that fold or intersect themselves than the plain cage's.
/// Every cage tried has the same target vertex count; the wrap is built once.

#include <cager/cagegen/cagegen.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

/// Full least squares (Solver::lsq) without regularization or corrections: the
/// fit of the cage itself.
EncodeOptions lsq_encode_options();

struct CageByExampleOptions {
  /// The builder's options (target_vertices is the vertex count of every cage tried).
  CageGenOptions cage = {};
  /// The encode that measures each cage (its reference_frame is the frame
  /// whose points V are; compute_measures is ignored). Default: full least
  /// squares without regularization (lsq_encode_options), which measures
  /// what the cage can reproduce; the sub-spectral regularization's Laplacian
  /// directions would dominate the error of small cages.
  EncodeOptions encode = lsq_encode_options();
  /// Refinement rounds after the plain cage (0: the plain cage only).
  int iterations = 6;
  /// Importance added per round at the worst point's wrap vertices.
  double gain = 300.0;
  /// Exponent of the normalised error in the importance.
  double power = 2.0;
  /// Distance, fraction of the diagonal, beyond a wrap vertex's nearest
  /// point within which points give it their error.
  double spread = 0.03;
  /// Check every frame's cage of each tried encode (cage_validity against
  /// the input frames: points outside, folds, self-intersections); a cage
  /// whose fit has more frames that fold or intersect themselves than the
  /// plain cage's is never chosen.
  bool check_validity = true;
  ProgressCallback progress = {};
};

/// One cage tried.
struct CageByExampleTrial {
  Index vertices = 0;
  double l2_mean = 0;   ///< fraction of the diagonal
  double linf_max = 0;  ///< fraction of the diagonal
  /// Frames whose cage leaves an input point outside, folds or intersects
  /// itself (-1 when not checked).
  Index frames_invalid = -1;
  /// Of those, frames whose cage folds (w >= 3/2 or <= -1/2 at an input point)
  /// or intersects itself (-1 when not checked).
  Index frames_broken = -1;
  Index outside_max = -1;             ///< most input points outside one frame's cage
  Index self_intersections_max = -1;  ///< most intersecting face pairs in one frame's cage
  bool built = false;   ///< false when the rebuild failed the builder's checks
  std::string problem;  ///< why, when not built
  double build_ms = 0, encode_ms = 0, validity_ms = 0;
};

struct CageByExampleResult {
  CageGenResult cage;                     ///< the chosen cage
  std::vector<CageByExampleTrial> trace;  ///< trace[0]: the plain automatic cage
  Index chosen = 0;                       ///< index into trace
  double total_ms = 0;
};

/// Builds the cage of the shape (V #P by 3, F #F by 3 or empty) that encodes
/// `sequence` (#P by 3T, frame `options.encode.reference_frame` at V) best.
/// Throws as build_cage and encode do, and InvalidInputError when the
/// sequence's point count differs from V's.
CageByExampleResult cage_by_example(MatrixCRef V, IndexMatrixCRef F, const Sequence& sequence,
                                    const CageByExampleOptions& options = {});

}  // namespace cager
