#pragma once
/// \file
/// Green coordinates (Lipman, Levin, Cohen-Or 2008, "Green Coordinates",
/// ACM TOG 27(3)), in closed form, for points inside a triangle cage.
///
/// Green's third identity for the linear function x inside the cage D gives
///
///     p = sum_i phi_i(p) v_i + sum_j psi_j(p) n_j,
///
/// phi_i(p) = sum_{j ∋ i} ∫_{t_j} Γ_i(ξ) ∂G/∂n(ξ, p) dσ (the double-layer part, Γ_i the
/// hat function of vertex i) and psi_j(p) = -∫_{t_j} G(ξ, p) dσ (the single-layer
/// part), with G(ξ, p) = -1 / (4π |ξ - p|). Both integrals are exact per triangle.
/// In cager the face vectors n_j are free unknowns (at the reference, the unit
/// outward normals): the map from the unknowns to the points stays linear.

#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

struct GreenOptions {
  ProgressCallback progress = {};
};

/// Unit outward normals of the faces of the cage (C #V by 3, CF #T by 3): #T by 3.
/// Throws InvalidInputError on a face of zero area.
Eigen::MatrixXd unit_face_normals(MatrixCRef C, IndexMatrixCRef CF);

/// The face vectors of the standard Green deformation (Lipman et al. 2008,
/// section 4.2): for every face, the unit outward normal of the deformed face
/// times its stretch factor
///
///     s_j = sqrt(|u'|^2 |v|^2 - 2 (u'·v')(u·v) + |v'|^2 |u|^2) / (sqrt(8) area_j),
///
/// u, v the edge vectors (v_1 - v_0, v_2 - v_0) of face j on the reference cage
/// C_R and u', v' those on the deformed cage C (both #V by 3, faces CF #T by 3).
/// s_j is 1 when the face keeps its shape and the scale factor under a
/// similarity, so `green_coordinates(C_R, CF, P) * [C; green_face_vectors(C_R, CF, C)]`
/// is the similarity's image of P exactly (Green coordinates are conformal).
/// \returns #T by 3; equals unit_face_normals(C_R, CF) when C == C_R.
/// \throws InvalidInputError on mismatched shapes or a face of zero area
/// (on either cage).
Eigen::MatrixXd green_face_vectors(MatrixCRef C_R, IndexMatrixCRef CF, MatrixCRef C);

/// All the Green unknowns of a cage animation given by its vertices only:
/// `cages` (#V by 3T, frame t in columns [3t, 3t+3)) becomes (#V + #T) by 3T,
/// each frame's vertices followed by green_face_vectors(C_R, CF, C_t).
Eigen::MatrixXd green_unknowns(MatrixCRef C_R, IndexMatrixCRef CF, MatrixCRef cages);

/// Green coordinates of the points P (#P by 3) against the closed, outward
/// oriented triangle cage (C #V by 3, CF #T by 3).
/// \returns #P by (#V + #T): columns [0, #V) are the vertex coordinates phi,
/// columns [#V, #V + #T) the face coordinates psi, so that
/// `G * [C; unit_face_normals(C, CF)] == P` to round-off for points inside the cage.
///
/// The vertex part of a row sums to the generalised winding number of the cage
/// at the point: 1 inside, 0 outside. Points outside the cage get the value of
/// the same integrals, which reproduce 0 rather than the point (Green's
/// identity on the exterior); points exactly on the cage are not supported
/// (the single layer is continuous there, the double layer jumps).
/// Robust near faces, edges and vertices: no division by the distance to a
/// face's plane. Parallel over points; deterministic.
Eigen::MatrixXd green_coordinates(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P,
                                  const GreenOptions& options = {});

}  // namespace cager
