#pragma once
/// \file
/// Triangle meshes, animated point sequences and the checks a cage must pass.

#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cager {

/// A triangle mesh (or a point cloud when `F` is empty).
/// Vertex order is sacred: no function of cager welds, splits or reorders
/// vertices, so row `i` of `V` is point `i` of every frame of a sequence.
struct Mesh {
  Eigen::MatrixXd V;  ///< #V by 3 positions.
  Eigen::MatrixXi F;  ///< #F by 3 0-based triangle indices (may be 0 by 3).
};

/// `T` frames of the same `n` points.
struct Sequence {
  /// n by 3T; frame t occupies columns [3t, 3t+3).
  Eigen::MatrixXd X;
  double fps = 24.0;          ///< frames per second (sample rate), where known
  double start_frame = 0.0;   ///< first frame number, where known

  Index points() const { return X.rows(); }
  Index frames() const { return X.cols() / 3; }
  /// n by 3 view of frame t.
  auto frame(Index t) { return X.middleCols(3 * t, 3); }
  auto frame(Index t) const { return X.middleCols(3 * t, 3); }
};

/// Builds a sequence from a list of `n by 3` frames (all the same size).
Sequence make_sequence(const std::vector<Eigen::MatrixXd>& frames, double fps = 24.0);

/// The disjoint union of `meshes`: their vertices one after the other, in
/// order, and their faces re-indexed accordingly.
Mesh concatenate(const std::vector<Mesh>& meshes);

/// Length of the bounding-box diagonal of the points `P` (#P by 3).
double bounding_box_diagonal(MatrixCRef P);

/// Unique undirected edges of a triangle mesh, #E by 2, sorted (i < j, lexicographic);
/// a triangle with a repeated vertex (f i i j) gives only its edge (i, j).
Eigen::MatrixXi edges(IndexMatrixCRef F);

/// Signed volume enclosed by a closed triangle mesh (positive when outward oriented).
double signed_volume(MatrixCRef V, IndexMatrixCRef F);

/// Connected components of a triangle mesh through shared vertices: a label
/// in [0, #components) per vertex (in order of first vertex), -1 for a vertex
/// no face uses. \returns #V labels.
Eigen::VectorXi connected_components(Index vertices, IndexMatrixCRef F);

/// The smallest cage every coordinate system accepts: a tetrahedron.
inline constexpr Index kMinCageVertices = 4;
inline constexpr Index kMinCageFaces = 4;

/// What `check_cage` found.
struct CageCheckResult {
  bool closed = false;            ///< every edge has exactly two incident faces
  bool consistently_oriented = false;  ///< each edge is used once in each direction
  bool outward = false;           ///< signed volume > 0
  bool flat = false;              ///< |signed volume| <= 1e-10 diag^3: it encloses nothing
  bool degenerate_faces = false;  ///< some face has (near) zero area or repeated indices
  Index boundary_edges = 0;
  Index nonmanifold_edges = 0;
  /// Vertices no face uses (each would be an unknown no point depends on).
  Index unreferenced_vertices = 0;
  Index first_unreferenced_vertex = -1;
  /// Connected components (a valid cage may have several, each closed).
  Index components = 0;
  double volume = 0.0;
  bool ok() const {
    return closed && consistently_oriented && outward && !flat && !degenerate_faces &&
           unreferenced_vertices == 0;
  }
  /// A one-line explanation of the first failure, empty when ok().
  std::string problem;
};

/// Checks that (C, CF) is a valid cage: at least kMinCageVertices vertices
/// and kMinCageFaces faces, every vertex used by a face, a closed,
/// consistently and outward oriented triangle mesh without degenerate faces,
/// enclosing a volume (not flat). Never throws on a bad cage.
CageCheckResult check_cage(MatrixCRef C, IndexMatrixCRef CF);

/// Throws InvalidInputError (prefixed by `what`, e.g. the file name) when
/// `check_cage` fails.
void require_valid_cage(MatrixCRef C, IndexMatrixCRef CF, const std::string& what);

/// For a cage of several components: the first component that encloses none
/// of the points P (winding number > 1/2 w.r.t. that component alone), or -1
/// when each encloses some (or the cage has one component). Such a component
/// leaves its vertices undetermined by the points (a rank-deficient fit).
Index component_enclosing_nothing(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P);

/// Throws InvalidInputError (prefixed by `what`) when a component of a
/// several-component cage encloses none of the points P.
void require_components_enclose(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const std::string& what);

/// Throws InvalidInputError if any entry is NaN or infinite.
void require_finite(MatrixCRef X, const std::string& what);

}  // namespace cager
