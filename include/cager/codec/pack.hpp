#pragma once
/// \file
/// Choosing how to pack an encoding into a `.cager` file, and checking the
/// file a player will read: the policy `cager encode --pack` applies.
///
/// Quantisation adds error to the fit (CAGER, Thiery, Tierny and Boubekeur
/// 2012, section 6: the cage unknowns are quantised before entropy coding).
/// `plan_pack` measures that error with the same measures as the encoding
/// (measure_sequence on the cages a decoder sees, against the input frames)
/// and, when asked to search, keeps the fewest bits, then the fewest levels,
/// whose quantisation adds under a budget to the mean L2 (1%) and to the max
/// Linf (2%): a mean alone lets a few points far from their handles, the
/// ones the worst error is about, take the quantisation's whole step.
/// `write_verified_pack` then writes the file and does what a player does
/// with it alone: reads it back from the disk, recomputes the coordinates,
/// rebuilds every frame, and refuses (removing the file) what does not give
/// back what was packed.

#include <cager/codec/cager_file.hpp>
#include <cager/coordinates/coordinates.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/measures/measures.hpp>
#include <cager/mesh.hpp>
#include <cager/pipeline.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <string>

namespace cager {

struct PackPlanOptions {
  /// Quantisation bits in [2, 24]; 0: searched, the fewest bits in [6, 24]
  /// that meet both budgets, then, between that count and one bit less, the
  /// fewest levels that still do (a step need not be a power of two: every
  /// level saved narrows the residuals zstd codes).
  int bits = 0;
  /// The budget of a search: quantised mean L2 <= (1 + max_l2_increase) x
  /// the fit's mean L2, and quantised max Linf <= (1 + max_linf_increase) x
  /// the fit's max Linf (infinity: no limit on the Linf). Both >= 0.
  double max_l2_increase = 0.01;
  double max_linf_increase = 0.02;
};

/// A `.cager` file chosen and packed in memory.
struct PackPlan {
  CagerArchive archive;
  PackOptions options;          ///< bits, levels and row steps chosen
  SequenceMeasures measures;    ///< of the quantised cages against the input frames
  std::string bytes;            ///< the file
  double pack_ms = 0;           ///< time pack_cager took
  double encode_l2_mean = 0;    ///< mean L2 of the fit, before quantisation
  double encode_linf_max = 0;   ///< max Linf of the fit, before quantisation
  PackPlanOptions budget;       ///< the options it was planned with
  bool searched = false;        ///< bits were chosen against the budget (PackPlanOptions::bits = 0)
  bool within_budget = true;    ///< quantisation adds under both budgets (mean L2, max Linf)

  /// What quantisation adds, as fractions of the fit's (0 for a fit of 0).
  double l2_mean_increase() const { return encode_l2_mean > 0 ? measures.l2_mean / encode_l2_mean - 1.0 : 0.0; }
  double linf_max_increase() const { return encode_linf_max > 0 ? measures.linf_max / encode_linf_max - 1.0 : 0.0; }
};

/// Chooses the quantisation of an encode result and packs it in memory;
/// writes nothing.
///
/// `result` is the encoding of `frames` (#P by 3T, with its fps and start
/// frame) against the reference cage `cage` with `coordinates`; `faces`
/// (#F by 3) are the mesh's triangles; the reference points are frame
/// `reference_frame` of `frames`. Two quantisations are tried, with row steps
/// (each row's step scaling with 1 / its influence on the points, the
/// column norms of result.F) and without: row steps win on well-conditioned
/// cages, but where cages fly far (a huge range) their coarsest steps can
/// exceed the budget at any bit count. The smaller file among those within
/// the budget is kept (else the smaller error).
/// Throws InvalidInputError as pack_cager does.
PackPlan plan_pack(const EncodeResult& result, IndexMatrixCRef faces, const Mesh& cage, const Sequence& frames,
                   const CoordinatesOptions& coordinates, Index reference_frame,
                   const PackPlanOptions& options = {});

/// The warning for a plan whose bit search missed the budget ("" if none).
std::string pack_budget_warning(const PackPlan& plan);

/// What write_verified_pack measured of the file read back.
struct PackVerification {
  double unpack_ms = 0;              ///< reading and parsing the file
  double decode_coordinates_ms = 0;  ///< the coordinates of the reference points
  double decode_frames_ms = 0;       ///< every frame (the sum over the chunks)
  double verify_ms = 0;              ///< all of the read-back check
  double l2_mean_decoded = 0;        ///< of the decoded frames against `frames`, / diagonal
  double linf_max_decoded = 0;
};

/// Writes the plan's file to `path` (atomically), then reads it back from the
/// disk and checks that it gives back what was packed (reference points and
/// cage to the bit, triangles, parameters, the quantised cages) and that the
/// frames it decodes to are within the measured error (plus the decoder's
/// float32 tolerance, see decoder.hpp) of `frames`; otherwise removes the
/// file and throws Error naming it and what differs. IoError if it cannot be
/// written.
PackVerification write_verified_pack(const std::string& path, const PackPlan& plan, const Sequence& frames);

/// The same, reading the original frames from `frames` and decoding the
/// file's `chunk` frames at a time (0: all at once), so that the check holds
/// O(points x chunk) of them: the measures are those of the Sequence
/// overload, to the bit, whatever the chunk (`decode_ms` sums the chunks).
/// InvalidInputError when `frames` has not the pack's points and frames.
PackVerification write_verified_pack(const std::string& path, const PackPlan& plan, FrameSource& frames,
                                     Index chunk = kDefaultChunkFrames);

}  // namespace cager
