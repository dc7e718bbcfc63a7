#include "cmd_codec.hpp"

#include "commands.hpp"
#include "inputs.hpp"
#include "quality.hpp"
#include "report.hpp"
#include "stream_decode.hpp"

#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/measures/measures.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

namespace cager::cli {

namespace fs = std::filesystem;

nlohmann::json write_pack(const std::string& path, const PackPlan& plan, const Sequence& frames) {
  const PackVerification v = write_verified_pack(path, plan, frames);
  const SequenceMeasures& m = plan.measures;
  const int bits = plan.options.bits;
  const std::int64_t levels = plan.options.levels;
  const double raw = static_cast<double>(frames.X.size()) * 4.0;  // float32 x, y, z
  return {{"path", path},
          {"bits", bits},
          {"levels", levels > 0 ? levels : (std::int64_t{1} << bits) - 1},
          {"row_steps", plan.options.influence.size() > 0},
          {"bytes", plan.bytes.size()},
          {"raw_float32_bytes", raw},
          {"ratio", raw / static_cast<double>(plan.bytes.size())},
          {"l2_mean_quantised", m.l2_mean},
          {"linf_max_quantised", m.linf_max},
          {"l2_mean_increase", plan.l2_mean_increase()},
          {"linf_max_increase", plan.linf_max_increase()},
          {"l2_budget", plan.budget.max_l2_increase},
          {"linf_budget", finite(plan.budget.max_linf_increase)},
          {"within_budget", plan.within_budget},
          {"pack_ms", plan.pack_ms},
          {"verified", true},
          {"verify_ms", v.verify_ms},
          {"l2_mean_decoded", v.l2_mean_decoded},
          {"linf_max_decoded", v.linf_max_decoded},
          {"unpack_ms", v.unpack_ms},
          {"decode_coordinates_ms", v.decode_coordinates_ms},
          {"decode_frames_ms", v.decode_frames_ms},
          {"decode_ms_per_frame", v.decode_frames_ms / static_cast<double>(frames.frames())}};
}

CageAnimation load_cage_animation(const std::string& anim, Warnings& warnings) {
  CageAnimation a;
  if (fs::is_directory(anim)) {
    // `cager encode` output, checked against its manifest.
    const EncodeFolder f = read_encode_folder(anim, warnings);
    if (f.user_weights)
      throw InvalidInputError(anim + ": encoded with user weights (" + f.coords +
                              "); transfer needs a coordinate system it can recompute");
    a.cage = f.cage;
    a.coords = f.coordinates;
    a.cages = f.cages();
    a.fps = f.vertices.fps;
    a.start_frame = f.vertices.start_frame;
    a.frame_times = f.frame_times;
    a.corrected_points = f.corrections.size();
  } else {
    const CagerArchive c = read_cager_file(anim);
    a.cage.V = c.cage_vertices;
    a.cage.F = c.cage_faces;
    a.cages = c.cages;
    a.coords = c.coordinates;
    a.fps = c.fps;
    a.start_frame = c.start_frame;
    a.corrected_points = c.corrections.size();
  }
  return a;
}

namespace {

struct UnpackCommandOptions {
  std::string in, out, mesh_out;
  Index chunk_frames = kDefaultChunkFrames;
};

void run_unpack(const UnpackCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  // Both outputs checked before the work and moved into place together.
  Warnings warnings(global);
  OutputSet outputs;
  const std::string out_path = stage_sequence_output(outputs, o.out);
  const std::string mesh_out = o.mesh_out.empty() ? "" : stage_obj_output(outputs, o.mesh_out, "--mesh-out");
  warn_unremovable(outputs, warnings);
  const CagerArchive a = read_cager_file(o.in);
  CoordinatesOptions coords = a.coordinates;
  coords.progress = make_progress(global);
  // The coordinates once, then the frames a chunk at a time, each chunk written as it is decoded.
  const auto t_coords = std::chrono::steady_clock::now();
  const FrameDecoder decoder =
      make_frame_decoder(a.reference_points, a.cage_vertices, a.cage_faces, coords, a.corrections);
  const double coords_ms = ms_since(t_coords);
  const StreamDecodeResult seq = decode_to_file(
      out_path, decoder, frame_unknowns(a.coordinates.system, decoder.unknowns(), a.cage_vertices, a.cage_faces, a.cages),
      a.fps, a.start_frame, a.reference_faces, {}, o.chunk_frames);
  const double decode_ms = seq.decode_ms;
  if (!mesh_out.empty()) write_obj(mesh_out, a.reference_points, a.reference_faces, "cager unpack: reference mesh");
  outputs.commit();
  say(global, fmt::format("cager unpack\n  {} frames of {} points from {} ({} bytes); coordinates {:.0f} ms, "
                          "decode {:.1f} ms ({:.3f} ms a frame), total {:.0f} ms\n  wrote {}\n",
                          seq.frames, seq.points, o.in, fs::file_size(o.in), coords_ms, decode_ms,
                          decode_ms / static_cast<double>(seq.frames), ms_since(start), o.out));
}

struct InfoCommandOptions {
  std::string in;
  bool json = false;
};

void run_info(const InfoCommandOptions& o, const GlobalOptions&) {
  // a stream reads /dev/zero or a pipe without end: only a regular file, read to its size
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.in, ec)) throw IoError(o.in + ": not a regular file (or cannot be read)");
  std::ifstream in(o.in, std::ios::binary);
  if (!in) throw IoError(o.in + ": cannot open for reading");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const CagerInfo i = describe_cager(bytes, o.in);
  nlohmann::json j = {{"file", o.in}, {"version", fmt::format("{}.{}", i.version_major, i.version_minor)},
                      {"file_size", i.file_size}, {"points", i.points}, {"faces", i.faces},
                      {"cage_vertices", i.cage_vertices}, {"cage_faces", i.cage_faces},
                      {"unknowns", i.unknowns}, {"frames", i.frames},
                      {"coords", to_string(i.coordinates)}, {"hc_resolution", i.hc_resolution},
                      {"reference_frame", i.reference_frame}, {"fps", i.fps},
                      {"start_frame", i.start_frame}, {"bits", i.bits},
                      {"vertex_step", i.vertex_step}, {"face_vector_step", i.face_vector_step},
                      {"predictor", i.predictor}, {"face_codec", i.face_codec},
                      {"point_precision_bytes", i.point_precision_bytes},
                      {"raw_frame_bytes", i.raw_frame_bytes},
                      {"corrected_points", i.corrected_points}, {"correction_nonzeros", i.correction_nonzeros},
                      {"ratio", static_cast<double>(i.raw_frame_bytes) / static_cast<double>(i.file_size)}};
  nlohmann::json sections = nlohmann::json::array();
  for (const auto& s : i.sections)
    sections.push_back({{"tag", s.tag}, {"offset", s.offset}, {"size", s.size}, {"crc32", s.crc32}});
  j["sections"] = sections;
  if (o.json) {
    std::fputs((j.dump(2) + "\n").c_str(), stdout);
    return;
  }
  std::string s = fmt::format("{}: .cager version {}, {} bytes ({:.1f}:1 against float32 frames)\n", o.in,
                              j["version"].get<std::string>(), i.file_size, j["ratio"].get<double>());
  s += fmt::format("  mesh: {} points, {} triangles ({} bytes a coordinate, faces by {})\n", i.points,
                   i.faces, i.point_precision_bytes, i.face_codec);
  s += fmt::format("  cage: {} vertices, {} triangles; {} unknowns, {} coordinates (reference frame {})\n",
                   i.cage_vertices, i.cage_faces, i.unknowns, to_string(i.coordinates), i.reference_frame);
  s += fmt::format("  animation: {} frames at {} fps from frame {}; {} bits, step {:.3g}, predictor {}\n",
                   i.frames, i.fps, i.start_frame, i.bits, i.vertex_step, i.predictor);
  if (i.corrected_points > 0)
    s += fmt::format("  corrections: the coordinates of {} points corrected ({} nonzeros)\n", i.corrected_points,
                     i.correction_nonzeros);
  for (const auto& sec : i.sections)
    s += fmt::format("  section {} at {:>8}: {:>9} bytes, crc32 {:08x}\n", sec.tag, sec.offset, sec.size, sec.crc32);
  std::fputs(s.c_str(), stdout);
}

