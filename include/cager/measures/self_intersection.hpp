#pragma once
/// \file
/// Self-intersections of a triangle mesh: the pairs of faces that meet
/// anywhere but in the vertices and edges they share.
///
/// Narrow phase: two closed triangles meet iff an edge of one meets the other
/// (their intersection is convex; off a common plane it is a segment whose
/// ends lie on the boundary of one of them, and in a common plane either the
/// edges cross or one contains a vertex of the other, which an edge meeting
/// it also detects). Faces sharing a vertex s meet beyond it iff the edge of
/// either opposite s meets the other face (the convex intersection contains
/// s; its far end lies on that opposite edge, or on an edge from s that ends
/// in the other face, whose opposite edge then meets it). Faces sharing an
/// edge meet beyond it iff they are coplanar with their third vertices on the
/// same side of it (otherwise their planes cross along the edge itself). The
/// segment–face test is the one of Möller and Trumbore reduced to signed
/// distances: the segment's ends' distances to the plane, then the crossing
/// point's distances to the three edge lines inside the plane; coplanar
/// segments by the closest distance of segments (Ericson 2005, 5.1.9).
///
/// Tolerance: every decision is a signed distance (model units) compared with
/// `tolerance` times the mesh's bounding-box diagonal; faces that come within
/// it of each other count as meeting (contacts are intersections), and faces
/// whose height is within it are degenerate: counted apart, never paired.
///
/// Broad phase: sweep and prune of the face boxes along x (O(#F log #F) plus
/// the overlapping pairs), which needs no tuning of a cell size and keeps
/// the pairs in a deterministic order.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct SelfIntersectionOptions {
  /// Contact and coplanarity tolerance, a fraction of the bounding-box diagonal.
  double tolerance = 1e-10;
};

struct SelfIntersectionResult {
  Eigen::MatrixXi pairs;      ///< #pairs by 2 intersecting faces (i < j), sorted
  Index degenerate_faces = 0; ///< faces of (near) zero area, left out of the pairs
};

/// Whether the closed triangles (a0, a1, a2) and (b0, b1, b2) meet, within a
/// length `tolerance` (>= 0). Shared corners are not special here.
bool triangles_intersect(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                         const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, const Eigen::Vector3d& b2,
                         double tolerance = 0.0);

/// The self-intersecting face pairs of (V #V by 3, F #F by 3): non-adjacent
/// faces that meet, and adjacent faces that meet beyond their shared vertex
/// or edge. Throws InvalidInputError on bad shapes or indices.
SelfIntersectionResult self_intersections(MatrixCRef V, IndexMatrixCRef F,
                                          const SelfIntersectionOptions& options = {});

}  // namespace cager
