#include "cmd_codec.hpp"

#include "commands.hpp"
#include "inputs.hpp"

#include <cager/errors.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/measures/measures.hpp>

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>

namespace cager::cli {

namespace fs = std::filesystem;

nlohmann::json pack_encode_result(const std::string& path, const EncodeResult& result,
                                  const Mesh& mesh, const Mesh& cage, const Sequence& frames,
                                  const CoordinatesOptions& coords, Index reference_frame, int bits) {
  CagerArchive a;
  a.reference_points = frames.frame(reference_frame);
  a.reference_faces = mesh.F;
  a.cage_vertices = cage.V;
  a.cage_faces = cage.F;
  a.coordinates = coords.system;
  a.hc_resolution = coords.hc_resolution;
  a.reference_frame = reference_frame;
  a.cages = result.cages;
  a.fps = frames.fps;
  a.start_frame = frames.start_frame;
  // What quantisation adds: the same measures on the cages a decoder sees.
  // bits = 0 picks the fewest bits whose quantisation adds under 1% to the mean L2.
  auto measure = [&](int b) {
    const Eigen::MatrixXd q = quantised_cages(result.cages, cage.V.rows(), b);
    return measure_sequence(result.F, q, frames.X, cage.V, cage.F, frames.frame(reference_frame));
  };
  const double l2 = result.measures.l2_mean;
  SequenceMeasures m;
  if (bits == 0) {
    for (bits = 6; bits < 24; ++bits) {
      m = measure(bits);
      if (m.l2_mean <= 1.01 * l2) break;
    }
  } else {
    m = measure(bits);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const std::string bytes = pack_cager(a, {.bits = bits});
  const double pack_ms = ms_since(t0);
  write_text(path, bytes);
  const double raw = static_cast<double>(frames.X.size()) * 4.0;  // float32 x, y, z
  return {{"path", path},
          {"bits", bits},
          {"bytes", bytes.size()},
          {"raw_float32_bytes", raw},
          {"ratio", raw / static_cast<double>(bytes.size())},
          {"l2_mean_quantised", m.l2_mean},
          {"linf_max_quantised", m.linf_max},
          {"l2_mean_increase", l2 > 0 ? m.l2_mean / l2 - 1.0 : 0.0},
          {"pack_ms", pack_ms}};
}

CageAnimation load_cage_animation(const std::string& anim) {
  CageAnimation a;
  if (fs::is_directory(anim)) {
    // `cager encode` output: cage.obj, cages.pc2, report.json (+ unknowns.npy).
    a.cage = read_cage(anim + "/cage.obj");
    std::ifstream in(anim + "/report.json");
    if (!in) throw IoError(anim + "/report.json: cannot open (is this a `cager encode` output folder?)");
    const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
    if (report.is_discarded() || !report.contains("coords"))
      throw FormatError(anim + "/report.json", "not a cager encode report");
    const std::string coords = report["coords"].get<std::string>();
    if (coords.size() > 4 && coords.substr(coords.size() - 4) == ".npy")
      throw InvalidInputError(anim + ": encoded with user weights (" + coords +
                              "); transfer needs a coordinate system it can recompute");
    a.coords.system = parse_coordinate_system(coords);
    if (report.contains("hc_resolution")) a.coords.hc_resolution = report["hc_resolution"].get<int>();
    if (fs::exists(anim + "/unknowns.npy")) {
      a.cages = read_npy(anim + "/unknowns.npy");
    } else {
      const Sequence s = read_pc2(anim + "/cages.pc2");
      a.cages = s.X;
      a.start_frame = s.start_frame;
    }
  } else {
    const CagerArchive c = read_cager_file(anim);
    a.cage.V = c.cage_vertices;
    a.cage.F = c.cage_faces;
    a.cages = c.cages;
    a.coords.system = c.coordinates;
    a.coords.hc_resolution = c.hc_resolution;
    a.fps = c.fps;
    a.start_frame = c.start_frame;
  }
  return a;
}

namespace {

struct UnpackCommandOptions {
  std::string in, out, mesh_out;
};

void run_unpack(const UnpackCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  const CagerArchive a = read_cager_file(o.in);
  CoordinatesOptions coords{.system = a.coordinates, .hc_resolution = a.hc_resolution,
                            .progress = make_progress(global)};
  const auto t_decode = std::chrono::steady_clock::now();
  Sequence seq;
  seq.X = decode(a.reference_points, a.cage_vertices, a.cage_faces, a.cages, coords);
  seq.fps = a.fps;
  seq.start_frame = a.start_frame;
  const double decode_ms = ms_since(t_decode);
  write_sequence(o.out, seq, a.reference_faces);
  if (!o.mesh_out.empty()) write_obj(o.mesh_out, a.reference_points, a.reference_faces, "cager unpack: reference mesh");
  say(global, fmt::format("cager unpack\n  {} frames of {} points from {} ({} bytes); decode {:.0f} ms, total {:.0f} ms\n  wrote {}\n",
                          seq.frames(), seq.points(), o.in, fs::file_size(o.in), decode_ms,
                          ms_since(start), o.out));
}

struct InfoCommandOptions {
  std::string in;
  bool json = false;
};

void run_info(const InfoCommandOptions& o, const GlobalOptions&) {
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
  for (const auto& sec : i.sections)
    s += fmt::format("  section {} at {:>8}: {:>9} bytes, crc32 {:08x}\n", sec.tag, sec.offset, sec.size, sec.crc32);
  std::fputs(s.c_str(), stdout);
}

struct TransferCommandOptions {
  std::string anim, mesh, out;
};

void run_transfer(const TransferCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  CageAnimation a = load_cage_animation(o.anim);
  a.coords.progress = make_progress(global);
  const Mesh other = read_obj(o.mesh);
  // The other model, placed inside the reference cage, is encoded against it
  // (its own coordinates) and driven by the cage sequence.
  Sequence out;
  out.X = decode(other.V, a.cage.V, a.cage.F, a.cages, a.coords);
  out.fps = a.fps;
  out.start_frame = a.start_frame;
  write_sequence(o.out, out, other.F);
  say(global, fmt::format("cager transfer\n  {} frames of {} points of {} driven by a {}-vertex cage ({}) in {:.0f} ms\n  wrote {}\n",
                          out.frames(), out.points(), o.mesh, a.cage.V.rows(), to_string(a.coords.system),
                          ms_since(start), o.out));
}

}  // namespace

void add_codec_commands(CLI::App& app, GlobalOptions& global) {
  {
    auto o = std::make_shared<UnpackCommandOptions>();
    CLI::App* cmd = app.add_subcommand("unpack", "Rebuild every frame of a .cager file (needs nothing but the file)");
    cmd->add_option("in", o->in, "The .cager file")->required();
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, or a directory of OBJ frames")->required();
    cmd->add_option("--mesh-out", o->mesh_out, "Also write the reference mesh (OBJ)");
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
    cmd->add_option("--mesh", o->mesh, "The other model (OBJ), inside the reference cage")->required();
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, or a directory of OBJ frames")->required();
    add_global_flags(*cmd, global);
    cmd->callback([o, &global] { run_transfer(*o, global); });
  }
}

}  // namespace cager::cli
