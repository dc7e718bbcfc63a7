// The measures of a cage animation (SPEC section 5), accumulated frame by
// frame in order. Every per-frame quantity is computed from that frame (and
// the two before it, for the jitter) by scalar loops over fresh per-frame
// copies, and the sums over frames run in frame order, so the result is the
// same bits however the frames arrive in chunks.

#include <cager/errors.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>

#include <Eigen/Sparse>

#include "internal/frame_product.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace cager {

namespace {

/// sum_i ||a_i - 2 b_i + c_i|| over the rows of three frames (rows by 3).
double acceleration_sum(const Eigen::MatrixXd& next, const Eigen::MatrixXd& now, const Eigen::MatrixXd& before) {
  double sum = 0.0;
  for (Index i = 0; i < now.rows(); ++i) {
    double s2 = 0.0;
    for (Index c = 0; c < 3; ++c) {
      const double a = next(i, c) - 2.0 * now(i, c) + before(i, c);
      s2 += a * a;
    }
    sum += std::sqrt(s2);
  }
  return sum;
}

/// Rolling last two frames of a sequence, for its acceleration.
struct Acceleration {
  Eigen::MatrixXd before, now;
  Index seen = 0;
  double sum = 0.0;
  void add(Eigen::MatrixXd next) {
    if (seen >= 2) sum += acceleration_sum(next, now, before);
    before = std::move(now);
    now = std::move(next);
    ++seen;
  }
};

}  // namespace

struct SequenceMeasuresAccumulator::State {
  Eigen::Ref<const Eigen::MatrixXd> W;
  Eigen::MatrixXd C_R;
  Eigen::MatrixXi E;
  Eigen::VectorXd len_R;
  Eigen::SparseMatrix<double> L;
  double laplacian_ref = 0.0;
  Index frames = 0, added = 0;
  SequenceMeasures r;
  std::vector<double> stretch;
  Acceleration cage, motion;

  explicit State(MatrixCRef W_) : W(W_) {}
  void add_frame(const Eigen::MatrixXd& Q, Index t, MatrixCRef cages, MatrixCRef X);
};

SequenceMeasuresAccumulator::SequenceMeasuresAccumulator(MatrixCRef W, MatrixCRef C_R, IndexMatrixCRef CF,
                                                         MatrixCRef P_R, Index frames)
    : state_(std::make_unique<State>(W)) {
  const Index n = W.rows(), nv = C_R.rows();
  if (P_R.rows() != n || P_R.cols() != 3 || nv > W.cols() || frames < 0)
    throw InvalidInputError("measure_sequence: inconsistent shapes (F " + std::to_string(n) + " by " +
                            std::to_string(W.cols()) + ", reference points " + std::to_string(P_R.rows()) +
                            ", cage vertices " + std::to_string(nv) + ")");
  State& s = *state_;
  s.C_R = C_R;
  s.frames = frames;
  s.r.diagonal = bounding_box_diagonal(P_R);
  s.r.l2.resize(frames);
  s.r.linf.resize(frames);
  s.r.linf_point.resize(frames);
  s.E = edges(CF);
  s.len_R.resize(s.E.rows());
  for (Index e = 0; e < s.E.rows(); ++e) s.len_R(e) = (C_R.row(s.E(e, 0)) - C_R.row(s.E(e, 1))).norm();
  s.stretch.reserve(static_cast<std::size_t>(s.E.rows() * frames));
  s.L = uniform_laplacian(nv, CF);
  s.laplacian_ref = (s.L * s.C_R).norm();
}

SequenceMeasuresAccumulator::~SequenceMeasuresAccumulator() = default;
SequenceMeasuresAccumulator::SequenceMeasuresAccumulator(SequenceMeasuresAccumulator&&) noexcept = default;
SequenceMeasuresAccumulator& SequenceMeasuresAccumulator::operator=(SequenceMeasuresAccumulator&&) noexcept = default;

void SequenceMeasuresAccumulator::State::add_frame(const Eigen::MatrixXd& Q, Index t, MatrixCRef cages,
                                                   MatrixCRef X) {
  const Index n = W.rows(), nv = C_R.rows();
  const double diag = r.diagonal > 0 ? r.diagonal : 1.0;
  const Eigen::MatrixXd Xt = X.middleCols(3 * t, 3);
  double e2_sum = 0.0, e2_max = 0.0;
  Index worst = 0;
  for (Index i = 0; i < n; ++i) {
    const double d0 = Q(i, 3 * t) - Xt(i, 0), d1 = Q(i, 3 * t + 1) - Xt(i, 1), d2 = Q(i, 3 * t + 2) - Xt(i, 2);
    const double e2 = d0 * d0 + d1 * d1 + d2 * d2;
    e2_sum += e2;
    if (e2 > e2_max) e2_max = e2, worst = i;
  }
  r.l2(added) = n > 0 ? std::sqrt(e2_sum / static_cast<double>(n)) / diag : 0.0;
  r.linf(added) = std::sqrt(e2_max) / diag;
  r.linf_point(added) = n > 0 ? static_cast<int>(worst) : -1;

  Eigen::MatrixXd Ct = cages.block(0, 3 * t, nv, 3);
  for (Index e = 0; e < E.rows(); ++e) {
    const double len = (Ct.row(E(e, 0)) - Ct.row(E(e, 1))).norm();
    stretch.push_back(len > 0 && len_R(e) > 0 ? std::abs(std::log(len / len_R(e)))
                                              : std::numeric_limits<double>::infinity());
  }
  const Eigen::MatrixXd LC = L * Ct;
  const double v = LC.norm();
  r.laplacian_ratio_max = std::max(r.laplacian_ratio_max, laplacian_ref > 0 ? v / laplacian_ref : 0.0);
  cage.add(std::move(Ct));
  motion.add(Xt);
  ++added;
}

