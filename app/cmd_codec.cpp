#include "cmd_codec.hpp"

#include "commands.hpp"
#include "inputs.hpp"
#include "quality.hpp"

#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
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

PackPlan plan_pack(const EncodeResult& result, const Mesh& mesh, const Mesh& cage, const Sequence& frames,
                   const CoordinatesOptions& coords, Index reference_frame, int bits) {
  CagerArchive a;
  a.reference_points = frames.frame(reference_frame);
  a.reference_faces = mesh.F;
  a.cage_vertices = cage.V;
  a.cage_faces = cage.F;
  a.coordinates = coords.system;
  a.hc_resolution = coords.harmonic.resolution;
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
  auto choose = [&](const Eigen::VectorXd& influence) {
    PackPlan c;
    c.options.influence = influence;
    auto measure = [&](int b, std::int64_t levels) {
      c.options.bits = b;
      c.options.levels = levels;
      const Eigen::MatrixXd q = quantised_cages(result.cages, cage.V.rows(), c.options);
      return measure_sequence(result.W, q, frames.X, cage.V, cage.F, frames.frame(reference_frame));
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
  PackPlan best = choose(result.W.colwise().norm().transpose());
  {
    PackPlan uniform = choose(Eigen::VectorXd());
    const bool a_ok = within_budget(best.measures), b_ok = within_budget(uniform.measures);
    if ((b_ok && !a_ok) || (a_ok == b_ok && (a_ok ? uniform.bytes.size() < best.bytes.size()
                                                  : uniform.measures.l2_mean < best.measures.l2_mean)))
      best = std::move(uniform);
  }
  best.archive = std::move(a);
  best.searched = bits == 0;
  best.encode_l2_mean = l2;
  best.within_budget = within_budget(best.measures);
  return best;
}

std::string pack_budget_warning(const PackPlan& plan) {
  if (!plan.searched || plan.within_budget) return {};
  const double increase = plan.encode_l2_mean > 0 ? plan.measures.l2_mean / plan.encode_l2_mean - 1.0 : 0.0;
  return fmt::format("--pack: quantisation at {} bits, the most, adds {:.2f}% to the mean L2 of the fit "
                     "({:.3e} of the diagonal, {:.3e} quantised), over the 1% budget; the file keeps that error",
                     plan.options.bits, 100.0 * increase, plan.encode_l2_mean, plan.measures.l2_mean);
}

namespace {

bool bit_equal(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.rows() == B.rows() && A.cols() == B.cols() &&
         std::equal(A.data(), A.data() + A.size(), B.data(),
                    [](double x, double y) { return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y); });
}

}  // namespace

nlohmann::json write_pack(const std::string& path, const PackPlan& plan, const Sequence& frames) {
  const CagerArchive& a = plan.archive;
  const SequenceMeasures& m = plan.measures;
  const int bits = plan.options.bits;
  const std::int64_t levels = plan.options.levels;
  const std::string& bytes = plan.bytes;
  write_text(path, bytes);
  // What a player does with the file alone, from the disk: parse it, compute
  // the coordinates, rebuild every frame; and the error of what it rebuilds.
  // The file is kept only if it gives back what was packed.
  auto reject = [&](const std::string& what) {
    std::error_code ignored;
    fs::remove(path, ignored);
    throw Error(path + ": the packed file does not read back as written (" + what + "); removed it");
  };
  auto t1 = std::chrono::steady_clock::now();
  CagerArchive back;
  try {
    back = read_cager_file(path);
  } catch (const FormatError& e) {
    reject(e.what());  // a file this program cannot read is not left behind
  }
  const double unpack_ms = ms_since(t1);
  if (!bit_equal(back.reference_points, a.reference_points)) reject("reference points differ");
  if (back.reference_faces != a.reference_faces) reject("mesh triangles differ");
  if (!bit_equal(back.cage_vertices, a.cage_vertices) || back.cage_faces != a.cage_faces) reject("cage differs");
  if (back.coordinates != a.coordinates || back.hc_resolution != a.hc_resolution ||
      back.reference_frame != a.reference_frame || back.fps != a.fps || back.start_frame != a.start_frame)
    reject("parameters differ");
  if (!bit_equal(back.cages, quantised_cages(a.cages, a.cage_vertices.rows(), plan.options)))
    reject("cage frames differ from their quantisation");
  t1 = std::chrono::steady_clock::now();
  CoordinatesOptions back_coords;
  back_coords.system = back.coordinates;
  back_coords.harmonic.resolution = back.hc_resolution;
  const FrameDecoder decoder =
      make_frame_decoder(back.reference_points, back.cage_vertices, back.cage_faces, back_coords);
  const double coordinates_ms = ms_since(t1);
  t1 = std::chrono::steady_clock::now();
  const Eigen::MatrixXd decoded = decode_frames(decoder, back.cages);
  const double decode_ms = ms_since(t1);
  const Index reference_frame = a.reference_frame;
  const double diag = bounding_box_diagonal(frames.frame(reference_frame));
  double l2_decoded = 0, linf_decoded = 0;
  for (Index t = 0; t < frames.frames(); ++t) {
    const Eigen::VectorXd e = (decoded.middleCols(3 * t, 3) - frames.frame(t)).rowwise().norm();
    l2_decoded += std::sqrt(e.squaredNorm() / static_cast<double>(e.size())) / diag;
    linf_decoded = std::max(linf_decoded, e.maxCoeff() / diag);
  }
  l2_decoded /= static_cast<double>(frames.frames());
  // The decoder rebuilds the points in float32 within 1e-4 of the cage's
  // diagonal (decoder.hpp); beyond that, what it rebuilds is not what was measured.
  const double slack = decoder.tolerance / (diag > 0 ? diag : 1.0);
  if (!(l2_decoded <= m.l2_mean + slack) || !(linf_decoded <= m.linf_max + slack))
    reject(fmt::format("decoded frames: L2 mean {:.3e}, Linf max {:.3e} against the {:.3e} and {:.3e} measured",
                       l2_decoded, linf_decoded, m.l2_mean, m.linf_max));
  const double verify_ms = ms_since(t1) + coordinates_ms + unpack_ms;
  const double l2 = plan.encode_l2_mean;
  const double raw = static_cast<double>(frames.X.size()) * 4.0;  // float32 x, y, z
  return {{"path", path},
          {"bits", bits},
          {"levels", levels > 0 ? levels : (std::int64_t{1} << bits) - 1},
          {"row_steps", plan.options.influence.size() > 0},
          {"bytes", bytes.size()},
          {"raw_float32_bytes", raw},
          {"ratio", raw / static_cast<double>(bytes.size())},
          {"l2_mean_quantised", m.l2_mean},
          {"linf_max_quantised", m.linf_max},
          {"l2_mean_increase", l2 > 0 ? m.l2_mean / l2 - 1.0 : 0.0},
          {"within_budget", plan.within_budget},
          {"pack_ms", plan.pack_ms},
          {"verified", true},
          {"verify_ms", verify_ms},
          {"l2_mean_decoded", l2_decoded},
          {"linf_max_decoded", linf_decoded},
          {"unpack_ms", unpack_ms},
          {"decode_coordinates_ms", coordinates_ms},
          {"decode_frames_ms", decode_ms},
          {"decode_ms_per_frame", decode_ms / static_cast<double>(frames.frames())}};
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
  } else {
    const CagerArchive c = read_cager_file(anim);
    a.cage.V = c.cage_vertices;
    a.cage.F = c.cage_faces;
    a.cages = c.cages;
    a.coords.system = c.coordinates;
    a.coords.harmonic.resolution = c.hc_resolution;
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
  // Both outputs checked before the work and moved into place together.
  Warnings warnings(global);
  internal::OutputSet outputs;
  const std::string out_path = stage_sequence_output(outputs, o.out);
  const std::string mesh_out = o.mesh_out.empty() ? "" : stage_obj_output(outputs, o.mesh_out, "--mesh-out");
  warn_unremovable(outputs, warnings);
  const CagerArchive a = read_cager_file(o.in);
  CoordinatesOptions coords;
  coords.system = a.coordinates;
  coords.harmonic.resolution = a.hc_resolution;
  coords.progress = make_progress(global);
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
  write_sequence(out_path, seq, a.reference_faces);
  if (!mesh_out.empty()) write_obj(mesh_out, a.reference_points, a.reference_faces, "cager unpack: reference mesh");
  outputs.commit();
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
  Warnings warnings(global);
  internal::OutputSet outputs;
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
  Sequence out;
  out.X = decode_frames(make_frame_decoder(other.V, a.cage.V, a.cage.F, a.coords), a.cages);
  out.fps = a.fps;
  out.start_frame = a.start_frame;
  write_sequence_timed(out_path, out, other.F, a.frame_times);
  outputs.commit();
  say(global, fmt::format("cager transfer\n  {} frames of {} points of {} driven by a {}-vertex cage ({}) in {:.0f} ms\n{}  wrote {}\n",
                          out.frames(), out.points(), o.mesh, a.cage.V.rows(), to_string(a.coords.system),
                          ms_since(start), enclosure_summary(enclosed), o.out));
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
