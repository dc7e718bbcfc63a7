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
  /// Cage subdivisions along the bar.
  Index cage_segments = 6;
};

struct DemoScene {
  Mesh shape;        ///< reference shape (frame 0)
  Mesh cage;         ///< reference cage enclosing it
  Sequence sequence; ///< the animation, frame 0 = shape.V
};

DemoScene make_demo_scene(const DemoOptions& options = {});

}  // namespace cager