void SequenceMeasuresAccumulator::add(MatrixCRef cages, MatrixCRef X) {
  State& s = *state_;
  const Index c = X.cols() / 3;
  if (X.rows() != s.W.rows() || X.cols() % 3 != 0 || cages.rows() != s.W.cols() || cages.cols() != X.cols())
    throw InvalidInputError("measure_sequence: inconsistent shapes (F " + std::to_string(s.W.rows()) + " by " +
                            std::to_string(s.W.cols()) + ", cages " + std::to_string(cages.rows()) + " by " +
                            std::to_string(cages.cols()) + ", frames " + std::to_string(X.rows()) + " by " +
                            std::to_string(X.cols()) + ")");
  if (s.added + c > s.frames)
    throw InvalidInputError("measure_sequence: more frames than the " + std::to_string(s.frames) + " announced");
  const Eigen::MatrixXd Q = internal::frame_products(s.W, cages);
  for (Index t = 0; t < c; ++t) s.add_frame(Q, t, cages, X);
}

SequenceMeasures SequenceMeasuresAccumulator::result() const {
  const State& s = *state_;
  if (s.added != s.frames)
    throw InvalidInputError("measure_sequence: " + std::to_string(s.added) + " of " + std::to_string(s.frames) +
                            " frames were given");
  SequenceMeasures r = s.r;
  const Index T = s.frames, n = s.W.rows(), nv = s.C_R.rows();
  const double diag = r.diagonal > 0 ? r.diagonal : 1.0;
  if (T > 0) {
    r.l2_mean = r.l2.mean();
    r.l2_max = r.l2.maxCoeff();
    r.linf_mean = r.linf.mean();
    r.linf_max = r.linf.maxCoeff(&r.worst_frame);  // the first frame of the largest
    r.worst_point = r.linf_point(r.worst_frame);
  }
  // Jitter of the cage vertices against the motion's own acceleration.
  const double interior = static_cast<double>(T - 2);
  r.jitter = T >= 3 && nv > 0 ? s.cage.sum / (static_cast<double>(nv) * interior) / diag : 0.0;
  r.motion_jitter = T >= 3 && n > 0 ? s.motion.sum / (static_cast<double>(n) * interior) / diag : 0.0;
  r.jitter_ratio = r.motion_jitter > 0 ? r.jitter / r.motion_jitter : 0.0;
  if (!s.stretch.empty()) {
    std::vector<double> stretch = s.stretch;
    r.edge_stretch_max = *std::max_element(stretch.begin(), stretch.end());
    const auto k = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(stretch.size()))) - 1;
    std::nth_element(stretch.begin(), stretch.begin() + static_cast<std::ptrdiff_t>(k), stretch.end());
    r.edge_stretch_p95 = stretch[k];
  }
  return r;
}

SequenceMeasures measure_sequence(MatrixCRef W, MatrixCRef cages, MatrixCRef X, MatrixCRef C_R,
                                  IndexMatrixCRef CF, MatrixCRef P_R) {
  const Index n = W.rows(), m = W.cols(), nv = C_R.rows();
  if (X.rows() != n || X.cols() % 3 != 0 || cages.rows() != m || cages.cols() != X.cols() ||
      P_R.rows() != n || nv > m)
    throw InvalidInputError("measure_sequence: inconsistent shapes (F " + std::to_string(n) +
                            " by " + std::to_string(m) + ", cages " +
                            std::to_string(cages.rows()) + " by " + std::to_string(cages.cols()) +
                            ", frames " + std::to_string(X.rows()) + " by " +
                            std::to_string(X.cols()) + ")");
  const Index T = X.cols() / 3;
  SequenceMeasuresAccumulator acc(W, C_R, CF, P_R, T);
  // Reconstructed a chunk of frames at a time: bounded memory.
  const Index chunk = std::max<Index>(1, std::min<Index>(T, (Index{1} << 24) / std::max<Index>(1, 3 * n)));
  for (Index t0 = 0; t0 < T; t0 += chunk) {
    const Index tc = std::min(chunk, T - t0);
    acc.add(cages.middleCols(3 * t0, 3 * tc), X.middleCols(3 * t0, 3 * tc));
  }
  return acc.result();
}

}  // namespace cager
