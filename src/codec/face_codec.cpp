#include "codec/face_codec.hpp"

#include <cager/errors.hpp>

#include <meshoptimizer.h>

#include <array>
#include <cstdint>
#include <vector>

namespace cager::internal {
namespace {

// Faces block: u32 count, u8 codec, u8 parameter, u16 0, then
//   codec 0 (parameter: byte planes, 1 to 4): zstd frame of the byte planes
//            of the zigzagged differences between each index and the same
//            corner of the previous triangle;
//   codec 1 (parameter: has rotations, 0 or 1): u32 length + zstd frame of
//            the meshopt index stream, then (when rotations) a zstd frame of
//            count rotation bytes.
// meshopt's index codec may rotate the corners of a triangle (never its
// winding, never the triangle order); the rotations restore the exact faces.
// The encoder keeps whichever codec is smaller for the mesh at hand: meshopt
// wins on cache-ordered triangles, the corner differences on scan orders.

std::uint32_t rotated(const std::uint32_t* tri, int corner, int r) { return tri[(corner + r) % 3]; }

std::string encode_faces_meshopt(const std::vector<std::uint32_t>& indices, Index vertex_count, int level) {
  const std::size_t count = indices.size() / 3;
  std::string coded(meshopt_encodeIndexBufferBound(indices.size(), static_cast<std::size_t>(vertex_count)), '\0');
  const std::size_t n = meshopt_encodeIndexBuffer(reinterpret_cast<unsigned char*>(coded.data()), coded.size(),
                                                  indices.data(), indices.size());
  std::vector<std::uint32_t> decoded(indices.size());
  if (n == 0 || meshopt_decodeIndexBuffer(decoded.data(), decoded.size(), sizeof(std::uint32_t),
                                          reinterpret_cast<const unsigned char*>(coded.data()), n) != 0)
    return {};
  std::string rotations(count, '\0');
  bool any_rotation = false;
  for (std::size_t t = 0; t < count; ++t) {
    int found = -1;
    for (int r = 0; r < 3 && found < 0; ++r) {
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && decoded[3 * t + c] == rotated(&indices[3 * t], c, r);
      if (same) found = r;
    }
    if (found < 0) return {};  // not a rotation of the input: unusable here
    rotations[t] = static_cast<char>(found);
    any_rotation = any_rotation || found > 0;
  }
  coded.resize(n);
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(count));
  out.u8(kFacesMeshopt);
  out.u8(any_rotation ? 1 : 0);
  out.u16(0);
  out.block(zstd_compress(coded, level));
  if (any_rotation) out.bytes(zstd_compress(rotations, level));
  return std::move(out.str());
}

}  // namespace

std::string encode_face_block(const Eigen::MatrixXi& F, int level, Index vertex_count) {
  const auto count = static_cast<std::size_t>(F.rows());
  std::vector<std::uint32_t> indices(3 * count);
  for (std::size_t t = 0; t < count; ++t)
    for (int c = 0; c < 3; ++c) indices[3 * t + c] = static_cast<std::uint32_t>(F(static_cast<Index>(t), c));

  std::vector<std::uint32_t> z(indices.size());
  for (std::size_t i = 0; i < z.size(); ++i)
    z[i] = static_cast<std::uint32_t>(
        zigzag(static_cast<std::int64_t>(indices[i]) - (i >= 3 ? static_cast<std::int64_t>(indices[i - 3]) : 0)));
  int planes = 1;
  const std::string deltas = zstd_compress(to_planes(z, planes), level);
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(count));
  out.u8(kFacesZstd);
  out.u8(static_cast<std::uint8_t>(planes));
  out.u16(0);
  out.bytes(deltas);
  if (count > 0) {
    std::string meshopt = encode_faces_meshopt(indices, vertex_count, level);
    if (!meshopt.empty() && meshopt.size() < out.str().size()) return meshopt;
  }
  return std::move(out.str());
}

Eigen::MatrixXi decode_face_block(std::string_view bytes, Index vertex_count, const std::string& name,
                                  const std::string& what, DecodeBudget& budget) {
  ByteReader in(bytes, name, what);
  const std::uint32_t count = in.u32();
  const std::uint8_t codec = in.u8();
  const std::uint8_t parameter = in.u8();
  if (in.u16() != 0) in.fail("reserved field is not zero");
  if (codec != kFacesZstd && codec != kFacesMeshopt) in.fail("unknown face codec " + std::to_string(codec));
  if (codec == kFacesZstd && (parameter < 1 || parameter > 4)) in.fail("bad byte-plane count");
  if (codec == kFacesMeshopt && parameter > 1) in.fail("bad rotation flag");
  const bool has_rotations = codec == kFacesMeshopt && parameter == 1;
  budget.take(count, 3 * sizeof(std::uint32_t), what);
  budget.take(count, 3 * sizeof(int), what);
  Eigen::MatrixXi F(count, 3);
  std::vector<std::uint32_t> indices(3 * static_cast<std::size_t>(count));
  if (codec == kFacesZstd) {
    const std::size_t plane_bytes = budget.take(indices.size(), parameter, what);
    const std::string z = zstd_decompress(in.rest(), plane_bytes, true, in);
    for (std::size_t i = 0; i < indices.size(); ++i) {
      const std::int64_t v = (i >= 3 ? static_cast<std::int64_t>(indices[i - 3]) : 0) +
                             unzigzag(static_cast<std::uint32_t>(from_planes(z, indices.size(), parameter, i)));
      if (v < 0 || v >= vertex_count)
        in.fail("triangle " + std::to_string(i / 3) + " references vertex " + std::to_string(v) + " of " +
                std::to_string(vertex_count));
      indices[i] = static_cast<std::uint32_t>(v);
    }
  } else {
    if (count == 0) in.fail("meshopt codec for an empty face list");
    const std::size_t bound = meshopt_encodeIndexBufferBound(indices.size(), static_cast<std::size_t>(vertex_count));
    budget.take(bound, 1, what);
    const std::string coded = zstd_decompress(in.block(), bound, false, in);
    if (meshopt_decodeIndexBuffer(indices.data(), indices.size(), sizeof(std::uint32_t),
                                  reinterpret_cast<const unsigned char*>(coded.data()), coded.size()) != 0)
      in.fail("malformed meshopt index stream");
    if (has_rotations) {
      budget.take(count, 1, what);
      const std::string rotations = zstd_decompress(in.rest(), count, true, in);
      for (std::size_t t = 0; t < count; ++t) {
        const auto r = static_cast<unsigned char>(rotations[t]);
        if (r > 2) in.fail("bad rotation " + std::to_string(r) + " of triangle " + std::to_string(t));
        const std::array<std::uint32_t, 3> d = {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]};
        // decoded corner c is original corner (c + r) % 3
        for (int c = 0; c < 3; ++c) indices[3 * t + (c + r) % 3] = d[c];
      }
    }
  }
  in.expect_end();
  for (std::size_t t = 0; t < count; ++t)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t i = indices[3 * t + c];
      if (i >= static_cast<std::uint64_t>(vertex_count))
        in.fail("triangle " + std::to_string(t) + " references vertex " + std::to_string(i) + " of " +
                std::to_string(vertex_count));
      F(static_cast<Index>(t), c) = static_cast<int>(i);
    }
  return F;
}

const char* face_codec_name(std::string_view block) {
  return block.size() > 4 && block[4] == static_cast<char>(kFacesMeshopt) ? "meshopt" : "corner deltas";
}

}  // namespace cager::internal
