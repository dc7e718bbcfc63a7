#pragma once
/// \file
/// The `.cager` container: everything needed to rebuild an animated mesh from
/// its cage-based encoding (CAGER, Thiery, Tierny and Boubekeur 2012, section
/// 6 "animation lossy compression"): the reference mesh, the reference cage,
/// the coordinate system and its parameters (the decoder recomputes the
/// weights, they are never stored) and the cage unknowns of every frame,
/// quantised, predicted in time and space and entropy coded with zstd.
///
/// The byte layout is specified in docs/file_format.md. In short: a 32-byte
/// header (magic, version, section count, file size, CRC32), a table of
/// sections (tag, CRC32, offset, size), then the sections, which tile the rest
/// of the file. The reference mesh and cage round-trip bit-exactly; the cages
/// of the frames round-trip to within half a quantisation step per coordinate.
///
/// Decoders reject every malformed input with a FormatError naming the file:
/// every checksum, version, count and size is checked before anything is
/// allocated, so a truncated or corrupted file never crashes.

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/corrections.hpp>
#include <cager/types.hpp>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cager {

/// The content of a `.cager` file.
struct CagerArchive {
  /// n by 3 reference points P_R (the mesh at the reference frame); stored bit-exactly:
  /// in 4 bytes a value when every value is a float32, or the double read back
  /// from a float32 printed with 6 to 9 significant digits (an OBJ of float32
  /// data); in 8 bytes otherwise.
  Eigen::MatrixXd reference_points;
  /// #F by 3 triangles of the mesh (0 by 3 for a point cloud); stored exactly, in order.
  Eigen::MatrixXi reference_faces;
  /// #V by 3 reference cage C_R; stored bit-exactly.
  Eigen::MatrixXd cage_vertices;
  /// #T by 3 cage triangles; stored exactly.
  Eigen::MatrixXi cage_faces;
  /// The coordinates the decoder recomputes W with (against C_R, for P_R):
  /// the file stores the system and, for harmonic coordinates, the grid
  /// resolution; the other options (MVC's epsilon, block sizes, progress)
  /// are the decoder's own.
  CoordinatesOptions coordinates = {};
  /// Frame of the sequence the reference points were taken from.
  Index reference_frame = 0;
  /// m by 3T cage unknowns of every frame (frame t in columns [3t, 3t+3)).
  /// m = #V, or for Green coordinates #V + #T (face vectors after the vertices)
  /// or #V (the decoder then recomputes the face normals).
  Eigen::MatrixXd cages;
  /// Sparse changes of the decoder's coordinates (corrections.hpp): the
  /// points are (W + S) C_t. Stored exactly (float32 values), in section
  /// CORR; a file with corrections is version 2.0, so that a reader of 1.x
  /// refuses it rather than decode without them.
  CoordinateCorrections corrections = {};
  double fps = 24.0;         ///< frames per second of the sequence
  double start_frame = 0.0;  ///< first frame number
};

struct PackOptions {
  /// Quantisation bits of the cage unknowns, in [2, 24]. One cubic step per
  /// block of rows (cage vertices; Green face vectors) covers the block's
  /// largest axis range over the whole sequence in 2^bits - 1 steps. With the
  /// default 12 a cage spanning the bounding box moves each coordinate by at
  /// most diag / 8190, far below the fitting error of a cage encoding
  /// (quantisation noise adds in quadrature to it); measure the increase of
  /// the mean L2 with quantised_cages() to choose fewer bits.
  int bits = 12;
  /// Quantisation intervals per block (the step is the block's range over
  /// `levels`), in [1, 2^bits - 1]; 0: 2^bits - 1. Steps between those of two
  /// bit counts: the error budget is met with fewer levels than the next
  /// power of two, and every level saved narrows the residuals zstd codes.
  std::int64_t levels = 0;
  /// Optional, m values: how much each row of the cages moves the points (the
  /// column norms of the fitting matrix F). Rows of less influence then get
  /// coarser steps, by powers of two (step ~ 1 / influence, which minimises
  /// the bits for a given mean squared error of the decoded points); each row
  /// still round-trips within half its own step. Empty: one step per block.
  Eigen::VectorXd influence = Eigen::VectorXd();
  /// zstd level, in [1, 22].
  int zstd_level = 19;
};

