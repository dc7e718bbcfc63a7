#pragma once
/// \file
/// Does a cage enclose the points? The generalized winding number (Jacobson,
/// Kavan and Sorkine-Hornung 2013, "Robust inside-outside segmentation using
/// generalized winding numbers"): for a closed, outward-oriented triangle mesh
/// (C, CF), w(p) = sum_f Omega_f(p) / (4 pi), Omega_f the signed solid angle
/// triangle f subtends at p, by the formula of van Oosterom and Strackee
/// (1983). w is 1 inside, 0 outside, 1/2 on the surface, -1 inside an inverted
/// cage; it is an integer off the surface of any closed mesh and degrades
/// gracefully for open or self-intersecting ones.
///
/// Coordinates (MVC, Green, harmonic) are only defined (or only sensible)
/// inside the cage: a point outside is extrapolated, and its error grows with
/// its distance to the cage.
///
/// Cost: O(#P #CF) operations, in parallel over points (the caller's OpenMP
/// thread count); the per-face data is gathered once and streamed for every
/// point. Deterministic whatever the thread count.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct EnclosureOptions {
  /// A point is outside when w <= threshold (Jacobson et al.'s 1/2).
  double threshold = 0.5;
  /// Also compute the distance of every outside point to the cage surface
  /// (O(#outside #CF)).
  bool distances = true;
};

struct EnclosureResult {
  Eigen::VectorXd winding;      ///< #P generalized winding numbers (fast_winding_numbers: exact classification)
  Index outside = 0;            ///< points with w <= threshold
  Index worst_point = -1;       ///< the outside point farthest from the surface (-1 if none)
  double worst_distance = 0.0;  ///< its distance to the cage surface (model units)
  double diagonal = 0.0;        ///< bounding-box diagonal of the points
  /// worst_distance / diagonal (0 when there is no outside point).
  double worst_distance_fraction = 0.0;
  bool encloses() const { return outside == 0; }
};

/// Generalized winding numbers of the points P (#P by 3) with respect to the
/// triangle mesh (C #V by 3, CF #F by 3). Throws InvalidInputError on bad
/// shapes or indices.
Eigen::VectorXd winding_numbers(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P);

/// Which points of P the cage (C, CF) leaves outside, and how far.
EnclosureResult enclosure(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                          const EnclosureOptions& options = {});

/// Per frame of an animation: the points outside each frame's cage.
struct SequenceEnclosure {
  Eigen::VectorXi outside;                  ///< T: points outside frame t's cage
  Eigen::VectorXd worst_distance_fraction;  ///< T: worst distance / diagonal of frame t's points
  Index frames_not_enclosing = 0;           ///< frames with at least one point outside
};

/// The same for every frame: cages #V by 3T (vertex positions), X #P by 3T.
SequenceEnclosure enclosure_sequence(MatrixCRef cages, IndexMatrixCRef CF, MatrixCRef X,
                                     const EnclosureOptions& options = {});

/// Distance from every point of P to the triangle mesh (C, CF) (unsigned).
Eigen::VectorXd distance_to_surface(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P);

}  // namespace cager
