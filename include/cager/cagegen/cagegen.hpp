#pragma once
/// \file
/// Automatic reference cages (SPEC section 7; the paper's Fig. 17).
///
/// The paper voxelizes the shape, contours a slightly offset iso-surface and
/// simplifies it with QSlim. This builder follows the same three steps with
/// tools that carry guarantees:
/// 1. an enclosing offset surface: an alpha wrap (Portaneri et al. 2022,
///    "Alpha Wrapping with an Offset") of the triangle soup or point cloud,
///    which is closed, 2-manifold, free of self-intersections and strictly
///    outside the input by the offset, whatever the input's defects (holes,
///    several parts, non-manifold bits, no faces at all);
/// 2. quadric-error edge collapse (Garland and Heckbert 1997) restricted as in
///    progressive hulls (Sander et al. 2000): each new vertex lies outside the
///    planes of every face it replaces, so each collapse only adds volume and
///    the surface keeps enclosing the wrap; a collapse whose new faces would
///    cross the rest of the surface is refused;
/// 3. a check of the result (closed, 2-manifold, outward, free of
///    self-intersections, generalised winding number of every point > 0.5);
///    when it fails the offset grows and the build starts again (the search of
///    gpytoolbox's lazy_cage).
///
/// This unit is its own library target, `cager_cagegen`, because the CGAL
/// packages it uses (Alpha_wrap_3, Surface_mesh_simplification) are GPL; the
/// core library never depends on it.

#include <cager/measures/enclosure.hpp>  // winding_numbers
#include <cager/mesh.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cager {

/// Parameters of the cage builder. Distances are fractions of the bounding-box
/// diagonal of the points to enclose.
struct CageGenOptions {
  /// Vertex count to simplify to (about; at least 4, and at least 4 per shell
  /// when parts stay separate). The paper's cages have 300 to 600.
  Index target_vertices = 400;
  /// Offset of the first wrap. Later attempts multiply it by `offset_growth`.
  double offset = 0.004;
  /// Resolution R of the wrap: alpha = diagonal / R. Gaps and holes narrower
  /// than about alpha are bridged; a larger R follows thin limbs and narrow
  /// gaps closely at the cost of time. For a point cloud alpha is at least
  /// twice the 99th percentile of the nearest-neighbour spacing, so that the
  /// wrap cannot slip between samples.
  double resolution = 80.0;
  /// Wrap each connected part of the input on its own, and keep parts apart
  /// unless their wraps overlap (then the overlapping ones are wrapped
  /// together). Without it, parts closer than about alpha are bridged.
  bool separate_parts = false;
  /// Weight of (area x squared edge length) added to the quadric cost of a
  /// collapse: short edges go first, giving rounder triangles and an even
  /// spread of vertices rather than all of them on the sharpest features.
  double uniformity = 0.02;
  /// Passes of the relaxation after simplification: each vertex moves toward
  /// the centroid of its neighbours where the move sweeps over no point,
  /// keeps every point half the offset away and creates no intersection.
  /// It evens the triangles and lowers |L C|, which the encoder's Laplacian
  /// regularization pulls on (0: none).
  int relax_passes = 10;
  /// Attempts of the offset search before giving up (SolverError).
  int max_attempts = 6;
  /// Factor applied to the offset after a failed attempt (> 1).
  double offset_growth = 1.6;
  ProgressCallback progress = {};
};

/// Wall-clock time per stage, milliseconds, summed over attempts.
struct CageGenTimings {
  double wrap = 0;      ///< alpha wrap (and grouping of parts)
  double simplify = 0;  ///< constrained edge collapse
  double check = 0;     ///< manifold, orientation, self-intersection and enclosure checks
  double total = 0;
};

/// Measures that compare cages around the same shape, whoever made them.
struct CageMeasureOptions {
  /// Distance, fraction of the diagonal, beyond which cage volume counts as far.
  double far_distance = 0.05;
  /// Grid cells over the cage's bounding box for the volume estimates.
  Index samples = 20000;
};

