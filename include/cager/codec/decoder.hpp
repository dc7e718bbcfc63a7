#pragma once
/// \file
/// Fast decoding of a cage animation, for players and unpackers: the
/// coordinates F of the reference points are computed once (precompute), then
/// the points of any frame are one product with that frame's cage unknowns,
/// P_t = F C_t (CAGER, Thiery, Tierny and Boubekeur 2012, section 6), and
/// several frames are decoded block of rows by block of rows, each block of F
/// kept in cache while it multiplies every frame.
///
/// F is kept in float32: it halves the bytes a frame's product streams (F is
/// n by m and is read whole for every frame decoded alone), and the points it
/// yields differ from the float64 product by about 1e-7 of the cage's extent,
/// four orders of magnitude below a 12-bit quantisation step of the cages
/// (extent / 4095). The cages are taken relative to the reference cage's
/// centroid, so that error does not grow with the distance of the model from
/// the origin. The worst case, 2^-24 max_i sum_j |F_ij| max_j |C_j - o|, is
/// far larger (samba: 2e-5 of the diagonal, for a measured 1e-7), but where
/// cages fly far from the model (ill-conditioned fits, whose points come from
/// cancelling large weights times large coordinates) it can reach the error
/// itself: above 1e-4 of the reference cage's diagonal `decode_frames`
/// multiplies in float64 instead.
///
/// Results are deterministic: the rows are split into fixed blocks, each
/// computed by one thread, so the output bytes do not depend on the thread
/// count.

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/corrections.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

namespace cager {

/// The factor-once part of decoding. Build with `make_frame_decoder`.
struct FrameDecoder {
  Eigen::MatrixXf F;             ///< n by m coordinates, float32
  Eigen::MatrixXd F64;           ///< the same in float64, for cages the float32 product cannot follow
  double abs_row_sum_max = 0;    ///< max_i sum_j |F_ij|: scales the float32 round-off
  double tolerance = 0;          ///< 1e-4 of the reference cage's diagonal
  Eigen::VectorXd row_sums;      ///< n: sum of each row of F over the cage-vertex columns (float64)
  Eigen::RowVector3d origin = Eigen::RowVector3d::Zero();  ///< centroid of the reference cage
  Index cage_vertices = 0;       ///< columns [0, cage_vertices) of F weight vertex positions

  Index points() const { return F.rows(); }
  Index unknowns() const { return F.cols(); }
};

/// Computes the coordinates of P_R (#P by 3) against the reference cage
/// (C #V by 3, CF #T by 3) with `coordinates` (as `compute_coordinates`).
FrameDecoder make_frame_decoder(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF,
                                const CoordinatesOptions& coordinates = {});

/// The same with an encode's coordinate corrections S (corrections.hpp): the
/// decoder's coordinates are W + S.
FrameDecoder make_frame_decoder(MatrixCRef P_R, MatrixCRef C, IndexMatrixCRef CF,
                                const CoordinatesOptions& coordinates, const CoordinateCorrections& corrections);

/// From a given fitting matrix F (#P by m) whose first `cage_vertices` columns
/// weight the vertex positions of the cage C (#V by 3, `cage_vertices` = #V).
FrameDecoder make_frame_decoder(MatrixCRef F, MatrixCRef C);

/// Every frame: `cages` is m by 3T (frame t in columns [3t, 3t+3)); returns
/// the #P by 3T points, by blocks of rows of F (each read once for all the
/// frames), in float32 unless its worst-case round-off exceeds `tolerance`.
/// Each frame's product is computed alone (every entry summed over the
/// unknowns in order), so a frame's bytes do not depend on the frames decoded
/// with it: a GEMM over several frames would round a column differently with
/// the number of columns beside it.
Eigen::MatrixXd decode_frames(const FrameDecoder& decoder, MatrixCRef cages);

/// Whether `decode_frames(decoder, cages)` multiplies in float64: the
/// worst-case float32 round-off over all the frames of `cages` exceeds the
/// decoder's tolerance.
bool decodes_in_float64(const FrameDecoder& decoder, MatrixCRef cages);

/// `decode_frames` in the precision given, for a sequence decoded a chunk of
/// frames at a time: with `float64` = decodes_in_float64 of all its frames,
/// the chunks put together are the bytes of one decode_frames over all of
/// them, whatever the chunk (every frame's product is computed alone).
Eigen::MatrixXd decode_frames(const FrameDecoder& decoder, MatrixCRef cages, bool float64);

/// The one rule for cage frames given by their vertices alone: true when
/// `system` is Green, the coordinates have `unknowns` = #V + #T columns (cage
/// of `cage_vertices` #V and `cage_faces` #T) and the frames have #V rows.
/// Such frames are decoded by the standard Green deformation (frame_unknowns).
bool green_vertex_only(CoordinateSystem system, Index unknowns, Index cage_vertices, Index cage_faces,
                       Index rows);

/// The m by 3T unknowns that coordinates of `unknowns` columns multiply for
/// the cage frames `cages` of the reference cage (C #V by 3, CF #T by 3):
/// `cages` itself, or, when green_vertex_only, the standard Green
/// deformation's unknowns green_unknowns(C, CF, cages): each face vector the
/// deformed face's unit normal times its stretch factor. That is exact for
/// similarity transforms of the cage, but not the free face vectors an encode
/// fitted, so not what encode reconstructed. Every decoder (decode,
/// `cager decode`, `unpack`, `transfer`) reads frames through it.
Eigen::MatrixXd frame_unknowns(CoordinateSystem system, Index unknowns, MatrixCRef C, IndexMatrixCRef CF,
                               MatrixCRef cages);

/// One frame: `cage` is m by 3 (the unknowns of the frame); writes the #P by
/// 3 points into `P` (resized), float32 as a player uploads them.
void decode_frame(const FrameDecoder& decoder, MatrixCRef cage, Eigen::MatrixXf& P);

}  // namespace cager
