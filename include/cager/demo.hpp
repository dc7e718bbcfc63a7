#pragma once
/// \file
/// A built-in scene for `cager demo` and the tests: a finely tessellated bar
/// inside a box cage, animated by a bend, a twist and a stretch (the paper's toy example).

#include <cager/mesh.hpp>

namespace cager {

struct DemoOptions {
  Index frames = 60;
  /// Vertices along the bar's length; the cross-section grows with it.
  Index resolution = 40;
  /// Cage subdivisions along the bar (2 by 2 across): 8 (segments + 1) + 2 vertices.
  Index cage_segments = 12;
};

struct DemoScene {
  Mesh shape;        ///< reference shape (frame 0)
  Mesh cage;         ///< reference cage enclosing it
  Sequence sequence; ///< the animation, frame 0 = shape.V
};

DemoScene make_demo_scene(const DemoOptions& options = {});

/// Closed, outward-oriented triangulated box [-h.x, h.x] x [-h.y, h.y] x
/// [-h.z, h.z] with `segments` subdivisions along each axis (each >= 1).
Mesh box_mesh(const Eigen::Vector3d& half_extents, const Eigen::Vector3i& segments);

/// The demo's space deformation at phase `a` in [0, 1]: a bend, a twist and a
/// stretch along z, growing and relaxing with a (P #P by 3, `length` the bar's half length).
Eigen::MatrixXd demo_deformation(MatrixCRef P, double a, double length);

}  // namespace cager
