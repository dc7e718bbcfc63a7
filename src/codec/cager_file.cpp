#include <cager/codec/cager_file.hpp>

#include <cager/coordinates/harmonic.hpp>
#include <cager/errors.hpp>

#include "codec/bytes.hpp"
#include "codec/face_codec.hpp"
#include "codec/frame_codec.hpp"
#include "codec/point_codec.hpp"
#include "internal/atomic_file.hpp"

#include <algorithm>
#include <bit>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

// The container alone: header, section table and the small sections (META,
// COOR); the blocks inside PNTS, FACE, CAGE and FRAM belong to the point,
// face and frame codecs (codec/*_codec.hpp).

namespace cager {
namespace {

using internal::ByteReader;
using internal::ByteWriter;
using internal::DecodeBudget;

// ---------------------------------------------------------------------------
// Constants of the format (docs/file_format.md).

constexpr std::array<char, 8> kMagic = {'\x89', 'C', 'A', 'G', 'E', 'R', '\r', '\n'};
constexpr std::uint16_t kVersionMajor = 1;
constexpr std::uint16_t kVersionMinor = 1;  // 1.1: FRAM row steps, PNTS decimal ranks
// 2.0: CORR, the coordinate corrections. It changes the decoded points, so a
// file that has it is 2.0 and a 1.x reader (which skips unknown sections)
// refuses it; a file without it stays 1.1.
constexpr std::uint16_t kVersionMajorCorrections = 2;
constexpr std::uint16_t kVersionMinorCorrections = 0;
constexpr std::size_t kHeaderSize = 32;
constexpr std::size_t kTableEntrySize = 24;
constexpr std::uint32_t kMaxSections = 64;

using Tag = std::array<char, 4>;
constexpr Tag kMeta = {'M', 'E', 'T', 'A'};
constexpr Tag kCoor = {'C', 'O', 'O', 'R'};
constexpr Tag kPoints = {'P', 'N', 'T', 'S'};
constexpr Tag kFaces = {'F', 'A', 'C', 'E'};
constexpr Tag kCage = {'C', 'A', 'G', 'E'};
constexpr Tag kFrames = {'F', 'R', 'A', 'M'};
constexpr Tag kCorrections = {'C', 'O', 'R', 'R'};

std::string tag_string(const Tag& tag) { return std::string(tag.data(), tag.size()); }

/// The COOR codes of the coordinate systems: the one table both directions read.
constexpr std::array<std::pair<CoordinateSystem, std::uint32_t>, 3> kSystemCodes = {{
    {CoordinateSystem::mvc, 0},
    {CoordinateSystem::green, 1},
    {CoordinateSystem::harmonic, 2},
}};

std::uint32_t system_code(CoordinateSystem s) {
  for (const auto& [system, code] : kSystemCodes)
    if (system == s) return code;
  return 0;
}

std::optional<CoordinateSystem> system_of_code(std::uint32_t c) {
  for (const auto& [system, code] : kSystemCodes)
    if (code == c) return system;
  return std::nullopt;
}

/// Nodes of the grid harmonic coordinates solve at `resolution` for the cage `C`.
std::uint64_t harmonic_nodes(const Eigen::MatrixXd& C, int resolution, Eigen::Vector3i& grid) {
  grid = harmonic_grid_size(C, resolution);
  return std::uint64_t(grid(0)) * std::uint64_t(grid(1)) * std::uint64_t(grid(2));
}

void check_faces(const Eigen::MatrixXi& F, Index vertex_count, const std::string& what) {
  if (F.cols() != 3 && F.size() != 0) throw InvalidInputError(what + ": faces must be #F by 3");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= vertex_count))
    throw InvalidInputError(what + ": face index out of range [0, " + std::to_string(vertex_count) + ")");
  if (F.rows() > std::numeric_limits<std::uint32_t>::max())
    throw InvalidInputError(what + ": too many faces");
}

