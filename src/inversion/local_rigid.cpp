#include <cager/errors.hpp>
#include <cager/inversion/local_rigid.hpp>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <numeric>
#include <string>

namespace cager {

namespace {

void check_inputs(MatrixCRef C_R, MatrixCRef P_R, MatrixCRef X, const LocalRigidOptions& o) {
  if (C_R.cols() != 3 || C_R.rows() == 0) throw InvalidInputError("local_rigid_motions: cage must be #V by 3");
  if (P_R.cols() != 3 || P_R.rows() < 3)
    throw InvalidInputError("local_rigid_motions: reference points must be #P by 3 with #P >= 3");
  if (X.rows() != P_R.rows() || X.cols() % 3 != 0)
    throw InvalidInputError("local_rigid_motions: frames must be " + std::to_string(P_R.rows()) +
                            " by 3T (got " + std::to_string(X.rows()) + " by " +
                            std::to_string(X.cols()) + ")");
  if (o.neighbours < 3) throw InvalidInputError("local_rigid_motions: neighbours must be >= 3");
  if (!C_R.allFinite() || !P_R.allFinite() || !X.allFinite())
    throw InvalidInputError("local_rigid_motions: NaN or Inf in the inputs");
}

/// The k nearest points of P to c, nearest first, ties by index.
Eigen::VectorXi nearest(const Eigen::RowVector3d& c, MatrixCRef P, Index k) {
  std::vector<std::pair<double, int>> d(static_cast<std::size_t>(P.rows()));
  for (Index p = 0; p < P.rows(); ++p) d[static_cast<std::size_t>(p)] = {(P.row(p) - c).squaredNorm(), static_cast<int>(p)};
  std::partial_sort(d.begin(), d.begin() + k, d.end());
  Eigen::VectorXi r(k);
  for (Index j = 0; j < k; ++j) r(j) = d[static_cast<std::size_t>(j)].second;
  return r;
}

/// The rotation R (det +1) minimising sum ||R p_j - q_j||^2 over centred rows.
Eigen::Matrix3d kabsch(const Eigen::Matrix<double, Eigen::Dynamic, 3>& Pc,
                       const Eigen::Matrix<double, Eigen::Dynamic, 3>& Qc) {
  const Eigen::Matrix3d H = Pc.transpose() * Qc;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  if ((V * U.transpose()).determinant() < 0) S(2, 2) = -1.0;
  return V * S * U.transpose();
}

}  // namespace

namespace {

/// Each cage vertex's neighbourhood, centred at its reference centroid.
struct Neighbourhoods {
  Eigen::MatrixXi index;  ///< #V by k
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3>> centred;
  Eigen::MatrixXd offset;  ///< #V by 3: c_i - pbar_i
};

Neighbourhoods neighbourhoods(MatrixCRef C_R, MatrixCRef P_R, Index k) {
  const Index nv = C_R.rows();
  Neighbourhoods nb;
  nb.index.resize(nv, k);
  nb.centred.resize(static_cast<std::size_t>(nv));
  nb.offset.resize(nv, 3);
  for (Index i = 0; i < nv; ++i) {
    nb.index.row(i) = nearest(C_R.row(i), P_R, k).transpose();
    auto& Pc = nb.centred[static_cast<std::size_t>(i)];
    Pc.resize(k, 3);
    for (Index j = 0; j < k; ++j) Pc.row(j) = P_R.row(nb.index(i, j));
    const Eigen::RowVector3d pbar = Pc.colwise().mean();
    Pc.rowwise() -= pbar;
    nb.offset.row(i) = C_R.row(i) - pbar;
  }
  return nb;
}

/// The motions of frames [first, first + X.cols() / 3), X those frames.
void add_frames(const Neighbourhoods& nb, MatrixCRef X, Index first, LocalRigidMotions& r) {
  const Index nv = nb.index.rows(), k = nb.index.cols(), c = X.cols() / 3;
  Eigen::Matrix<double, Eigen::Dynamic, 3> Qc(k, 3);
  for (Index i = 0; i < nv; ++i) {
    const auto& Pc = nb.centred[static_cast<std::size_t>(i)];
    for (Index s = 0; s < c; ++s) {
      const Index t = first + s;
      for (Index j = 0; j < k; ++j) Qc.row(j) = X.block(nb.index(i, j), 3 * s, 1, 3);
      const Eigen::RowVector3d qbar = Qc.colwise().mean();
      Qc.rowwise() -= qbar;
      const Eigen::Matrix3d R = kabsch(Pc, Qc);
      r.rotations[static_cast<std::size_t>(t * nv + i)] = R;
      r.positions.block(i, 3 * t, 1, 3) = nb.offset.row(i) * R.transpose() + qbar;
    }
  }
}

LocalRigidMotions start_motions(const Neighbourhoods& nb, Index T) {
  LocalRigidMotions r;
  r.neighbourhoods = nb.index;
  r.rotations.resize(static_cast<std::size_t>(T * nb.index.rows()));
  r.positions.resize(nb.index.rows(), 3 * T);
  return r;
}

}  // namespace

LocalRigidMotions local_rigid_motions(MatrixCRef C_R, MatrixCRef P_R, MatrixCRef X,
                                      const LocalRigidOptions& options) {
  check_inputs(C_R, P_R, X, options);
  const Neighbourhoods nb = neighbourhoods(C_R, P_R, std::min(options.neighbours, P_R.rows()));
  LocalRigidMotions r = start_motions(nb, X.cols() / 3);
  add_frames(nb, X, 0, r);
  return r;
}

LocalRigidMotions local_rigid_motions(MatrixCRef C_R, MatrixCRef P_R, FrameSource& frames, Index chunk_frames,
                                      const LocalRigidOptions& options) {
  if (frames.points() != P_R.rows())
    throw InvalidInputError("local_rigid_motions: " + frames.name() + " has " + std::to_string(frames.points()) +
                            " points, the reference " + std::to_string(P_R.rows()));
  if (chunk_frames < 0) throw InvalidInputError("local_rigid_motions: chunk frames must be >= 0");
  check_inputs(C_R, P_R, Eigen::MatrixXd(P_R.rows(), 0), options);
  const Index T = frames.frames(), chunk = chunk_frames > 0 ? std::min(chunk_frames, T) : T;
  const Neighbourhoods nb = neighbourhoods(C_R, P_R, std::min(options.neighbours, P_R.rows()));
  LocalRigidMotions r = start_motions(nb, T);
  Eigen::MatrixXd X;
  for (Index t0 = 0; t0 < T; t0 += chunk) {
    frames.read(t0, std::min(chunk, T - t0), X);
    if (!X.allFinite()) throw InvalidInputError("local_rigid_motions: NaN or Inf in the inputs");
    add_frames(nb, X, t0, r);
  }
  return r;
}

Eigen::MatrixXd rotate_rows(const LocalRigidMotions& motions, MatrixCRef reference) {
  const Index nv = motions.positions.rows(), T = motions.positions.cols() / 3;
  if (reference.rows() != nv || reference.cols() != 3)
    throw InvalidInputError("rotate_rows: reference must be " + std::to_string(nv) + " by 3");
  Eigen::MatrixXd out(nv, 3 * T);
  for (Index t = 0; t < T; ++t)
    for (Index i = 0; i < nv; ++i)
      out.block(i, 3 * t, 1, 3) =
          reference.row(i) * motions.rotations[static_cast<std::size_t>(t * nv + i)].transpose();
  return out;
}

}  // namespace cager
