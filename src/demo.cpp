#include <cager/demo.hpp>
#include <cager/errors.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <vector>

namespace cager {

Mesh box_mesh(const Eigen::Vector3d& h, const Eigen::Vector3i& n) {
  if ((n.array() < 1).any()) throw InvalidInputError("box_mesh: segments must be >= 1");
  // Six grids welded on the integer lattice, so shared edges share vertices.
  std::map<std::tuple<int, int, int>, int> index;
  std::vector<Eigen::Vector3d> verts;
  std::vector<Eigen::Vector3i> tris;
  auto vid = [&](const int ijk[3]) {
    const auto key = std::make_tuple(ijk[0], ijk[1], ijk[2]);
    if (auto it = index.find(key); it != index.end()) return it->second;
    const int id = static_cast<int>(verts.size());
    Eigen::Vector3d p;
    for (int c = 0; c < 3; ++c) p(c) = h(c) * (2.0 * ijk[c] / n(c) - 1.0);
    verts.push_back(p);
    index.emplace(key, id);
    return id;
  };
  for (int axis = 0; axis < 3; ++axis) {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side)
      for (int u = 0; u < n(a); ++u)
        for (int v = 0; v < n(b); ++v) {
          int q[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            int ijk[3];
            ijk[axis] = side * n(axis);
            ijk[a] = u + du[c];
            ijk[b] = v + dv[c];
            q[c] = vid(ijk);
          }
          // (a, b, axis) is right-handed: counter-clockwise in (a, b) faces +axis.
          if (side == 1) {
            tris.emplace_back(q[0], q[1], q[2]);
            tris.emplace_back(q[0], q[2], q[3]);
          } else {
            tris.emplace_back(q[0], q[2], q[1]);
            tris.emplace_back(q[0], q[3], q[2]);
          }
        }
  }
  Mesh m;
  m.V.resize(static_cast<Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) m.V.row(static_cast<Index>(i)) = verts[i];
  m.F.resize(static_cast<Index>(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i) m.F.row(static_cast<Index>(i)) = tris[i];
  return m;
}

Eigen::MatrixXd demo_deformation(MatrixCRef P, double a, double length) {
  const double wave = std::sin(std::numbers::pi * a);  // 0 -> 1 -> 0
  const double stretch = 1.0 + 0.25 * std::sin(2.0 * std::numbers::pi * a);
  const double twist = 0.9 * wave;                     // radians at the tip
  const double curvature = 0.6 * std::sin(std::numbers::pi * a) / length;
  Eigen::MatrixXd Q(P.rows(), 3);
  for (Index i = 0; i < P.rows(); ++i) {
    Eigen::Vector3d p = P.row(i).transpose();
    const double s = (p.z() + length) / (2.0 * length);  // 0 at the base, 1 at the tip
    // Stretch along z (volume roughly kept), twist about z growing to the tip,
    // then bend the z axis into an arc in the xz plane.
    p.x() /= std::sqrt(stretch);
    p.y() /= std::sqrt(stretch);
    p.z() = -length + (p.z() + length) * stretch;
    p = Eigen::AngleAxisd(twist * s, Eigen::Vector3d::UnitZ()) * p;
    if (curvature > 1e-12) {
      const double arc = p.z() + length;
      const double r = 1.0 / curvature - p.x();
      const double th = arc * curvature;
      p = Eigen::Vector3d(1.0 / curvature - r * std::cos(th), p.y(), -length + r * std::sin(th));
    }
    Q.row(i) = p.transpose();
  }
  return Q;
}

DemoScene make_demo_scene(const DemoOptions& options) {
  if (options.frames < 1 || options.resolution < 4 || options.cage_segments < 1)
    throw InvalidInputError("demo: frames >= 1, resolution >= 4 and cage segments >= 1 required");
  const double length = 1.5;
  DemoScene scene;
  const int along = static_cast<int>(options.resolution);
  const int across = std::max(2, along / 8);
  scene.shape = box_mesh({0.3, 0.3, length}, {across, across, along});
  // Round the bar's square cross-section halfway to a circle (square -> circle
  // scales (x, y) by max(|x|, |y|) / r), so the shape is not a box itself.
  for (Index i = 0; i < scene.shape.V.rows(); ++i) {
    auto p = scene.shape.V.row(i);
    const double r = std::hypot(p.x(), p.y());
    if (r == 0) continue;
    const double s = 0.5 + 0.5 * std::max(std::abs(p.x()), std::abs(p.y())) / r;
    p.x() *= s;
    p.y() *= s;
  }
  scene.cage = box_mesh({0.5, 0.5, length + 0.2},
                        {2, 2, static_cast<int>(options.cage_segments)});
  scene.sequence.X.resize(scene.shape.V.rows(), 3 * options.frames);
  scene.sequence.fps = 24.0;
  for (Index t = 0; t < options.frames; ++t) {
    const double a = options.frames > 1 ? static_cast<double>(t) / (options.frames - 1) : 0.0;
    scene.sequence.frame(t) = demo_deformation(scene.shape.V, a, length);
  }
  return scene;
}

}  // namespace cager