void check_points(const Eigen::MatrixXd& V, const std::string& what) {
  if (V.cols() != 3) throw InvalidInputError(what + ": must be n by 3");
  if (!V.allFinite()) throw InvalidInputError(what + ": non-finite coordinate");
  if (V.rows() > std::numeric_limits<std::uint32_t>::max() / 24)
    throw InvalidInputError(what + ": too many points");
}

Index frame_rows(const CagerArchive& a) { return a.cages.rows(); }

void check_archive(const CagerArchive& a, const PackOptions& options) {
  check_points(a.reference_points, "reference points");
  if (a.reference_points.rows() == 0) throw InvalidInputError("reference points: empty");
  check_faces(a.reference_faces, a.reference_points.rows(), "reference mesh");
  check_points(a.cage_vertices, "cage");
  if (a.cage_vertices.rows() < 4 || a.cage_faces.rows() < 4)
    throw InvalidInputError("cage: needs at least 4 vertices and 4 faces");
  check_faces(a.cage_faces, a.cage_vertices.rows(), "cage");
  const Index nv = a.cage_vertices.rows(), nt = a.cage_faces.rows();
  const Index m = frame_rows(a);
  const bool green = a.coordinates.system == CoordinateSystem::green;
  if (!(m == nv || (green && m == nv + nt)))
    throw InvalidInputError("cages: " + std::to_string(m) + " rows, expected " + std::to_string(nv) +
                            (green ? " or " + std::to_string(nv + nt) : std::string()));
  if (a.cages.cols() == 0 || a.cages.cols() % 3 != 0)
    throw InvalidInputError("cages: must be m by 3T with T >= 1");
  if (!a.cages.allFinite()) throw InvalidInputError("cages: non-finite value");
  const Index T = a.cages.cols() / 3;
  if (static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(T) > (std::uint64_t{1} << 31))
    throw InvalidInputError("cages: too many values");
  if (a.reference_frame < 0 || a.reference_frame >= T)
    throw InvalidInputError("reference frame " + std::to_string(a.reference_frame) + " outside [0, " +
                            std::to_string(T) + ")");
  if (!std::isfinite(a.fps) || a.fps <= 0) throw InvalidInputError("fps must be positive and finite");
  if (!std::isfinite(a.start_frame)) throw InvalidInputError("start frame must be finite");
  if (a.coordinates.harmonic.resolution < 1) throw InvalidInputError("hc_resolution must be >= 1");
  if (a.coordinates.system == CoordinateSystem::harmonic) {
    Eigen::Vector3i grid;
    const std::uint64_t nodes = harmonic_nodes(a.cage_vertices, a.coordinates.harmonic.resolution, grid);
    if (nodes > UnpackOptions{}.max_hc_grid_nodes)
      throw InvalidInputError("harmonic coordinates at resolution " + std::to_string(a.coordinates.harmonic.resolution) +
                              " need a grid of " + std::to_string(nodes) + " nodes for this cage, more than a "
                              "decoder allows (" + std::to_string(UnpackOptions{}.max_hc_grid_nodes) + ")");
  }
  if (options.bits < 2 || options.bits > 24) throw InvalidInputError("bits must be in [2, 24]");
  if (options.levels < 0 || options.levels > internal::max_level(options.bits))
    throw InvalidInputError("levels must be in [1, 2^bits - 1], or 0 for 2^bits - 1");
  if (options.influence.size() != 0 &&
      (options.influence.size() != m || !options.influence.allFinite() || options.influence.minCoeff() < 0))
    throw InvalidInputError("influence: one finite, non-negative value per row of the cages expected");
  if (options.zstd_level < 1 || options.zstd_level > 22)
    throw InvalidInputError("zstd level must be in [1, 22]");
  check_corrections(a.corrections, a.reference_points.rows(), m, "corrections");
}

// ---------------------------------------------------------------------------
// Parsing, one function per part of the file.

struct TableEntry {
  Tag tag{};
  std::uint32_t crc = 0;
  std::uint64_t offset = 0, size = 0;
};

