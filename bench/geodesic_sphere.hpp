#pragma once
// A geodesic sphere cage for the benchmarks.

#include <cager/mesh.hpp>

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <map>
#include <tuple>
#include <vector>

namespace cager::bench {

// Geodesic sphere of radius 1: each icosahedron face split into n^2 triangles,
// 10 n^2 + 2 vertices (n = 6: 362 vertices, 720 triangles, close to the
// real cages' ~350 vertices), outward oriented.
inline cager::Mesh mvc_geodesic_sphere(int n) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::vector<Eigen::Vector3d> ico = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                            {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                            {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  const std::vector<std::array<int, 3>> faces = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  // Weld lattice points shared by neighbouring faces by their rounded position.
  std::map<std::tuple<long, long, long>, int> index;
  std::vector<Eigen::Vector3d> verts;
  auto vertex = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = p.normalized();
    const auto key = std::make_tuple(std::lround(q.x() * 1e9), std::lround(q.y() * 1e9),
                                     std::lround(q.z() * 1e9));
    const auto [it, inserted] = index.try_emplace(key, static_cast<int>(verts.size()));
    if (inserted) verts.push_back(q);
    return it->second;
  };
  std::vector<std::array<int, 3>> tris;
  for (const auto& f : faces) {
    const Eigen::Vector3d &a = ico[f[0]], &b = ico[f[1]], &c = ico[f[2]];
    auto at = [&](int i, int j) {  // lattice point a + i/n (b - a) + j/n (c - a)
      return vertex(a + (static_cast<double>(i) / n) * (b - a) +
                    (static_cast<double>(j) / n) * (c - a));
    };
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j) {
        tris.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
        if (i + j + 1 < n) tris.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
      }
  }
  cager::Mesh m;
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = verts[i];
  m.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (std::size_t i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) m.F(static_cast<Eigen::Index>(i), k) = tris[i][k];
  return m;
}

}  // namespace cager::bench
