#include <cager/errors.hpp>
#include <cager/measures/enclosure.hpp>
#include <cager/mesh.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace cager {

Sequence make_sequence(const std::vector<Eigen::MatrixXd>& frames, double fps) {
  Sequence s;
  s.fps = fps;
  if (frames.empty()) return s;
  const Index n = frames.front().rows();
  s.X.resize(n, 3 * static_cast<Index>(frames.size()));
  for (std::size_t t = 0; t < frames.size(); ++t) {
    if (frames[t].rows() != n || frames[t].cols() != 3)
      throw InvalidInputError("make_sequence: frame " + std::to_string(t) + " is " +
                              std::to_string(frames[t].rows()) + " by " +
                              std::to_string(frames[t].cols()) + ", expected " +
                              std::to_string(n) + " by 3");
    s.X.middleCols(3 * static_cast<Index>(t), 3) = frames[t];
  }
  return s;
}

Mesh concatenate(const std::vector<Mesh>& meshes) {
  Index nv = 0, nf = 0;
  for (const Mesh& m : meshes) {
    nv += m.V.rows();
    nf += m.F.rows();
  }
  Mesh out;
  out.V.resize(nv, 3);
  out.F.resize(nf, 3);
  Index v = 0, f = 0;
  for (const Mesh& m : meshes) {
    out.V.middleRows(v, m.V.rows()) = m.V;
    out.F.middleRows(f, m.F.rows()) = m.F.array() + static_cast<int>(v);
    v += m.V.rows();
    f += m.F.rows();
  }
  return out;
}

double bounding_box_diagonal(MatrixCRef P) {
  if (P.rows() == 0) return 0.0;
  return (P.colwise().maxCoeff() - P.colwise().minCoeff()).norm();
}

Eigen::MatrixXi edges(IndexMatrixCRef F) {
  std::vector<std::pair<int, int>> e;
  e.reserve(static_cast<std::size_t>(F.rows()) * 3);
  for (Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      if (a != b) e.emplace_back(std::min(a, b), std::max(a, b));  // a repeated-vertex triangle has no edge (i, i)
    }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  Eigen::MatrixXi E(static_cast<Index>(e.size()), 2);
  for (std::size_t i = 0; i < e.size(); ++i) {
    E(static_cast<Index>(i), 0) = e[i].first;
    E(static_cast<Index>(i), 1) = e[i].second;
  }
  return E;
}

double signed_volume(MatrixCRef V, IndexMatrixCRef F) {
  double vol = 0.0;
  for (Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    vol += a.dot(b.cross(c));
  }
  return vol / 6.0;
}

