#include <cager/codec/decoder.hpp>

#include <cager/coordinates/green.hpp>
#include <cager/errors.hpp>
#include <cager/mesh.hpp>

#include "internal/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace cager {
namespace {

// Rows of F per block. One frame: 256 rows of a few hundred float32 unknowns
// fill a few hundred kB, so a block stays in a core's L2 cache while its
// product runs. All frames: a product per block large enough for the GEMM
// kernel's own cache blocking to pay off. Fixed, so that the output does not
// depend on the thread count.
constexpr Index kBlockRows = 256;
constexpr Index kBatchBlockRows = 512;

void check_cages(const FrameDecoder& d, MatrixCRef cages, const char* what) {
  if (cages.rows() != d.unknowns() || cages.cols() == 0 || cages.cols() % 3 != 0)
    throw InvalidInputError(std::string(what) + ": cage frames are " + std::to_string(cages.rows()) + " by " +
                            std::to_string(cages.cols()) + ", expected " + std::to_string(d.unknowns()) +
                            " (unknowns) by 3T");
  require_finite(cages, what);
}

/// The unknowns as float32, vertex positions relative to the decoder's origin.
Eigen::MatrixXf centred(const FrameDecoder& d, MatrixCRef cages) {
  Eigen::MatrixXf Cf(cages.rows(), cages.cols());
  for (Index c = 0; c < cages.cols(); ++c) {
    const double o = d.origin(c % 3);
    for (Index j = 0; j < cages.rows(); ++j)
      Cf(j, c) = static_cast<float>(j < d.cage_vertices ? cages(j, c) - o : cages(j, c));
  }
  return Cf;
}

/// Rows [r0, r0 + rows) of F times the frame (x, y, z: columns of m
/// unknowns) into Pb (rows by 3). Each entry is its sum over the unknowns in
/// order, so a frame's bytes depend on nothing but that frame: not on the
/// frames decoded with it (a GEMM over several frames rounds a column
/// differently with the columns beside it). Strips of rows keep the sums in
/// registers; the block of F stays in cache over the frames.
void frame_product(const Eigen::MatrixXf& F, Index r0, Index rows, const float* x, const float* y, const float* z,
                   Eigen::MatrixXf& Pb) {
  constexpr Index kStrip = 32;
  const Index m = F.cols();
  Index i0 = 0;
  for (; i0 + kStrip <= rows; i0 += kStrip) {
    float ax[kStrip] = {}, ay[kStrip] = {}, az[kStrip] = {};
    for (Index j = 0; j < m; ++j) {
      const float* p = F.col(j).data() + r0 + i0;
      const float cx = x[j], cy = y[j], cz = z[j];
      for (Index i = 0; i < kStrip; ++i) {
        ax[i] += p[i] * cx;
        ay[i] += p[i] * cy;
        az[i] += p[i] * cz;
      }
    }
    for (Index i = 0; i < kStrip; ++i) {
      Pb(i0 + i, 0) = ax[i];
      Pb(i0 + i, 1) = ay[i];
      Pb(i0 + i, 2) = az[i];
    }
  }
  for (; i0 < rows; ++i0) {
    float ax = 0, ay = 0, az = 0;
    for (Index j = 0; j < m; ++j) {
      const float p = F(r0 + i0, j);
      ax += p * x[j];
      ay += p * y[j];
      az += p * z[j];
    }
    Pb(i0, 0) = ax;
    Pb(i0, 1) = ay;
    Pb(i0, 2) = az;
  }
}

}  // namespace

FrameDecoder make_frame_decoder(MatrixCRef F, MatrixCRef C) {
  if (C.cols() != 3 || C.rows() < 1 || F.cols() < C.rows() || F.rows() < 1)
    throw InvalidInputError("make_frame_decoder: F is " + std::to_string(F.rows()) + " by " +
                            std::to_string(F.cols()) + " and the cage " + std::to_string(C.rows()) +
                            " by " + std::to_string(C.cols()) + "; F needs a column per cage vertex");
  require_finite(F, "make_frame_decoder: F");
  require_finite(C, "make_frame_decoder: cage");
  FrameDecoder d;
  d.cage_vertices = C.rows();
  d.origin = C.colwise().mean();
  d.row_sums = F.leftCols(C.rows()).rowwise().sum();
  d.abs_row_sum_max = F.cwiseAbs().rowwise().sum().maxCoeff();
  d.tolerance = 1e-4 * bounding_box_diagonal(C);
  d.F = F.cast<float>();
  d.F64 = F;
  return d;
}

