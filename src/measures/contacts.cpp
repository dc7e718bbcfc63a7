// Contacts: close pairs from a grid over the reference points, their widest
// distance over the frames, the air test at the midpoints of those that move
// apart, and regions as the connected parts of the pair graph.

#include <cager/errors.hpp>
#include <cager/measures/contacts.hpp>
#include <cager/measures/fast_winding.hpp>
#include <cager/mesh.hpp>

#include "internal/parallel.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>

namespace cager {
namespace {

/// Points per block of the pair search (fixed: the same pairs in the same
/// order whatever the thread count).
constexpr Index kBlock = 256;

void check_input(MatrixCRef V, IndexMatrixCRef F, MatrixCRef X, const ContactOptions& o) {
  const std::string where = "find_contacts: ";
  if (V.cols() != 3) throw InvalidInputError(where + "the points must be #P by 3");
  if (X.rows() != V.rows() || X.cols() % 3 != 0)
    throw InvalidInputError(where + "the frames must be #P by 3T with the " + std::to_string(V.rows()) +
                            " points of the shape, not " + std::to_string(X.rows()) + " by " +
                            std::to_string(X.cols()));
  if (!V.allFinite() || !X.allFinite()) throw InvalidInputError(where + "the points must be finite");
  if (F.size() > 0 && (F.cols() != 3 || F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw InvalidInputError(where + "the faces must be #F by 3 with indices in [0, " +
                            std::to_string(V.rows()) + ")");
  if (!(o.near > 0) || !std::isfinite(o.near) || !(o.apart > 0) || !std::isfinite(o.apart) ||
      !(o.region > 0) || !std::isfinite(o.region) || !std::isfinite(o.air))
    throw InvalidInputError(where + "near and apart must be positive and finite, air finite");
  for (const Index p : o.points)
    if (p < 0 || p >= V.rows())
      throw InvalidInputError(where + "point " + std::to_string(p) + " is out of range [0, " +
                              std::to_string(V.rows()) + ")");
}

/// The pairs (ids[a], ids[b]), a < b, closer than h, from a grid of cell h,
/// by fixed blocks of a: visit(block, pairs) gets each block's pairs in order
/// of a, then b, in parallel over blocks (so that they need not all be held).
/// With `wanted`, only the pairs with a wanted point. Returns the block count.
template <typename Visit>
Index visit_close_pairs(MatrixCRef V, const std::vector<Index>& ids, double h, const std::vector<char>& wanted,
                        Visit&& visit) {
  const Index n = static_cast<Index>(ids.size());
  if (n == 0) return 0;
  Eigen::RowVector3d lo = V.row(ids.front());
  for (const Index i : ids) lo = lo.cwiseMin(V.row(i));
  using Cell = std::array<long long, 3>;
  auto cell_of = [&](Index a) {
    Cell c;
    for (int d = 0; d < 3; ++d)
      c[static_cast<std::size_t>(d)] =
          static_cast<long long>(std::floor((V(ids[static_cast<std::size_t>(a)], d) - lo(d)) / h));
    return c;
  };
  std::vector<std::pair<Cell, Index>> sorted(static_cast<std::size_t>(n));
  for (Index a = 0; a < n; ++a) sorted[static_cast<std::size_t>(a)] = {cell_of(a), a};
  std::sort(sorted.begin(), sorted.end());
  const double h2 = h * h;
  auto is_wanted = [&](Index a) { return wanted[static_cast<std::size_t>(ids[static_cast<std::size_t>(a)])] != 0; };
  const Index block = kBlock, blocks = (n + block - 1) / block;
  internal::parallel_for_dynamic(blocks, 1, [&](std::ptrdiff_t blk) {
    std::vector<std::pair<Index, Index>> out;
    std::vector<Index> near;
    for (Index a = blk * block; a < std::min(n, (blk + 1) * block); ++a) {
      const Cell c = cell_of(a);
      const Index i = ids[static_cast<std::size_t>(a)];
      near.clear();
      for (long long dx = -1; dx <= 1; ++dx)
        for (long long dy = -1; dy <= 1; ++dy)
          for (long long dz = -1; dz <= 1; ++dz) {
            const Cell k{c[0] + dx, c[1] + dy, c[2] + dz};
            auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(k, Index{-1}));
            for (; it != sorted.end() && it->first == k; ++it) {
              const Index b = it->second;
              if (b <= a || (!wanted.empty() && !is_wanted(a) && !is_wanted(b))) continue;
              if ((V.row(i) - V.row(ids[static_cast<std::size_t>(b)])).squaredNorm() < h2) near.push_back(b);
            }
          }
      std::sort(near.begin(), near.end());
      for (const Index b : near) out.emplace_back(i, ids[static_cast<std::size_t>(b)]);
    }
    visit(static_cast<Index>(blk), out);
  });
  return blocks;
}

/// The same pairs in one list, in order.
std::vector<std::pair<Index, Index>> close_pairs(MatrixCRef V, const std::vector<Index>& ids, double h) {
  std::vector<std::vector<std::pair<Index, Index>>> found;
  found.resize(static_cast<std::size_t>((static_cast<Index>(ids.size()) + kBlock - 1) / kBlock));
  visit_close_pairs(V, ids, h, {}, [&](Index b, std::vector<std::pair<Index, Index>>& pairs) {
    found[static_cast<std::size_t>(b)] = std::move(pairs);
  });
  std::vector<std::pair<Index, Index>> all;
  for (auto& f : found) all.insert(all.end(), f.begin(), f.end());
  return all;
}

/// The close pairs (nearer than `near` at V) that move apart by more than
/// `apart` in the frames X, each with its widest distance and frame, in pair
/// order, and how many pairs were close.
struct MovingApart {
  std::vector<ContactPair> pairs;
  Index close = 0;
};

MovingApart pairs_moving_apart(MatrixCRef V, MatrixCRef X, const std::vector<char>& wanted, double near,
                               double apart) {
  const Index n = V.rows(), T = X.cols() / 3;
  std::vector<Index> every(static_cast<std::size_t>(n));
  std::iota(every.begin(), every.end(), Index{0});
  // Each block's close pairs, their widest distance over the frames taken
  // frame by frame (a frame's columns stay in cache while the block's pairs
  // read them); only the pairs that move apart are kept.
  const Index blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::vector<ContactPair>> kept(static_cast<std::size_t>(blocks));
  std::vector<Index> examined(static_cast<std::size_t>(blocks), 0);
  visit_close_pairs(V, every, near, wanted,
                    [&](Index b, const std::vector<std::pair<Index, Index>>& close) {
    std::vector<ContactPair> block(close.size());
    // The block's points, gathered once per frame into a small row-major
    // buffer: the pairs then read it from cache, not #P-long columns.
    std::vector<Index> local;
    local.reserve(2 * close.size());
    for (const auto& [i, j] : close) local.push_back(i), local.push_back(j);
    std::sort(local.begin(), local.end());
    local.erase(std::unique(local.begin(), local.end()), local.end());
    const auto slot = [&](Index i) {
      return 3 * (std::lower_bound(local.begin(), local.end(), i) - local.begin());
    };
    std::vector<std::array<std::ptrdiff_t, 2>> at(close.size());
    for (std::size_t k = 0; k < close.size(); ++k) {
      ContactPair& p = block[k];
      std::tie(p.i, p.j) = close[k];
      p.rest = (V.row(p.i) - V.row(p.j)).norm();
      p.widest = -1;
      at[k] = {slot(p.i), slot(p.j)};
    }
    std::vector<double> x(3 * local.size());
    for (Index t = 0; t < T; ++t) {
      for (int d = 0; d < 3; ++d) {
        const auto column = X.col(3 * t + d);
        for (std::size_t u = 0; u < local.size(); ++u) x[3 * u + static_cast<std::size_t>(d)] = column(local[u]);
      }
      for (std::size_t k = 0; k < block.size(); ++k) {
        const double* a = &x[static_cast<std::size_t>(at[k][0])];
        const double* c = &x[static_cast<std::size_t>(at[k][1])];
        const double d = std::sqrt((a[0] - c[0]) * (a[0] - c[0]) + (a[1] - c[1]) * (a[1] - c[1]) +
                                   (a[2] - c[2]) * (a[2] - c[2]));
        if (d > block[k].widest) block[k].widest = d, block[k].frame = t;
      }
    }
    examined[static_cast<std::size_t>(b)] = static_cast<Index>(close.size());
    for (const ContactPair& p : block)
      if (p.widest - p.rest > apart) kept[static_cast<std::size_t>(b)].push_back(p);
  });
  MovingApart out;
  for (std::size_t b = 0; b < kept.size(); ++b) {
    out.close += examined[b];
    out.pairs.insert(out.pairs.end(), kept[b].begin(), kept[b].end());
  }
  return out;
}

Index find_root(std::vector<Index>& parent, Index a) {
  while (parent[static_cast<std::size_t>(a)] != a) {
    parent[static_cast<std::size_t>(a)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
    a = parent[static_cast<std::size_t>(a)];
  }
  return a;
}

}  // namespace

ContactResult find_contacts(MatrixCRef V, IndexMatrixCRef F, MatrixCRef X, const ContactOptions& o) {
  check_input(V, F, X, o);
  ContactResult r;
  const Index n = V.rows();
  if (n < 2) return r;
  r.diagonal = bounding_box_diagonal(V);
  if (!(r.diagonal > 0)) return r;
  std::vector<char> wanted;
  if (!o.points.empty()) {
    wanted.assign(static_cast<std::size_t>(n), 0);
    for (const Index p : o.points) wanted[static_cast<std::size_t>(p)] = 1;
  }
  MovingApart moving = pairs_moving_apart(V, X, wanted, o.near * r.diagonal, o.apart * r.diagonal);
  r.close_pairs = moving.close;
  std::vector<ContactPair>& apart_list = moving.pairs;
  r.moving_apart = static_cast<Index>(apart_list.size());

  // Air between: the midpoint outside the shape (its faces), or no faces.
  if (F.rows() > 0 && !apart_list.empty()) {
    Eigen::MatrixXd mid(static_cast<Index>(apart_list.size()), 3);
    for (std::size_t k = 0; k < apart_list.size(); ++k)
      mid.row(static_cast<Index>(k)) = 0.5 * (V.row(apart_list[k].i) + V.row(apart_list[k].j));
    const Eigen::VectorXd w = fast_winding_numbers(V, F, mid).winding;
    for (std::size_t k = 0; k < apart_list.size(); ++k)
      if (w(static_cast<Index>(k)) <= o.air) r.pairs.push_back(apart_list[k]);
  } else {
    r.pairs = std::move(apart_list);
  }
  std::sort(r.pairs.begin(), r.pairs.end(), [](const ContactPair& a, const ContactPair& b) {
    return std::tie(b.widest, a.i, a.j) < std::tie(a.widest, b.i, b.j);
  });

  // Regions: the connected parts of the graph whose edges are the pairs and
  // the links between points in contact nearer than `region`, numbered in
  // order of their first (widest) pair.
  std::vector<Index> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), Index{0});
  const auto join = [&](Index i, Index j) {
    const Index a = find_root(parent, i), b = find_root(parent, j);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  };
  std::vector<Index> in_contact;
  for (const ContactPair& p : r.pairs) {
    join(p.i, p.j);
    in_contact.push_back(p.i);
    in_contact.push_back(p.j);
  }
  std::sort(in_contact.begin(), in_contact.end());
  in_contact.erase(std::unique(in_contact.begin(), in_contact.end()), in_contact.end());
  for (const auto& [i, j] : close_pairs(V, in_contact, o.region * r.diagonal)) join(i, j);
  std::vector<Index> region_of_root(static_cast<std::size_t>(n), -1);
  std::vector<char> counted(static_cast<std::size_t>(n), 0);
  for (const ContactPair& p : r.pairs) {
    const Index root = find_root(parent, p.i);
    Index& id = region_of_root[static_cast<std::size_t>(root)];
    if (id < 0) {
      id = static_cast<Index>(r.regions.size());
      ContactRegion region;
      region.widest = p;
      region.closest = p.rest;
      r.regions.push_back(region);
    }
    ContactRegion& region = r.regions[static_cast<std::size_t>(id)];
    ++region.pairs;
    region.closest = std::min(region.closest, p.rest);
    for (const Index q : {p.i, p.j})
      if (!counted[static_cast<std::size_t>(q)]) counted[static_cast<std::size_t>(q)] = 1, ++region.points;
    r.region_of_pair.push_back(id);
  }
  return r;
}

ContactPair widest_contact_of(const ContactResult& contacts, Index point) {
  for (const ContactPair& p : contacts.pairs)
    if (p.i == point || p.j == point) return p;
  return {};
}

}  // namespace cager