Eigen::VectorXi connected_components(Index vertices, IndexMatrixCRef F) {
  // Union-find over the face corners.
  std::vector<int> parent(static_cast<std::size_t>(vertices));
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  const auto find = [&](int v) {
    while (parent[static_cast<std::size_t>(v)] != v) {
      parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
      v = parent[static_cast<std::size_t>(v)];
    }
    return v;
  };
  std::vector<char> used(static_cast<std::size_t>(vertices), 0);
  for (Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < F.cols(); ++c) {
      const int v = F(f, c);
      if (v < 0 || v >= vertices)
        throw InvalidInputError("connected_components: face " + std::to_string(f) + " references vertex " +
                                std::to_string(v) + " (" + std::to_string(vertices) + " vertices)");
      used[static_cast<std::size_t>(v)] = 1;
      const int a = find(v), b = find(F(f, 0));
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  Eigen::VectorXi label = Eigen::VectorXi::Constant(vertices, -1);
  std::vector<int> root_label(static_cast<std::size_t>(vertices), -1);
  int next = 0;
  for (Index v = 0; v < vertices; ++v) {
    if (!used[static_cast<std::size_t>(v)]) continue;
    int& l = root_label[static_cast<std::size_t>(find(static_cast<int>(v)))];
    if (l < 0) l = next++;
    label(v) = l;
  }
  return label;
}

CageCheckResult check_cage(MatrixCRef C, IndexMatrixCRef CF) {
  CageCheckResult r;
  if (C.cols() != 3 || CF.cols() != 3 || C.rows() < kMinCageVertices || CF.rows() < kMinCageFaces) {
    r.problem = "a cage needs at least 4 vertices and 4 triangles (got " +
                std::to_string(C.rows()) + " vertices, " + std::to_string(CF.rows()) +
                " faces)";
    return r;
  }
  if (!C.allFinite()) {
    r.problem = "cage vertices contain NaN or infinite values";
    return r;
  }
  const double diag = bounding_box_diagonal(C);
  // Directed half-edge counts: a closed, consistently oriented surface uses each
  // undirected edge exactly once in each direction.
  std::map<std::pair<int, int>, int> directed;
  for (Index f = 0; f < CF.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = CF(f, c);
      if (v < 0 || v >= C.rows()) {
        r.problem = "face " + std::to_string(f) + " references vertex " + std::to_string(v) +
                    " (cage has " + std::to_string(C.rows()) + ")";
        return r;
      }
    }
    const int a = CF(f, 0), b = CF(f, 1), c = CF(f, 2);
    const Eigen::Vector3d pa = C.row(a), pb = C.row(b), pc = C.row(c);
    if (a == b || b == c || a == c || (pb - pa).cross(pc - pa).norm() <= 1e-14 * diag * diag) {
      r.degenerate_faces = true;
      if (r.problem.empty())
        r.problem = "face " + std::to_string(f) + " is degenerate (zero area or repeated vertex)";
    }
    for (int k = 0; k < 3; ++k) ++directed[{CF(f, k), CF(f, (k + 1) % 3)}];
  }
  const Eigen::VectorXi label = connected_components(C.rows(), CF);
  r.components = label.size() ? label.maxCoeff() + 1 : 0;
  for (Index v = 0; v < C.rows(); ++v)
    if (label(v) < 0) {
      if (r.unreferenced_vertices++ == 0) r.first_unreferenced_vertex = v;
    }
  if (r.unreferenced_vertices > 0 && r.problem.empty())
    r.problem = "vertex " + std::to_string(r.first_unreferenced_vertex) + " is used by no face" +
                (r.unreferenced_vertices > 1
                     ? " (nor are " + std::to_string(r.unreferenced_vertices - 1) + " other vertices)"
                     : std::string()) +
                ": a cage vertex no face uses is an unknown no point depends on; remove it";
  bool oriented = true;
  for (const auto& [e, count] : directed) {
    const auto rev = directed.find({e.second, e.first});
    const int back = rev == directed.end() ? 0 : rev->second;
    if (count > 1) oriented = false;
    if (e.first < e.second || rev == directed.end()) {
      const int total = count + back;
      if (total == 1) ++r.boundary_edges;
      else if (total > 2) ++r.nonmanifold_edges;
      else if (count != 1 || back != 1) oriented = false;
    }
  }
  r.closed = r.boundary_edges == 0 && r.nonmanifold_edges == 0;
  r.consistently_oriented = oriented;
  r.volume = signed_volume(C, CF);
  r.outward = r.volume > 0;
  r.flat = std::abs(r.volume) <= 1e-10 * diag * diag * diag;
  if (r.problem.empty()) {
    if (!r.closed)
      r.problem = "cage is not closed (" + std::to_string(r.boundary_edges) + " boundary edges, " +
                  std::to_string(r.nonmanifold_edges) + " non-manifold edges)";
    else if (!r.consistently_oriented)
      r.problem = "cage faces are not consistently oriented";
    else if (r.flat)
      r.problem = "cage is flat: it encloses no volume (signed volume " + std::to_string(r.volume) +
                  "; are its vertices coplanar?)";
    else if (!r.outward)
      r.problem = "cage is oriented inward (negative volume); flip its faces";
  }
  return r;
}

void require_valid_cage(MatrixCRef C, IndexMatrixCRef CF, const std::string& what) {
  const CageCheckResult r = check_cage(C, CF);
  if (!r.ok()) throw InvalidInputError(what + ": " + r.problem);
}

Index component_enclosing_nothing(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P) {
  const Eigen::VectorXi label = connected_components(C.rows(), CF);
  const Index count = label.size() ? label.maxCoeff() + 1 : 0;
  if (count < 2) return -1;
  for (Index k = 0; k < count; ++k) {
    std::vector<Index> faces;
    for (Index f = 0; f < CF.rows(); ++f)
      if (label(CF(f, 0)) == k) faces.push_back(f);
    Eigen::MatrixXi Fk(static_cast<Index>(faces.size()), 3);
    for (std::size_t i = 0; i < faces.size(); ++i) Fk.row(static_cast<Index>(i)) = CF.row(faces[i]);
    if (!(winding_numbers(C, Fk, P).array() > 0.5).any()) return k;
  }
  return -1;
}

void require_components_enclose(MatrixCRef C, IndexMatrixCRef CF, MatrixCRef P, const std::string& what) {
  const Index k = component_enclosing_nothing(C, CF, P);
  if (k < 0) return;
  const Eigen::VectorXi label = connected_components(C.rows(), CF);
  Index first = 0, size = 0;
  for (Index v = 0; v < label.size(); ++v)
    if (label(v) == k && size++ == 0) first = v;
  throw InvalidInputError(what + ": the cage has " + std::to_string(label.maxCoeff() + 1) +
                          " components and component " + std::to_string(k + 1) + " (" +
                          std::to_string(size) + " vertices from vertex " + std::to_string(first) +
                          ") encloses none of the " + std::to_string(P.rows()) +
                          " points, so they cannot determine its vertices; remove it");
}

void require_finite(MatrixCRef X, const std::string& what) {
  if (X.allFinite()) return;
  for (Index i = 0; i < X.rows(); ++i)
    for (Index j = 0; j < X.cols(); ++j)
      if (!std::isfinite(X(i, j)))
        throw InvalidInputError(what + ": non-finite value at row " + std::to_string(i) +
                                ", column " + std::to_string(j));
}

}  // namespace cager