FrameDecoder make_frame_decoder(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF,
                                const CoordinatesOptions& coordinates) {
  require_valid_cage(C, CF, "make_frame_decoder: reference cage");
  return make_frame_decoder(compute_coordinates(C, CF, P_R, coordinates), C);
}

FrameDecoder make_frame_decoder(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF,
                                const CoordinatesOptions& coordinates, const CoordinateCorrections& corrections) {
  require_valid_cage(C, CF, "make_frame_decoder: reference cage");
  Eigen::MatrixXd F = compute_coordinates(C, CF, P_R, coordinates);
  add_corrections(corrections, F);
  return make_frame_decoder(F, C);
}

bool decodes_in_float64(const FrameDecoder& d, MatrixCRef cages) {
  check_cages(d, cages, "decode_frames");
  double reach = 0;  // max |C_j - o| over every frame's unknowns
  for (Index c = 0; c < cages.cols(); ++c)
    for (Index j = 0; j < cages.rows(); ++j)
      reach = std::max(reach, std::abs(j < d.cage_vertices ? cages(j, c) - d.origin(c % 3) : cages(j, c)));
  return std::ldexp(d.abs_row_sum_max * reach, -24) > d.tolerance;
}

Eigen::MatrixXd decode_frames(const FrameDecoder& d, MatrixCRef cages) {
  return decode_frames(d, cages, decodes_in_float64(d, cages));
}

Eigen::MatrixXd decode_frames(const FrameDecoder& d, MatrixCRef cages, bool float64) {
  check_cages(d, cages, "decode_frames");
  const Index n = d.points(), k = cages.cols();
  Eigen::MatrixXd P(n, k);
  const Index blocks = (n + kBatchBlockRows - 1) / kBatchBlockRows;
  // One product per frame and block of rows (see frame_product): Eigen's
  // GEMM rounds a column differently with the number of columns beside it
  // (its kernels and blocking depend on it), so one product over all frames
  // would make the bytes of a frame depend on how many were decoded with it.
  // In float64 (rare: cages flying far), Eigen's product of each frame alone.
  if (float64) {
    internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
      const Index r0 = b * kBatchBlockRows, rows = std::min(kBatchBlockRows, n - r0);
      for (Index c = 0; c < k; c += 3)
        P.block(r0, c, rows, 3).noalias() = d.F64.middleRows(r0, rows) * cages.middleCols(c, 3);
    });
    return P;
  }
  const Eigen::MatrixXf Cf = centred(d, cages);
  // P = F (C - o) + s o, block of rows by block of rows.
  internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
    const Index r0 = b * kBatchBlockRows, rows = std::min(kBatchBlockRows, n - r0);
    Eigen::MatrixXf Pb(rows, 3);
    const auto s = d.row_sums.segment(r0, rows);
    for (Index f = 0; f < k; f += 3) {
      frame_product(d.F, r0, rows, Cf.col(f).data(), Cf.col(f + 1).data(), Cf.col(f + 2).data(), Pb);
      for (Index c = 0; c < 3; ++c) P.col(f + c).segment(r0, rows) = Pb.col(c).cast<double>() + s * d.origin(c);
    }
  });
  return P;
}

bool green_vertex_only(CoordinateSystem system, Index unknowns, Index cage_vertices, Index cage_faces,
                       Index rows) {
  return system == CoordinateSystem::green && unknowns == cage_vertices + cage_faces && rows == cage_vertices;
}

Eigen::MatrixXd frame_unknowns(CoordinateSystem system, Index unknowns, MatrixCRef C, IndexMatrixCRef CF,
                               MatrixCRef cages) {
  if (green_vertex_only(system, unknowns, C.rows(), CF.rows(), cages.rows())) return green_unknowns(C, CF, cages);
  return cages;
}

void decode_frame(const FrameDecoder& d, MatrixCRef cage, Eigen::MatrixXf& P) {
  if (cage.cols() != 3) throw InvalidInputError("decode_frame: the cage unknowns must be m by 3");
  check_cages(d, cage, "decode_frame");
  const Eigen::MatrixXf Cf = centred(d, cage);
  const Index n = d.points();
  P.resize(n, 3);
  const Index blocks = (n + kBlockRows - 1) / kBlockRows;
  internal::parallel_for(blocks, [&](std::ptrdiff_t b) {
    const Index r0 = b * kBlockRows, rows = std::min(kBlockRows, n - r0);
    auto Pb = P.middleRows(r0, rows);
    Pb.noalias() = d.F.middleRows(r0, rows) * Cf;
    for (int c = 0; c < 3; ++c)
      Pb.col(c) += (d.row_sums.segment(r0, rows) * d.origin(c)).cast<float>();
  });
}

}  // namespace cager
