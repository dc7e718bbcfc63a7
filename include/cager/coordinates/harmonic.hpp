#pragma once
/// \file
/// Harmonic coordinates (Joshi, Meyer, DeRose, Green, Sanocki 2007, "Harmonic
/// coordinates for character articulation", ACM TOG 26(3)) on a regular grid.
///
/// For every cage vertex i, w_i solves Laplace's equation inside the cage with
/// the Dirichlet value Γ_i (the piecewise-linear hat function of vertex i) on
/// the cage surface. The grid nodes inside the cage are the unknowns; the
/// 7-point Laplacian is cut where a grid edge leaves the cage, at the exact
/// crossing with the surface, and the Dirichlet value there is the hat function
/// at that crossing (the symmetric second-order scheme of Gibou, Fedkiw, Cheng
/// and Kang 2002, "A second-order-accurate symmetric discretization of the
/// Poisson equation on irregular domains", JCP 176). The matrix is symmetric
/// positive definite and an M-matrix, so it is factored once (sparse Cholesky)
/// and all #V right-hand sides are solved from that one factor, in blocks.
///
/// Properties of the discrete coordinates: at every grid node they sum to 1,
/// are non-negative and reproduce linear functions exactly (the scheme is exact
/// on them); at a point they are the trilinear interpolation of the 8 corners
/// of its grid cell, so rows sum to 1 and entries are >= 0 up to solver
/// tolerance, and the linear precision error `|W C - P|` comes from the cells
/// that straddle the surface: it shrinks with the resolution.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct HarmonicOptions {
  /// Grid cells along the longest side of the cage's bounding box (>= 4).
  int resolution = 64;
  /// Right-hand sides solved per block; bounds the memory of the solve to
  /// about `#interior nodes * block_size` doubles beside the factor.
  Index block_size = 128;
  ProgressCallback progress = {};
};

/// The coordinates and what it took to compute them.
struct HarmonicResult {
  /// #P by #V weights.
  Eigen::MatrixXd W;
  /// Grid nodes along x, y and z (the cage's box plus one cell or more of margin).
  Eigen::Vector3i grid_size = Eigen::Vector3i::Zero();
  double cell_size = 0;
  /// Grid nodes strictly inside the cage: the unknowns of the linear system.
  Index interior_nodes = 0;
  /// Grid edges cut by the cage surface (Dirichlet conditions of the scheme).
  Index boundary_crossings = 0;
  /// Max over all right-hand sides of |A x - b|_inf / |b|_inf.
  double solver_residual = 0;
  double setup_ms = 0;           ///< grid classification, surface crossings, assembly
  double factorisation_ms = 0;   ///< sparse Cholesky (ordering included)
  double solve_ms = 0;           ///< all #V right-hand sides
  double interpolation_ms = 0;   ///< trilinear interpolation at the points, exterior values
};

/// Harmonic coordinates of the points P (#P by 3) against the closed, outward
/// oriented triangle cage (C #V by 3, CF #T by 3), with diagnostics.
///
/// Points outside the cage: a grid node outside the cage takes the hat
/// functions at its closest point on the cage surface, so a point in a cell
/// that straddles the surface (or in a part of the cage thinner than a cell)
/// interpolates those; a point beyond the grid gets the hat functions at its
/// own closest point on the cage. Rows still sum to 1 and entries are >= 0,
/// but linear precision holds only inside.
/// Throws InvalidInputError on bad shapes or a resolution below 4, SolverError
/// if the factorisation fails, Cancelled if the progress callback says stop.
HarmonicResult compute_harmonic_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                            const HarmonicOptions& options = {});

/// The grid nodes along x, y and z that compute_harmonic_coordinates builds
/// for the cage vertices C (#V by 3) at `resolution` (HarmonicResult::grid_size),
/// computed from C's bounding box alone: lets a caller bound the work (time
/// and memory grow faster than the node count) before starting it.
/// Throws InvalidInputError on a resolution outside [4, 4096] or a cage
/// without extent.
Eigen::Vector3i harmonic_grid_size(MatrixCRef C, int resolution);

/// Just the #P by #V weights of compute_harmonic_coordinates.
Eigen::MatrixXd harmonic_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                     const HarmonicOptions& options = {});

}  // namespace cager