struct CageMeasures {
  Index vertices = 0, faces = 0, components = 0, genus = 0;
  double volume = 0;        ///< signed volume of the cage
  /// Volume of the shape: |signed volume| of a single connected surface
  /// (exact when closed, close when its holes are small); for several parts,
  /// which may overlap or nest, the volume where the generalised winding
  /// number exceeds 1/2, counted on a grid of about 20,000 cells over the
  /// cage. 0 for a point cloud.
  double shape_volume = 0;
  double hull_volume = 0;   ///< convex hull of the points
  double volume_ratio = 0;  ///< cage / shape, or cage / hull for a point cloud
  bool ratio_to_hull = false;
  Index points_outside = 0;  ///< winding number <= 0.5
  double min_winding_number = 0;
  /// Largest distance from a cage vertex to the points, fraction of the diagonal.
  double max_vertex_distance = 0;
  /// Fraction of the cage's volume (grid cells inside it) that is outside
  /// the shape (winding number <= 1/2; for a point cloud, any cell) and
  /// farther than `far_distance` from every point: the room a cage wastes,
  /// as between limbs it merges.
  double far_volume_fraction = 0;
};

/// The cage and what was measured on it.
struct CageGenResult {
  Eigen::MatrixXd C;   ///< #V by 3 cage vertices
  Eigen::MatrixXi CF;  ///< #T by 3 outward-oriented triangles
  /// The cage against the shape (for a sequence, its reference frame):
  /// closed shells, genus, volumes and their ratio, winding numbers and the
  /// largest vertex distance. The far volume is left at 0: it costs a winding
  /// number of the shape per grid cell (measure_cage computes it).
  CageMeasures measures;
  std::vector<Index> component_genus;  ///< genus of every shell
  /// Offset of the accepted wrap, fraction of the diagonal, and absolute.
  double offset = 0, offset_absolute = 0;
  double alpha = 0;           ///< alpha of the wrap, absolute
  double diagonal = 0;        ///< bounding-box diagonal of the enclosed points
  int attempts = 0;           ///< wraps built before one passed
  Index wrap_vertices = 0;    ///< vertices of the accepted wrap before simplification
  Index enclosed_points = 0;  ///< points checked (all frames for a sequence)
  /// Smallest generalised winding number over the enclosed points (> 0.5).
  double enclosed_min_winding_number = 0;
  CageGenTimings timings;
};

/// Builds a cage enclosing a mesh (V #V by 3, F #F by 3) or a point cloud
/// (F 0 by 3). Faces may have holes, several parts, non-manifold or
/// degenerate bits; vertices referenced by no face are enclosed as points.
/// Throws InvalidInputError on an empty or non-finite input, a face index out
/// of range, points that span no volume or a target below 4 vertices, and
/// SolverError when no attempt of the offset search passes the checks.
CageGenResult build_cage(MatrixCRef V, IndexMatrixCRef F, const CageGenOptions& options = {});

/// Builds a cage at the reference frame that encloses every frame of the
/// sequence placed at the reference: each frame is moved by its best rigid
/// fit (Kabsch) onto the reference frame, and the cage wraps all of them.
/// Useful for animation transfer and for a stable encoding when parts move
/// far from their reference place. F as for build_cage (may be empty).
CageGenResult build_cage_for_sequence(const Sequence& sequence, IndexMatrixCRef F,
                                      Index reference_frame,
                                      const CageGenOptions& options = {});

/// What a valid generated cage must satisfy (SPEC section 7).
struct CageValidity {
  bool closed = false;           ///< every edge has exactly two faces
  bool manifold = false;         ///< closed, and every vertex's faces form one fan
  bool oriented = false;         ///< consistently, with positive volume per shell
  bool self_intersection_free = false;
  Index points_outside = 0;      ///< points with winding number <= 0.5
  double min_winding_number = 0;
  Index components = 0;
  Index genus = 0;
  std::vector<Index> component_genus;
  std::string problem;           ///< first failure, empty when ok()
  bool ok() const {
    return closed && manifold && oriented && self_intersection_free && points_outside == 0;
  }
};

/// Checks a cage (C #V by 3, CF #T by 3) against the points it must enclose
/// (P #P by 3, may be empty). Never throws on a bad cage.
CageValidity check_generated_cage(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P);

/// Measures a cage (C, CF) around a shape (V #V by 3; F #F by 3, empty for a
/// point cloud). Throws InvalidInputError on an empty shape or cage.
CageMeasures measure_cage(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef V, IndexMatrixCRef F,
                          const CageMeasureOptions& options = {});

/// True when two faces of (V, F) that share no edge intersect, or two faces
/// sharing an edge overlap, or two faces sharing a vertex meet elsewhere.
bool self_intersects(MatrixCRef V, IndexMatrixCRef F);

}  // namespace cager
