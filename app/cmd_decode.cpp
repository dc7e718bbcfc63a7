#include "commands.hpp"
#include "inputs.hpp"
#include "quality.hpp"

#include <cager/coordinates/green.hpp>
#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/pipeline.hpp>

#include <fmt/core.h>

#include <chrono>
#include <memory>

namespace cager::cli {

struct DecodeCommandOptions {
  std::string mesh, cage, cages, out;
  std::string coords = "mvc";
  int hc_resolution = CoordinatesOptions{}.hc_resolution;
};

void run_decode(const DecodeCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  const Mesh mesh = read_mesh(o.mesh);
  const Mesh cage = read_cage(o.cage);
  CoordsChoice coords = parse_coords(o.coords, o.hc_resolution);
  coords.options.progress = make_progress(global);
  // Cage frames: a PC2 of vertex positions, or the full unknowns (m by 3T) as
  // .npy, as `encode` writes for Green coordinates. With Green coordinates a
  // PC2 (vertices only) is decoded by the standard Green deformation: each
  // face vector is the deformed face's normal times its stretch factor.
  const bool npy = o.cages.size() > 4 && o.cages.substr(o.cages.size() - 4) == ".npy";
  Sequence cages;
  if (npy) cages.X = read_npy(o.cages);
  else cages = read_pc2(o.cages);
  const Index m = unknown_count(coords.options.system, cage.V.rows(), cage.F.rows());
  const bool green_vertices = m > cage.V.rows() && cages.X.rows() == cage.V.rows();
  if ((cages.X.rows() != m && !green_vertices) || cages.X.cols() % 3 != 0)
    throw InvalidInputError(o.cages + ": " + std::to_string(cages.X.rows()) + " rows per frame, but " +
                            o.cage + " with " + o.coords + " coordinates has " + std::to_string(m) +
                            " unknowns" +
                            (m > cage.V.rows() ? " (or " + std::to_string(cage.V.rows()) + " cage vertices)" : ""));
  // Raised before anything is written: under --strict a warning is an error.
  Warnings warnings(global);
  const EnclosureResult enclosed = enclosure(cage.V, cage.F, mesh.V);
  check_enclosure(warnings, enclosed, o.cage, o.mesh);
  if (green_vertices)
    warnings.warn(o.cages + " holds cage vertices only: they are decoded by the standard Green deformation "
                  "(face vectors from each deformed cage), not the face vectors encode fitted, so the result "
                  "is not what encode reconstructed (its report's green_vertex_only); decode the encode "
                  "folder's unknowns.npy for that");
  Sequence out;
  const FrameDecoder decoder = coords.weights
                                   ? make_frame_decoder(*coords.weights, cage.V)
                                   : make_frame_decoder(mesh.V, cage.V, cage.F, coords.options);
  if (decoder.points() != mesh.V.rows())
    throw InvalidInputError(o.coords + ": " + std::to_string(decoder.points()) + " rows of weights, but " +
                            o.mesh + " has " + std::to_string(mesh.V.rows()) + " vertices");
  // The Green deformation: the face vectors of every frame from its deformed cage.
  out.X = decode_frames(decoder, green_vertices ? green_unknowns(cage.V, cage.F, cages.X) : cages.X);
  out.fps = cages.fps;
  out.start_frame = cages.start_frame;
  write_sequence(o.out, out, mesh.F);
  say(global, fmt::format("cager decode\n  {} frames of {} points rebuilt from a {}-vertex cage in {:.0f} ms{}\n{}  wrote {}\n",
                          out.frames(), out.points(), cage.V.rows(), ms_since(start),
                          green_vertices ? " (Green deformation: face vectors from the deformed cages)" : "",
                          enclosure_summary(enclosed), o.out));
}

void add_decode_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<DecodeCommandOptions>();
  CLI::App* cmd = app.add_subcommand("decode", "Rebuild the animation from a cage animation");
  cmd->add_option("--mesh", o->mesh, "Reference mesh (OBJ or glTF) the cage animation was encoded against")
      ->required();
  cmd->add_option("--cage", o->cage, "Reference cage (OBJ)")->required();
  cmd->add_option("--cages", o->cages, "Cage of every frame: cages.pc2 (vertices; with --coords green the face vectors "
                 "come from each deformed cage, the standard Green deformation), or unknowns.npy (Green: the "
                 "face vectors encode fitted, which rebuild what encode reconstructed)")
      ->required();
  cmd->add_option("-o,--out", o->out, "Output: a .pc2, .mdd or .gltf/.glb (morph targets) file, or a directory of OBJ frames")
      ->required();
  cmd->add_option("--coords", o->coords, "Coordinates used to encode: mvc, green, harmonic or W.npy")
      ->capture_default_str();
  cmd->add_option("--hc-resolution", o->hc_resolution, "Harmonic coordinates grid resolution")
      ->capture_default_str();
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_decode(*o, global); });
}

}  // namespace cager::cli