/// The sections of a file whose header and table were checked.
class Sections {
 public:
  Sections(std::string_view bytes, const std::string& name, std::vector<TableEntry> entries)
      : bytes_(bytes), name_(name), entries_(std::move(entries)) {}
  /// The payload of the one section tagged `tag` (FormatError if missing or repeated).
  std::string_view find(const Tag& tag) const {
    std::optional<std::string_view> found;
    for (const TableEntry& e : entries_)
      if (e.tag == tag) {
        if (found) throw FormatError(name_, "section " + tag_string(tag) + " appears twice");
        found = bytes_.substr(e.offset, e.size);
      }
    if (!found) throw FormatError(name_, "missing section " + tag_string(tag));
    return *found;
  }
  /// The same for an optional section: nullopt when absent.
  std::optional<std::string_view> find_optional(const Tag& tag) const {
    for (const TableEntry& e : entries_)
      if (e.tag == tag) return find(tag);
    return std::nullopt;
  }

 private:
  std::string_view bytes_;
  const std::string& name_;
  std::vector<TableEntry> entries_;
};

/// The header and the section table: magic, version, size, checksums, and
/// sections that tile the file in order. Fills the layout fields of `info`.
Sections parse_layout(std::string_view bytes, const std::string& name, const UnpackOptions& options,
                      CagerInfo& info) {
  ByteReader header(bytes, name, "header");
  if (bytes.size() < kMagic.size() || std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) != 0)
    header.fail("not a .cager file (bad magic)");
  header.bytes(kMagic.size());
  info.version_major = header.u16();
  info.version_minor = header.u16();
  if (info.version_major != kVersionMajor && info.version_major != kVersionMajorCorrections)
    header.fail("unsupported version " + std::to_string(info.version_major) + "." +
                std::to_string(info.version_minor) + " (this decoder reads " + std::to_string(kVersionMajor) +
                ".x and " + std::to_string(kVersionMajorCorrections) + ".x)");
  const std::uint32_t count = header.u32();
  info.file_size = header.u64();
  const std::uint32_t reserved = header.u32();
  const std::uint32_t header_crc = header.u32();
  if (info.file_size != bytes.size())
    header.fail("file is " + std::to_string(bytes.size()) + " bytes, header says " +
                std::to_string(info.file_size) + " (truncated or extended)");
  if (reserved != 0) header.fail("reserved field is not zero");
  if (count == 0 || count > kMaxSections) header.fail("bad section count " + std::to_string(count));
  ByteReader table(bytes.substr(kHeaderSize), name, "section table");
  const std::string_view table_bytes = table.bytes(count * kTableEntrySize);
  if (options.verify_checksums &&
      internal::crc32_update(internal::crc32(bytes.substr(0, kHeaderSize - 4)), table_bytes) != header_crc)
    header.fail("header checksum mismatch (corrupted file)");

  std::vector<TableEntry> entries(count);
  std::uint64_t expected_offset = kHeaderSize + count * kTableEntrySize;
  ByteReader rows(table_bytes, name, "section table");
  for (TableEntry& e : entries) {
    const std::string_view tag = rows.bytes(4);
    std::copy(tag.begin(), tag.end(), e.tag.begin());
    e.crc = rows.u32();
    e.offset = rows.u64();
    e.size = rows.u64();
    const std::string label = "section " + tag_string(e.tag);
    if (e.offset != expected_offset) rows.fail(label + " at offset " + std::to_string(e.offset) +
                                               ", expected " + std::to_string(expected_offset));
    if (e.size > bytes.size() - std::min<std::uint64_t>(e.offset, bytes.size()))
      rows.fail(label + " runs past the end of the file");
    expected_offset = e.offset + e.size;
    if (options.verify_checksums && internal::crc32(bytes.substr(e.offset, e.size)) != e.crc)
      rows.fail(label + " checksum mismatch (corrupted file)");
    info.sections.push_back({tag_string(e.tag), e.offset, e.size, e.crc});
  }
  if (expected_offset != bytes.size()) rows.fail("sections do not cover the file");
  return Sections(bytes, name, std::move(entries));
}

