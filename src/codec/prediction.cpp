#include "codec/prediction.hpp"

#include <cager/mesh.hpp>

namespace cager::internal {

EarlierNeighbours earlier_neighbours(Index n, IndexMatrixCRef F) {
  // edges() gives each undirected edge once, i < j, sorted: filled in that
  // order, every list comes out sorted.
  const Eigen::MatrixXi E = F.rows() > 0 ? edges(F) : Eigen::MatrixXi(0, 2);
  // A triangle with a repeated vertex (f 1 1 2) would yield the edge (i, i):
  // a point is not its own earlier neighbour (the decoder has not decoded it
  // when it predicts it).
  auto earlier = [&](Index e) { return E(e, 0) < E(e, 1); };
  EarlierNeighbours nb;
  nb.offsets.assign(static_cast<std::size_t>(n) + 1, 0);
  for (Index e = 0; e < E.rows(); ++e)
    if (earlier(e)) ++nb.offsets[static_cast<std::size_t>(E(e, 1)) + 1];
  for (std::size_t i = 1; i < nb.offsets.size(); ++i) nb.offsets[i] += nb.offsets[i - 1];
  nb.list.resize(nb.offsets.back());
  std::vector<std::uint32_t> fill(nb.offsets.begin(), nb.offsets.end() - 1);
  for (Index e = 0; e < E.rows(); ++e)
    if (earlier(e)) nb.list[fill[static_cast<std::size_t>(E(e, 1))]++] = static_cast<std::uint32_t>(E(e, 0));
  return nb;
}

}  // namespace cager::internal
