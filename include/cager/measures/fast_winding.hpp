#pragma once
/// \file
/// Generalized winding numbers of many points against a closed cage, fast and
/// exactly: the same values as `winding_numbers` (enclosure.hpp) to rounding,
/// at a small fraction of its O(#P #F) cost.
///
/// For a closed, oriented triangle mesh (every directed edge (i, j) matched by
/// as many (j, i); self-intersections and folds allowed) the generalized
/// winding number of a point off the surface is an integer (Jacobson et al.
/// 2013), equal to the signed number of crossings of any ray from the point
/// with the surface: +1 where the ray leaves through a face (n . d > 0), -1
/// where it enters. The ray here is +x, so the crossings are found in the
/// (y, z) projection: a uniform grid over the projected face boxes gives each
/// point the few faces whose box contains it, and three 2D orientation signs
/// decide whether the ray meets each of them.
///
/// Exactness. Each sign is certified by a filter: the 2D determinant
/// a_y b_z - a_z b_y (a, b relative to the point) is trusted only when its
/// magnitude exceeds 1e-12 (|a_y b_z| + |a_z b_y|), far above its rounding
/// error (a few ulps of that sum). When every sign is certified and no
/// crossing lies within 1e-9 max_k |x_k - p_x| of the point (x_k the face's
/// corners), the count is the exact winding number of the point as given in
/// double precision.
/// Otherwise (the ray grazes an edge or a vertex, or the point lies on or
/// next to the surface) the point is evaluated by the exact solid-angle sum
/// of `winding_numbers`, so the classification w <= 1/2, w >= 3/2, w <= -1/2
/// is always the exact one. An open or inconsistently oriented mesh, where
/// the crossing count is not the winding number, is evaluated exactly for
/// every point.
///
/// Cost: O(#F) to build the grid, then per point the faces of one cell
/// (a few dozen on a cage of ~700 faces), four at a time, in parallel over
/// points taken cell by cell; a cell's faces are in decreasing order of
/// their largest x, so a point's scan stops at the first face wholly behind
/// it. A tangled cage (faces across the whole box) costs O(#P #F) in the
/// worst case. Deterministic whatever the thread count.
///
/// The hierarchical approximation of Barill et al. 2018 ("Fast winding numbers
/// for soups and clouds") also covers open meshes, but needs an error bound
/// and exact re-evaluation near every threshold; cages are closed, and the
/// crossing count needs neither.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

/// Whether the faces CF (#F by 3) bound a closed oriented surface: every
/// directed edge (i, j) occurs as often as (j, i). Self-intersections allowed.
bool is_closed_oriented(IndexMatrixCRef CF);

struct FastWindingResult {
  Eigen::VectorXd winding;    ///< #P winding numbers (integers except where evaluated exactly)
  Index exact_evaluations = 0;///< points that needed the exact solid-angle sum
  bool closed = true;         ///< whether the mesh was closed (if not, every point was exact)
};

/// Winding numbers of P (#P by 3) against the triangle mesh (C #V by 3, CF
/// #F by 3). Throws InvalidInputError on bad shapes or indices.
FastWindingResult fast_winding_numbers(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P);

}  // namespace cager