/// META: the frame count (returned), fps and start frame.
std::uint32_t parse_meta(std::string_view section, const std::string& name, CagerArchive& a) {
  ByteReader meta(section, name, "section META");
  const std::uint32_t frames = meta.u32();
  if (meta.u32() != 0) meta.fail("reserved field is not zero");
  a.fps = meta.f64();
  a.start_frame = meta.f64();
  meta.expect_end();
  if (frames == 0) meta.fail("no frames");
  if (!std::isfinite(a.fps) || a.fps <= 0) meta.fail("fps must be positive and finite");
  if (!std::isfinite(a.start_frame)) meta.fail("start frame must be finite");
  return frames;
}

/// COOR: the coordinate system, its resolution and the reference frame.
void parse_coor(std::string_view section, const std::string& name, std::uint32_t frames, CagerArchive& a) {
  ByteReader coor(section, name, "section COOR");
  const std::uint32_t system = coor.u32();
  a.coordinates.harmonic.resolution = coor.i32();
  const std::uint32_t reference = coor.u32();
  coor.expect_end();
  const std::optional<CoordinateSystem> known = system_of_code(system);
  if (!known) coor.fail("unknown coordinate system " + std::to_string(system));
  a.coordinates.system = *known;
  if (a.coordinates.harmonic.resolution < 1) coor.fail("hc resolution must be >= 1");
  if (a.coordinates.system == CoordinateSystem::harmonic && (a.coordinates.harmonic.resolution < 4 || a.coordinates.harmonic.resolution > 4096))
    coor.fail("harmonic coordinates at resolution " + std::to_string(a.coordinates.harmonic.resolution) + ", outside [4, 4096]");
  if (reference >= frames) coor.fail("reference frame " + std::to_string(reference) + " outside [0, " +
                                     std::to_string(frames) + ")");
  a.reference_frame = reference;
}

/// PNTS and FACE, the faces first: the decimal point codec predicts from mesh neighbours.
internal::DecodedPoints parse_mesh(const Sections& s, const std::string& name, DecodeBudget& budget,
                                   CagerArchive& a, CagerInfo& info) {
  const std::string_view pnts = s.find(kPoints);
  const std::uint32_t point_count = ByteReader(pnts, name, "section PNTS").u32();
  a.reference_faces = internal::decode_face_block(s.find(kFaces), point_count, name, "section FACE", budget);
  internal::DecodedPoints points = internal::decode_point_block(pnts, name, "section PNTS", budget,
                                                                &a.reference_faces);
  if (points.V.rows() == 0) throw FormatError(name, "section PNTS: no points");
  a.reference_points = std::move(points.V);
  info.point_codec = points.codec == internal::kPointsDecimal ? "decimal ranks" : "meshopt";
  info.face_codec = internal::face_codec_name(s.find(kFaces));
  return points;
}

/// CAGE: the reference cage's vertices (a length-prefixed points block) and triangles.
void parse_cage(std::string_view section, const std::string& name, DecodeBudget& budget, CagerArchive& a) {
  ByteReader cage(section, name, "section CAGE");
  a.cage_vertices = internal::decode_point_block(cage.block(), name, "section CAGE (vertices)", budget).V;
  a.cage_faces = internal::decode_face_block(cage.rest(), a.cage_vertices.rows(), name, "section CAGE (faces)",
                                             budget);
  if (a.cage_vertices.rows() < 4 || a.cage_faces.rows() < 4)
    cage.fail("a cage needs at least 4 vertices and 4 faces");
  if (a.coordinates.system != CoordinateSystem::harmonic) return;
  // The grid the decoder will solve, from the cage's box: bounded before
  // anything is computed on it.
  const Eigen::MatrixXd& C = a.cage_vertices;
  if (!((C.colwise().maxCoeff() - C.colwise().minCoeff()).maxCoeff() > 0)) cage.fail("the cage has no extent");
}