struct UnpackOptions {
  /// Check the CRC32 of the header, the section table and every section.
  /// Turned off only by the fuzz target, to reach the section parsers.
  bool verify_checksums = true;
  /// Upper bound on the bytes the decoder allocates for decoded data, and on
  /// those a player needs to decode every frame (the #P by m coordinates in
  /// float32 and float64, the #P by 3T points); a larger claim is a
  /// FormatError rather than an allocation.
  std::size_t max_decoded_bytes = std::size_t{1} << 34;
  /// Upper bound on the grid nodes of harmonic coordinates (the grid the
  /// resolution of the file gives the reference cage; see
  /// harmonic_grid_size). The default, 2^21, is about 7 times the grid of a
  /// cube-shaped cage at the default resolution 64 (68^3 nodes); solving
  /// such a grid takes minutes and gigabytes, and the cost grows faster than
  /// the node count. A larger claim is a FormatError.
  std::uint64_t max_hc_grid_nodes = std::uint64_t{1} << 21;
};

/// Serialises an archive (the bytes of a `.cager` file).
/// Throws InvalidInputError on inconsistent shapes, face indices out of range,
/// non-finite values or out-of-range options, and on harmonic coordinates
/// whose grid a decoder with the default UnpackOptions would refuse.
std::string pack_cager(const CagerArchive& archive, const PackOptions& options = {});

/// Parses the bytes of a `.cager` file. `name` (usually the path) prefixes
/// every error. Throws FormatError on any malformed, truncated or corrupted input.
CagerArchive unpack_cager(std::string_view bytes, const std::string& name,
                          const UnpackOptions& options = {});

/// pack_cager, written atomically to `path` (IoError on failure).
void write_cager_file(const std::string& path, const CagerArchive& archive,
                      const PackOptions& options = {});

/// Reads and unpacks `path` (IoError if unreadable, FormatError if malformed).
CagerArchive read_cager_file(const std::string& path, const UnpackOptions& options = {});

/// One section of the file.
struct CagerSectionInfo {
  std::string tag;           ///< four characters, e.g. "PNTS"
  std::uint64_t offset = 0;  ///< from the start of the file
  std::uint64_t size = 0;    ///< bytes
  std::uint32_t crc32 = 0;
};

/// What `cager info` prints: the layout and the decoded counts.
struct CagerInfo {
  int version_major = 0;
  int version_minor = 0;
  std::uint64_t file_size = 0;
  std::vector<CagerSectionInfo> sections;
  Index points = 0;
  Index faces = 0;
  Index cage_vertices = 0;
  Index cage_faces = 0;
  Index unknowns = 0;  ///< m, rows of the cages
  Index frames = 0;
  CoordinateSystem coordinates = CoordinateSystem::mvc;
  int hc_resolution = 0;
  Index reference_frame = 0;
  double fps = 0.0;
  double start_frame = 0.0;
  int point_precision_bytes = 0;  ///< 4 (float32) or 8 (float64) per stored coordinate
  /// float32 points read back from text: the significant digits they were printed with (0: none).
  int point_decimal_digits = 0;
  /// How the reference points are coded: "meshopt" (meshoptimizer's vertex
  /// codec over float32/float64) or "decimal ranks" (float32 printed with
  /// `point_decimal_digits` digits, predicted from earlier mesh neighbours).
  std::string point_codec;
  /// How the mesh triangles are coded: "meshopt" (meshoptimizer's index
  /// codec) or "corner deltas", whichever was smaller.
  std::string face_codec;
  int bits = 0;
  /// Quantisation step of the cage vertices (and of the Green face vectors, 0 if none).
  double vertex_step = 0.0;
  double face_vector_step = 0.0;
  std::string predictor;  ///< name of the temporal/spatial predictor the encoder chose
  /// Bytes of the same frames as float32 x, y, z (a PC2 file without its header).
  std::uint64_t raw_frame_bytes = 0;
  /// Section CORR: the points whose coordinates are corrected and the
  /// corrections' nonzeros (0 and 0 without it).
  Index corrected_points = 0;
  Index correction_nonzeros = 0;
};

/// Decodes and validates the whole file (same errors as unpack_cager) and
/// describes it.
CagerInfo describe_cager(std::string_view bytes, const std::string& name,
                         const UnpackOptions& options = {});

/// The cages exactly as a decoder will see them after packing with `bits`
/// and `levels` (as in PackOptions; `cages` m by 3T; rows from `cage_vertex_count` on form the second
/// quantisation block, as Green face vectors do). Lets a caller measure what
/// quantisation adds to the reconstruction error before choosing `bits`.
Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, int bits,
                                std::int64_t levels = 0);
/// The same with every quantisation option of `options` (bits, levels, influence).
Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, const PackOptions& options);

}  // namespace cager
