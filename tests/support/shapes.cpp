#include "support/shapes.hpp"

#include <cager/demo.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <utility>
#include <vector>

namespace cager::test {

Mesh tetrahedron() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1;
  m.F.resize(4, 3);
  m.F << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;
  // Orient outward: flip all if the signed volume is negative.
  if (signed_volume(m.V, m.F) < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

Mesh cube() { return box(1, 1, 1, 1, 1, 1); }

Mesh box(double sx, double sy, double sz, int nx, int ny, int nz) {
  return box_mesh({sx, sy, sz}, {nx, ny, nz});
}

Mesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t},  {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      nf.emplace_back(tri[0], a, c);
      nf.emplace_back(tri[1], b, a);
      nf.emplace_back(tri[2], c, b);
      nf.emplace_back(a, b, c);
    }
    f = std::move(nf);
  }
  Mesh m;
  m.V.resize(static_cast<Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Index>(i)) = v[i];
  m.F.resize(static_cast<Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Index>(i)) = f[i];
  if (signed_volume(m.V, m.F) < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

Eigen::MatrixXd random_points(Index n, double lo, double hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd P(n, 3);
  for (Index i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) P(i, c) = u(rng);
  return P;
}

Eigen::MatrixXd random_points_in_ball(Index n, double r, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd P(n, 3);
  for (Index i = 0; i < n;) {
    Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (p.norm() < 0.999) P.row(i++) = r * p;
  }
  return P;
}

Eigen::MatrixXd animate_cage(const Eigen::MatrixXd& C_R, Index frames, const std::string& kind,
                             unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
  Eigen::Matrix3d M0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M0(i, j) = 0.3 * u(rng);
  const double extent = (C_R.colwise().maxCoeff() - C_R.colwise().minCoeff()).maxCoeff();
  Eigen::MatrixXd out(C_R.rows(), 3 * frames);
  for (Index t = 0; t < frames; ++t) {
    const double a = frames > 1 ? static_cast<double>(t) / static_cast<double>(frames - 1) : 0.0;
    Eigen::MatrixXd Ct(C_R.rows(), 3);
    for (Index i = 0; i < C_R.rows(); ++i) {
      Eigen::Vector3d p = C_R.row(i).transpose();
      if (kind == "rigid") {
        p = Eigen::AngleAxisd(1.2 * a, axis) * p + a * 0.5 * extent * axis;
      } else if (kind == "affine") {
        p = (Eigen::Matrix3d::Identity() + a * M0) * p + a * Eigen::Vector3d(0.1, -0.2, 0.3);
      } else if (kind == "twist") {
        const double ang = 1.5 * a * p.z() / extent;
        p = Eigen::AngleAxisd(ang, Eigen::Vector3d::UnitZ()) * p;
      } else if (kind == "bend") {
        const double k = 1.2 * a / extent;  // curvature
        if (k > 1e-12) {
          const double th = k * p.z();
          const double r = 1.0 / k - p.x();
          p = Eigen::Vector3d(1.0 / k - r * std::cos(th), p.y(), r * std::sin(th));
        }
      } else if (kind == "stretch") {
        const double s = 1.0 + 0.5 * a;
        p = Eigen::Vector3d(p.x() / std::sqrt(s), p.y() / std::sqrt(s), p.z() * s);
      } else {
        // "random": independent jitter of every vertex (a cage no smooth
        // motion makes), zero at the reference frame.
        p += a * 0.05 * extent * Eigen::Vector3d(u(rng), u(rng), u(rng));
      }
      Ct.row(i) = p.transpose();
    }
    out.middleCols(3 * t, 3) = Ct;
  }
  return out;
}

std::string shared_dataset(const std::string& name) {
  const std::filesystem::path p = std::filesystem::path(CAGER_SHARED_DATA_DIR) / name;
  std::error_code ec;
  if (std::filesystem::exists(p / "animation.pc2", ec)) return p.string();
  return {};
}

Eigen::MatrixXd random_matrix(Index n, Index m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd A(n, m);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < m; ++j) A(i, j) = g(rng);
  return A;
}

Eigen::MatrixXd rows_of(const Eigen::MatrixXd& A, const Eigen::VectorXi& rows) {
  Eigen::MatrixXd S(rows.size(), A.cols());
  for (Index i = 0; i < rows.size(); ++i) S.row(i) = A.row(rows(i));
  return S;
}

}  // namespace cager::test