/// The harmonic grid of the file against the decoder's bound (reported as a COOR error).
void check_harmonic_grid(const CagerArchive& a, const std::string& name, const UnpackOptions& options) {
  if (a.coordinates.system != CoordinateSystem::harmonic) return;
  Eigen::Vector3i grid;
  const std::uint64_t nodes = harmonic_nodes(a.cage_vertices, a.coordinates.harmonic.resolution, grid);
  if (nodes > options.max_hc_grid_nodes)
    throw FormatError(name, "section COOR: harmonic coordinates at resolution " + std::to_string(a.coordinates.harmonic.resolution) +
                                " need a grid of " + std::to_string(grid(0)) + " x " + std::to_string(grid(1)) +
                                " x " + std::to_string(grid(2)) + " = " + std::to_string(nodes) +
                                " nodes for this cage, more than the decoder allows (" +
                                std::to_string(options.max_hc_grid_nodes) + ")");
}

/// FRAM, after what a player allocates to decode the frames is bounded: the
/// points of every frame (#P by 3T doubles) and the coordinates (#P by m,
/// float32 and float64).
internal::DecodedFrames parse_frames(std::string_view fram, const std::string& name, std::uint32_t frames,
                                     DecodeBudget& budget, CagerArchive& a) {
  const Index nv = a.cage_vertices.rows();
  const Index max_rows = a.coordinates.system == CoordinateSystem::green ? nv + a.cage_faces.rows() : nv;
  const std::uint64_t fram_rows = std::min<std::uint64_t>(ByteReader(fram, name, "section FRAM").u32(),
                                                          static_cast<std::uint64_t>(max_rows));
  const std::uint64_t n = a.reference_points.rows();
  budget.take({n, 3, frames}, sizeof(double), "decoding the frames (points x 3 x frames)");
  budget.take({n, fram_rows}, sizeof(double) + sizeof(float), "decoding the frames (points x unknowns)");
  internal::DecodedFrames decoded = internal::decode_frame_section(fram, nv, max_rows, frames, a.cage_faces,
                                                                   name, budget);
  a.cages = std::move(decoded.cages);
  return decoded;
}

/// The counts and parameters `cager info` prints, from the decoded archive.
void describe(const CagerArchive& a, const internal::DecodedPoints& points,
              const internal::DecodedFrames& frames, CagerInfo& info) {
  const Index nv = a.cage_vertices.rows();
  info.points = a.reference_points.rows();
  info.faces = a.reference_faces.rows();
  info.cage_vertices = nv;
  info.cage_faces = a.cage_faces.rows();
  info.unknowns = a.cages.rows();
  info.frames = a.cages.cols() / 3;
  info.coordinates = a.coordinates.system;
  info.hc_resolution = a.coordinates.harmonic.resolution;
  info.reference_frame = a.reference_frame;
  info.fps = a.fps;
  info.start_frame = a.start_frame;
  info.point_precision_bytes = points.precision;
  info.point_decimal_digits = points.digits;
  info.bits = frames.bits;
  info.vertex_step = frames.blocks[0].step;
  info.face_vector_step = a.cages.rows() > nv ? frames.blocks[1].step : 0.0;
  info.predictor = internal::predictor_name(frames.predictor);
  info.raw_frame_bytes = static_cast<std::uint64_t>(info.points) * static_cast<std::uint64_t>(info.frames) * 12;
  info.corrected_points = a.corrections.size();
  info.correction_nonzeros = a.corrections.nonzeros();
}

/// CORR: the coordinate corrections. u32 K (points), u32 nnz, then one zstd
/// frame of four arrays of u32, each stored as its four byte planes (byte b of
/// value i at b * count + i): K point gaps (point - previous point - 1, the
/// first from -1), K nonzero counts, nnz column codes (a point's first column,
/// then each column minus the one before minus one) and nnz values, zigzag
/// codes of the integers q of value = q 2^-16 (kCorrectionStep). The planes
/// put the high bytes, mostly zero, in long runs for zstd.
std::vector<std::uint32_t> read_planes(ByteReader& in, std::size_t count) {
  const std::string_view bytes = in.bytes(4 * count);
  std::vector<std::uint32_t> v(count);
  for (std::size_t i = 0; i < count; ++i) v[i] = static_cast<std::uint32_t>(internal::from_planes(bytes, count, 4, i));
  return v;
}

