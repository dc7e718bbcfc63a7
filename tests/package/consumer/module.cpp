// The same small encode as main.cpp, from inside a shared object.
#include <cager/demo.hpp>
#include <cager/pipeline.hpp>

extern "C" double consumer_module_l2_max(long frames) {
  const cager::DemoScene scene =
      cager::make_demo_scene({.frames = frames, .resolution = 12, .cage_segments = 4});
  return cager::encode(scene.sequence, scene.cage.V, scene.cage.F).measures.l2_max;
}
