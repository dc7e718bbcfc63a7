#pragma once
// Test inputs built in code: cages, point sets and synthetic animations with
// fixed seeds. Nothing here reads a file.

#include <cager/mesh.hpp>

#include <Eigen/Core>

#include <string>

namespace cager::test {

/// Regular tetrahedron cage centred at the origin (4 vertices, outward).
Mesh tetrahedron();
/// Axis-aligned cube [-1,1]^3 cage (8 vertices, 12 triangles, outward).
Mesh cube();
/// Icosphere of radius 1, `subdivisions` times subdivided (12, 42, 162... vertices).
Mesh icosphere(int subdivisions);
/// A box [-sx,sx]x[-sy,sy]x[-sz,sz] cage subdivided into nx, ny, nz segments per side.
Mesh box(double sx, double sy, double sz, int nx, int ny, int nz);

/// n uniform random points in the box [lo, hi]^3 (fixed seed).
Eigen::MatrixXd random_points(Index n, double lo, double hi, unsigned seed = 1);
/// n random points strictly inside the unit ball scaled by r.
Eigen::MatrixXd random_points_in_ball(Index n, double r, unsigned seed = 1);

/// T frames of a cage animation built from C_R: rigid, affine, twist, bend or
/// stretch (kind), amplitude growing with t. m by 3T.
Eigen::MatrixXd animate_cage(const Eigen::MatrixXd& C_R, Index frames, const std::string& kind,
                             unsigned seed = 7);

/// Path of ../shared/data/<name>, or empty if the data is absent.
std::string shared_dataset(const std::string& name);

/// An n by m matrix of independent standard normal entries.
Eigen::MatrixXd random_matrix(Index n, Index m, unsigned seed);

/// The rows `rows` of A, in that order.
Eigen::MatrixXd rows_of(const Eigen::MatrixXd& A, const Eigen::VectorXi& rows);

}  // namespace cager::test
