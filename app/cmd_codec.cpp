#include "cmd_codec.hpp"

#include "commands.hpp"
#include "inputs.hpp"

#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/measures/measures.hpp>

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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
  // bits = 0 picks the fewest bits whose quantisation adds under 1% to the
  // mean L2, then, between that count and one bit less, the fewest levels
  // that still do (the step need not be a power of two: each level saved
  // narrows the residuals). Tried with row steps (each row's step scaling
  // with 1 / its influence on the points, F's column norms) and without: row
  // steps win on well-conditioned cages, but where cages fly far (a huge
  // range) their coarsest steps can exceed the budget at any bit count.
  const double l2 = result.measures.l2_mean;
  auto within_budget = [&](const SequenceMeasures& q) { return q.l2_mean <= 1.01 * l2; };
  struct Choice {
    PackOptions options;
    SequenceMeasures measures;
    std::string bytes;
    double pack_ms = 0;
  };
  auto choose = [&](const Eigen::VectorXd& influence) {
    Choice c;
    c.options.influence = influence;
    auto measure = [&](int b, std::int64_t levels) {
      c.options.bits = b;
      c.options.levels = levels;
      const Eigen::MatrixXd q = quantised_cages(result.cages, cage.V.rows(), c.options);
      return measure_sequence(result.F, q, frames.X, cage.V, cage.F, frames.frame(reference_frame));
    };
    std::int64_t levels = 0;
    int b = bits;
    if (b == 0) {
      for (b = 6; b <= 24; ++b) {
        c.measures = measure(b, 0);
        if (within_budget(c.measures) || b == 24) break;
      }
      if (within_budget(c.measures)) {
        // Bisection on [lo, hi]: lo = 2^(b-1) - 1 misses the budget, hi meets it.
        std::int64_t lo = (std::int64_t{1} << (b - 1)) - 1, hi = (std::int64_t{1} << b) - 1;
        for (int step = 0; step < 6 && hi - lo > 1; ++step) {
          const std::int64_t mid = lo + (hi - lo) / 2;
          const SequenceMeasures q = measure(b, mid);
          if (within_budget(q)) {
            hi = mid;
            c.measures = q;
          } else {
            lo = mid;
          }
        }
        levels = hi;
      }
    } else {
      c.measures = measure(b, 0);
    }
    c.options.bits = b;
    c.options.levels = levels;
    const auto t0 = std::chrono::steady_clock::now();
    c.bytes = pack_cager(a, c.options);
    c.pack_ms = ms_since(t0);
    return c;
  };
  Choice best = choose(result.F.colwise().norm().transpose());
  {
    Choice uniform = choose(Eigen::VectorXd());
    const bool a_ok = within_budget(best.measures), b_ok = within_budget(uniform.measures);
    if ((b_ok && !a_ok) || (a_ok == b_ok && (a_ok ? uniform.bytes.size() < best.bytes.size()
                                                  : uniform.measures.l2_mean < best.measures.l2_mean)))
      best = std::move(uniform);
  }
  const SequenceMeasures& m = best.measures;
  bits = best.options.bits;
  const std::int64_t levels = best.options.levels;
  const std::string& bytes = best.bytes;
  const double pack_ms = best.pack_ms;
  write_text(path, bytes);
  // What a player does with the file alone: parse it, compute the
  // coordinates, rebuild every frame; and the error of what it rebuilds.
  auto t1 = std::chrono::steady_clock::now();
  const CagerArchive back = unpack_cager(bytes, path);
  const double unpack_ms = ms_since(t1);
  t1 = std::chrono::steady_clock::now();
  const FrameDecoder decoder = make_frame_decoder(back.reference_points, back.cage_vertices, back.cage_faces,
                                                  {.system = back.coordinates, .hc_resolution = back.hc_resolution});
  const double coordinates_ms = ms_since(t1);
  t1 = std::chrono::steady_clock::now();
  const Eigen::MatrixXd decoded = decode_frames(decoder, back.cages);
  const double decode_ms = ms_since(t1);
  const double diag = bounding_box_diagonal(frames.frame(reference_frame));
  double l2_decoded = 0, linf_decoded = 0;
  for (Index t = 0; t < frames.frames(); ++t) {
    const Eigen::VectorXd e = (decoded.middleCols(3 * t, 3) - frames.frame(t)).rowwise().norm();
    l2_decoded += std::sqrt(e.squaredNorm() / static_cast<double>(e.size())) / diag;
    linf_decoded = std::max(linf_decoded, e.maxCoeff() / diag);
  }
  l2_decoded /= static_cast<double>(frames.frames());
  const double raw = static_cast<double>(frames.X.size()) * 4.0;  // float32 x, y, z
  return {{"path", path},
          {"bits", bits},
          {"levels", levels > 0 ? levels : (std::int64_t{1} << bits) - 1},
          {"row_steps", best.options.influence.size() > 0},
          {"bytes", bytes.size()},
          {"raw_float32_bytes", raw},
          {"ratio", raw / static_cast<double>(bytes.size())},
          {"l2_mean_quantised", m.l2_mean},
          {"linf_max_quantised", m.linf_max},
          {"l2_mean_increase", l2 > 0 ? m.l2_mean / l2 - 1.0 : 0.0},
          {"pack_ms", pack_ms},
          {"l2_mean_decoded", l2_decoded},
          {"linf_max_decoded", linf_decoded},
          {"unpack_ms", unpack_ms},
          {"decode_coordinates_ms", coordinates_ms},
          {"decode_frames_ms", decode_ms},
          {"decode_ms_per_frame", decode_ms / static_cast<double>(frames.frames())}};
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
  // The coordinates once, then every frame in one product.
  const auto t_coords = std::chrono::steady_clock::now();
  const FrameDecoder decoder = make_frame_decoder(a.reference_points, a.cage_vertices, a.cage_faces, coords);
  const double coords_ms = ms_since(t_coords);
  const auto t_decode = std::chrono::steady_clock::now();
  Sequence seq;
  seq.X = decode_frames(decoder, a.cages);
  seq.fps = a.fps;
  seq.start_frame = a.start_frame;
  const double decode_ms = ms_since(t_decode);
  write_sequence(o.out, seq, a.reference_faces);
  if (!o.mesh_out.empty()) write_obj(o.mesh_out, a.reference_points, a.reference_faces, "cager unpack: reference mesh");
  say(global, fmt::format("cager unpack\n  {} frames of {} points from {} ({} bytes); coordinates {:.0f} ms, "
                          "decode {:.1f} ms ({:.3f} ms a frame), total {:.0f} ms\n  wrote {}\n",
                          seq.frames(), seq.points(), o.in, fs::file_size(o.in), coords_ms, decode_ms,
                          decode_ms / static_cast<double>(seq.frames()), ms_since(start), o.out));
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
  const Mesh other = read_mesh(o.mesh);
  // The other model, placed inside the reference cage, is encoded against it
  // (its own coordinates) and driven by the cage sequence.
  Sequence out;
  out.X = decode_frames(make_frame_decoder(other.V, a.cage.V, a.cage.F, a.coords), a.cages);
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
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, .gltf/.glb (morph targets), or a directory of OBJ frames")->required();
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
    cmd->add_option("--mesh", o->mesh, "The other model (OBJ or glTF), inside the reference cage")->required();
    cmd->add_option("-o,--out", o->out, "Output: .pc2, .mdd, .gltf/.glb (morph targets), or a directory of OBJ frames")->required();
    add_global_flags(*cmd, global);
    cmd->callback([o, &global] { run_transfer(*o, global); });
  }
}

}  // namespace cager::cli