void parse_corrections(std::string_view section, const std::string& name, DecodeBudget& budget,
                       CagerArchive& a) {
  ByteReader corr(section, name, "section CORR");
  const std::uint32_t K = corr.u32(), nnz = corr.u32();
  const Index n = a.reference_points.rows(), m = a.cages.rows();
  if (K > static_cast<std::uint64_t>(n) || nnz > static_cast<std::uint64_t>(K) * static_cast<std::uint64_t>(m))
    corr.fail(std::to_string(K) + " points and " + std::to_string(nnz) + " nonzeros for " + std::to_string(n) +
              " points and " + std::to_string(m) + " unknowns");
  const std::size_t bytes = budget.take(2ull * K + 2ull * nnz, 4, "section CORR");
  const std::string raw = internal::zstd_decompress(corr.rest(), bytes, true, corr);
  ByteReader in(raw, name, "section CORR (payload)");
  const std::vector<std::uint32_t> gaps = read_planes(in, K), counts = read_planes(in, K);
  const std::vector<std::uint32_t> codes = read_planes(in, nnz), bits = read_planes(in, nnz);
  CoordinateCorrections& c = a.corrections;
  c.points.resize(K);
  c.offsets.resize(static_cast<Index>(K) + 1);
  c.columns.resize(nnz);
  c.values.resize(nnz);
  std::int64_t point = -1;
  std::uint64_t total = 0;
  c.offsets(0) = 0;
  for (std::uint32_t k = 0; k < K; ++k) {
    point += static_cast<std::int64_t>(gaps[k]) + 1;
    if (point >= n) corr.fail("point " + std::to_string(point) + " out of range [0, " + std::to_string(n) + ")");
    c.points(k) = static_cast<int>(point);
    total += counts[k];
    if (total > nnz) corr.fail("the nonzero counts add up to more than " + std::to_string(nnz));
    c.offsets(k + 1) = static_cast<int>(total);
  }
  if (total != nnz) corr.fail("the nonzero counts add up to " + std::to_string(total) + ", not " + std::to_string(nnz));
  for (std::uint32_t k = 0; k < K; ++k) {
    std::int64_t column = -1;
    for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e) {
      column += static_cast<std::int64_t>(codes[static_cast<std::size_t>(e)]) + 1;
      if (column >= m) corr.fail("column " + std::to_string(column) + " out of range [0, " + std::to_string(m) + ")");
      c.columns(e) = static_cast<int>(column);
      const std::int64_t q = internal::unzigzag(bits[static_cast<std::size_t>(e)]);
      c.values(e) = static_cast<float>(static_cast<double>(q) * kCorrectionStep);
    }
  }
  try {
    check_corrections(c, n, m, "section CORR");
  } catch (const InvalidInputError& e) {
    throw FormatError(name, e.what());
  }
}

std::string encode_corrections(const CoordinateCorrections& c, int level) {
  std::vector<std::uint32_t> gaps, counts, codes, bits;
  int previous = -1;
  for (Index k = 0; k < c.size(); ++k) {
    gaps.push_back(static_cast<std::uint32_t>(c.points(k) - previous - 1));
    previous = c.points(k);
    counts.push_back(static_cast<std::uint32_t>(c.offsets(k + 1) - c.offsets(k)));
    int column = -1;
    for (Index e = c.offsets(k); e < c.offsets(k + 1); ++e) {
      codes.push_back(static_cast<std::uint32_t>(c.columns(e) - column - 1));
      column = c.columns(e);
      const auto q = static_cast<std::int64_t>(static_cast<double>(c.values(e)) / kCorrectionStep);
      bits.push_back(static_cast<std::uint32_t>(internal::zigzag(q)));
    }
  }
  ByteWriter raw;
  for (const auto* v : {&gaps, &counts, &codes, &bits}) raw.bytes(internal::planes_of(*v, 4));
  ByteWriter corr;
  corr.u32(static_cast<std::uint32_t>(c.size()));
  corr.u32(static_cast<std::uint32_t>(c.nonzeros()));
  corr.bytes(internal::zstd_compress(raw.str(), level));
  return std::move(corr.str());
}

