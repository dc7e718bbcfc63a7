#pragma once
/// \file
/// Where the shape touches itself and the animation pulls it apart.
///
/// A contact is a pair of points that are close at the reference frame, with
/// air between them (the midpoint of the segment is outside the shape), and
/// that move apart in the animation: the chest and the inner foreleg of a
/// galloping horse, legs that pass each other, an arm against the body. An
/// enclosing cage of offset o cannot pass between two points closer than 2 o,
/// so both lie in one part of the cage, get nearly the same coordinates, and
/// no fit of the cages can pull them apart when the frames do: the
/// reconstruction error concentrates there, whatever the cage's vertex count
/// (docs/benchmarks.md, "Where the worst error is"). Found from the points
/// alone, before any cage is built, contacts say where a cage animation cannot
/// follow and which points a cage would have to separate.
///
/// Cost: the close pairs come from a uniform grid of cell `near` over the
/// reference points, O(#P k) for k points per cell; each close pair's distance
/// is taken in every frame, O(pairs T); the air test costs a winding number
/// of the mesh per pair that moves apart (fast_winding_numbers: by ray
/// crossings on a closed mesh, the exact sum on an open one). In parallel,
/// deterministic whatever the thread count.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <vector>

namespace cager {

struct ContactOptions {
  /// Close at the reference: the two points are nearer than near x diagonal.
  /// Twice the automatic cage's offset (0.4%) is the least distance a cage
  /// can pass between; simplified cages stay farther from the shape than
  /// their wrap. On the four sequences of docs/benchmarks.md every contact
  /// at 3% has its midpoint inside the provided cage, and the worst point
  /// error lies on a contact or within 2.3% of one.
  double near = 0.03;
  /// Apart: in some frame their distance exceeds the reference's by more than
  /// apart x diagonal (a stretch of the surface between neighbours stays far
  /// below it).
  double apart = 0.05;
  /// Air between: the generalized winding number of the mesh (V, F) at the
  /// midpoint is at most `air`: clearly outside (0), not on the surface (1/2
  /// on a face, 1/4 on a right-angled edge, 1/8 at a cube's corner) or
  /// inside (1). With no faces (a point cloud) every pair that moves apart
  /// counts.
  double air = 0.1;
  /// Points in contact nearer than region x diagonal at the reference belong
  /// to one region (with the pairs' own links): a place where the shape
  /// touches itself, however coarsely it is sampled.
  double region = 0.05;
  /// Only the pairs with at least one of these points (empty: every pair), to
  /// ask about a few points (the worst error's) at the cost of their neighbours.
  std::vector<Index> points = {};
};

/// One pair of points in contact. Distances are absolute (model units).
struct ContactPair {
  Index i = -1, j = -1;  ///< the points, i < j
  double rest = 0;       ///< distance at the reference frame
  double widest = 0;     ///< largest distance over the frames
  Index frame = -1;      ///< the first frame where it is widest
};

/// One place where the shape touches itself: the pairs whose points are
/// linked by pairs or lie within ContactOptions::region of each other.
struct ContactRegion {
  Index pairs = 0;   ///< pairs in contact in the region
  Index points = 0;  ///< distinct points of those pairs
  /// The pair that moves apart most (ties: the first in pair order).
  ContactPair widest;
  double closest = 0;  ///< the smallest reference distance of its pairs
};

struct ContactResult {
  /// Every pair in contact, widest first (ties by i, then j).
  std::vector<ContactPair> pairs;
  /// The regions, the one whose widest pair moves apart most first.
  std::vector<ContactRegion> regions;
  /// regions[region_of_pair[k]] is the region of pairs[k].
  std::vector<Index> region_of_pair;
  Index close_pairs = 0;  ///< pairs closer than near x diagonal at the reference
  Index moving_apart = 0; ///< of those, the pairs that move apart (before the air test)
  double diagonal = 0;    ///< bounding-box diagonal of V
};

/// The contacts of the shape V (#P by 3, the reference frame's points, with
/// faces F #F by 3 or 0 by 3) in the frames X (#P by 3T). Throws
/// InvalidInputError on mismatched shapes, face or point indices out of
/// range, non-finite points or thresholds that are not positive.
ContactResult find_contacts(MatrixCRef V, IndexMatrixCRef F, MatrixCRef X,
                            const ContactOptions& options = {});

/// The contact pair of `point` that moves apart most, or a pair with i = -1
/// when the point is in no contact.
ContactPair widest_contact_of(const ContactResult& contacts, Index point);

}  // namespace cager
