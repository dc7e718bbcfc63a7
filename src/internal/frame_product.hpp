#pragma once
// Products of a fixed matrix with frames (3 columns each) whose every
// coefficient is computed the same way however the frames are grouped.
//
// Eigen's GEMM picks its depth blocking and micro-kernels from all three
// dimensions, the number of columns included, and switches to a
// coefficient-based product for small sizes: a frame multiplied alone, in a
// chunk of 7 or with the whole sequence can differ in its last bits. Here each
// output coefficient out(i, c) of frame t is one chain of multiply-adds over
// the depth j = 0, 1, ..., k - 1 in order, whatever the frames, row panels and
// depth panels around it: a streaming encode gives the bytes of a whole one.
// The panels only keep a block of A in cache while it meets every frame of a
// chunk; the threads take row panels (independent outputs).

#include "internal/parallel.hpp"

#include <Eigen/Core>

#include <algorithm>

// `omp simd` asks for vectorised row loops; clang warns when it cannot
// (at -O1, as the sanitizer build compiles), which changes no result.
#if defined(__clang__)
#pragma clang diagnostic push
#pragma clang diagnostic ignored "-Wpass-failed"
#endif

namespace cager::internal {

/// out[., c] (+)= A[0:rows, 0:depth] x[., c] for the 3 columns c of one
/// frame: A column-major with leading dimension lda, x depth by 3 with
/// leading dimension ldx, out rows by 3 with leading dimension ldo.
inline void frame_kernel(const double* A, Eigen::Index lda, Eigen::Index rows, Eigen::Index depth,
                         const double* x, Eigen::Index ldx, double* out, Eigen::Index ldo,
                         bool accumulate) {
  double* __restrict o0 = out;
  double* __restrict o1 = out + ldo;
  double* __restrict o2 = out + 2 * ldo;
  if (!accumulate)
    for (Eigen::Index i = 0; i < rows; ++i) o0[i] = o1[i] = o2[i] = 0.0;
  const double* x0 = x;
  const double* x1 = x + ldx;
  const double* x2 = x + 2 * ldx;
  Eigen::Index j = 0;
  for (; j + 4 <= depth; j += 4) {
    const double* __restrict a0 = A + j * lda;
    const double* __restrict a1 = a0 + lda;
    const double* __restrict a2 = a1 + lda;
    const double* __restrict a3 = a2 + lda;
    const double b00 = x0[j], b01 = x1[j], b02 = x2[j];
    const double b10 = x0[j + 1], b11 = x1[j + 1], b12 = x2[j + 1];
    const double b20 = x0[j + 2], b21 = x1[j + 2], b22 = x2[j + 2];
    const double b30 = x0[j + 3], b31 = x1[j + 3], b32 = x2[j + 3];
#pragma omp simd
    for (Eigen::Index i = 0; i < rows; ++i) {
      double s0 = o0[i], s1 = o1[i], s2 = o2[i];
      s0 += a0[i] * b00;
      s1 += a0[i] * b01;
      s2 += a0[i] * b02;
      s0 += a1[i] * b10;
      s1 += a1[i] * b11;
      s2 += a1[i] * b12;
      s0 += a2[i] * b20;
      s1 += a2[i] * b21;
      s2 += a2[i] * b22;
      s0 += a3[i] * b30;
      s1 += a3[i] * b31;
      s2 += a3[i] * b32;
      o0[i] = s0;
      o1[i] = s1;
      o2[i] = s2;
    }
  }
  for (; j < depth; ++j) {
    const double* __restrict a0 = A + j * lda;
    const double b0 = x0[j], b1 = x1[j], b2 = x2[j];
#pragma omp simd
    for (Eigen::Index i = 0; i < rows; ++i) {
      double s0 = o0[i], s1 = o1[i], s2 = o2[i];
      s0 += a0[i] * b0;
      s1 += a0[i] * b1;
      s2 += a0[i] * b2;
      o0[i] = s0;
      o1[i] = s1;
      o2[i] = s2;
    }
  }
}

/// out = A X frame by frame (A r by k, X k by 3T, out r by 3T, not aliasing
/// A or X): row panels of A in parallel, and in each a depth panel of A meets
/// every frame before the next is read.
inline void frame_products(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& X, Eigen::MatrixXd& out) {
  const Eigen::Index r = A.rows(), k = A.cols(), T = X.cols() / 3;
  out.resize(r, X.cols());
  if (r == 0 || T == 0) return;
  if (k == 0) {
    out.setZero();
    return;
  }
  // About 128 KiB of A per (row panel, depth panel) block.
  const Eigen::Index panel_rows = std::min<Eigen::Index>(r, 128);
  const Eigen::Index panel_depth = std::max<Eigen::Index>(16, 16384 / panel_rows);
  const Eigen::Index panels = (r + panel_rows - 1) / panel_rows;
  const double* a = A.data();
  const double* x = X.data();
  double* o = out.data();
  const Eigen::Index lda = A.outerStride(), ldx = X.outerStride(), ldo = out.outerStride();
  parallel_for(panels, [&](std::ptrdiff_t p) {
    const Eigen::Index r0 = p * panel_rows, rows = std::min(panel_rows, r - r0);
    for (Eigen::Index j0 = 0; j0 < k; j0 += panel_depth) {
      const Eigen::Index depth = std::min(panel_depth, k - j0);
      for (Eigen::Index t = 0; t < T; ++t)
        frame_kernel(a + r0 + j0 * lda, lda, rows, depth, x + 3 * t * ldx + j0, ldx,
                     o + 3 * t * ldo + r0, ldo, j0 > 0);
    }
  });
}

/// A X frame by frame, as a new matrix.
inline Eigen::MatrixXd frame_products(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::MatrixXd>& X) {
  Eigen::MatrixXd out;
  frame_products(A, X, out);
  return out;
}

}  // namespace cager::internal

#if defined(__clang__)
#pragma clang diagnostic pop
#endif