struct TransferCommandOptions {
  std::string anim, mesh, out;
  Index chunk_frames = kDefaultChunkFrames;
};

void run_transfer(const TransferCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  Warnings warnings(global);
  OutputSet outputs;
  const std::string out_path = stage_sequence_output(outputs, o.out);
  warn_unremovable(outputs, warnings);
  CageAnimation a = load_cage_animation(o.anim, warnings);
  a.coords.progress = make_progress(global);
  const Mesh other = read_mesh(o.mesh);
  // Raised before anything is written: under --strict a warning is an error.
  const EnclosureResult enclosed = enclosure(a.cage.V, a.cage.F, other.V);
  check_enclosure(warnings, enclosed, "the reference cage of " + o.anim, o.mesh);
  // The other model, placed inside the reference cage, is encoded against it
  // (its own coordinates) and driven by the cage sequence.
  const FrameDecoder decoder = make_frame_decoder(other.V, a.cage.V, a.cage.F, a.coords);
  const StreamDecodeResult out =
      decode_to_file(out_path, decoder, frame_unknowns(a.coords.system, decoder.unknowns(), a.cage.V, a.cage.F, a.cages),
                     a.fps, a.start_frame, other.F, a.frame_times, o.chunk_frames);
  outputs.commit();
  // The corrections belong to the encoded mesh's points: the other model has
  // its own coordinates, so they are not applied, and the summary says so.
  const std::string corrections =
      a.corrected_points > 0
          ? fmt::format("  coordinate corrections: {} has them for {} points of the mesh it encoded; they do not "
                        "apply to another model, driven by its own {} coordinates\n",
                        o.anim, a.corrected_points, to_string(a.coords.system))
          : std::string();
  say(global, fmt::format("cager transfer\n  {} frames of {} points of {} driven by a {}-vertex cage ({}) in {:.0f} ms\n{}{}  wrote {}\n",
                          out.frames, out.points, o.mesh, a.cage.V.rows(), to_string(a.coords.system),
                          ms_since(start), corrections, enclosure_summary(enclosed), o.out));
}

}  // namespace