struct Parsed {
  CagerArchive archive;
  CagerInfo info;
};

Parsed parse(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  Parsed p;
  const Sections sections = parse_layout(bytes, name, options, p.info);
  DecodeBudget budget(options.max_decoded_bytes, name);
  CagerArchive& a = p.archive;
  const std::uint32_t frames = parse_meta(sections.find(kMeta), name, a);
  parse_coor(sections.find(kCoor), name, frames, a);
  const internal::DecodedPoints points = parse_mesh(sections, name, budget, a, p.info);
  parse_cage(sections.find(kCage), name, budget, a);
  check_harmonic_grid(a, name, options);
  const internal::DecodedFrames decoded = parse_frames(sections.find(kFrames), name, frames, budget, a);
  if (const auto corr = sections.find_optional(kCorrections)) parse_corrections(*corr, name, budget, a);
  describe(a, points, decoded, p.info);
  return p;
}

}  // namespace

std::string pack_cager(const CagerArchive& a, const PackOptions& options) {
  check_archive(a, options);
  const int level = options.zstd_level;

  ByteWriter meta;
  meta.u32(static_cast<std::uint32_t>(a.cages.cols() / 3));
  meta.u32(0);
  meta.f64(a.fps);
  meta.f64(a.start_frame);

  ByteWriter coor;
  coor.u32(system_code(a.coordinates.system));
  coor.i32(a.coordinates.harmonic.resolution);
  coor.u32(static_cast<std::uint32_t>(a.reference_frame));

  ByteWriter cage;
  cage.block(internal::encode_point_block(a.cage_vertices, level));
  cage.bytes(internal::encode_face_block(a.cage_faces, level, a.cage_vertices.rows()));

  std::vector<std::pair<Tag, std::string>> sections = {
      {kMeta, std::move(meta.str())},
      {kCoor, std::move(coor.str())},
      {kPoints, internal::encode_point_block(a.reference_points, level, &a.reference_faces)},
      {kFaces, internal::encode_face_block(a.reference_faces, level, a.reference_points.rows())},
      {kCage, std::move(cage.str())},
      {kFrames, internal::encode_frame_section(a.cages, a.cage_vertices.rows(), a.cage_faces, options)},
  };
  const bool corrected = !a.corrections.empty();
  if (corrected) sections.emplace_back(kCorrections, encode_corrections(a.corrections, level));

  ByteWriter table;
  std::uint64_t offset = kHeaderSize + sections.size() * kTableEntrySize;
  for (const auto& [tag, payload] : sections) {
    table.bytes(std::string_view(tag.data(), tag.size()));
    table.u32(internal::crc32(payload));
    table.u64(offset);
    table.u64(payload.size());
    offset += payload.size();
  }
  ByteWriter file;
  file.bytes(std::string_view(kMagic.data(), kMagic.size()));
  file.u16(corrected ? kVersionMajorCorrections : kVersionMajor);
  file.u16(corrected ? kVersionMinorCorrections : kVersionMinor);
  file.u32(static_cast<std::uint32_t>(sections.size()));
  file.u64(offset);
  file.u32(0);
  file.u32(internal::crc32_update(internal::crc32(file.str()), table.str()));
  file.bytes(table.str());
  for (const auto& section : sections) file.bytes(section.second);
  return std::move(file.str());
}

CagerArchive unpack_cager(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  return parse(bytes, name, options).archive;
}

void write_cager_file(const std::string& path, const CagerArchive& archive, const PackOptions& options) {
  internal::write_file_atomic(path, pack_cager(archive, options));
}

CagerArchive read_cager_file(const std::string& path, const UnpackOptions& options) {
  return unpack_cager(internal::read_file(path), path, options);
}

CagerInfo describe_cager(std::string_view bytes, const std::string& name, const UnpackOptions& options) {
  return parse(bytes, name, options).info;
}

}  // namespace cager