void add_codec_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto o = std::make_shared<UnpackCommandOptions>();
    CLI::App* cmd = app.add_subcommand("unpack", "Rebuild every frame of a .cager file (needs nothing but the file)");
    cmd->add_option("in", o->in, "The .cager file")->required();
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, .gltf/.glb (morph targets), or a directory of OBJ frames")->required();
    cmd->add_option("--mesh-out", o->mesh_out, "Also write the reference mesh (OBJ)");
    add_chunk_frames_option(*cmd, o->chunk_frames);
    add_global_flags(*cmd, global);
    cmd->callback([o, &global] { run_unpack(*o, global); });
  }
  {
    auto o = std::make_shared<InfoCommandOptions>();
    CLI::App* cmd = app.add_subcommand("info", "Describe a .cager file");
    cmd->add_option("in", o->in, "The .cager file")->required();
    cmd->add_flag("--json", o->json, "Print JSON");
    add_global_flags(*cmd, global);
    cmd->callback([o, &global] { run_info(*o, global); });
  }
  {
    auto o = std::make_shared<TransferCommandOptions>();
    CLI::App* cmd = app.add_subcommand("transfer", "Drive another model, placed inside the reference cage, with a cage animation");
    cmd->add_option("--anim", o->anim, "A `cager encode` output folder or a .cager file")->required();
    cmd->add_option("--mesh", o->mesh, "The other model (OBJ or glTF), inside the reference cage")->required();
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, .gltf/.glb (morph targets), or a directory of OBJ frames")->required();
    add_chunk_frames_option(*cmd, o->chunk_frames);
    add_global_flags(*cmd, global);
    cmd->callback([o, &global] { run_transfer(*o, global); });
  }
}

}  // namespace cager::cli
