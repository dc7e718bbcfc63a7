#include "commands.hpp"
#include "inputs.hpp"
#include "quality.hpp"
#include "stream_decode.hpp"

#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/pipeline.hpp>

#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <memory>

namespace cager::cli {

struct DecodeCommandOptions {
  std::string mesh, cage, cages, out;
  std::string corrections;  ///< --corrections: a corrections.json for cages outside their encode folder
  std::string coords = "mvc";
  int hc_resolution = CoordinatesOptions{}.harmonic.resolution;
  bool coords_given = false, hc_resolution_given = false;  ///< set on the command line
  Index chunk_frames = kDefaultChunkFrames;
};

/// The cage, its frames and the coordinates to decode them with: from the
/// encode folder --cages is in (checked against the options given), or from
/// the options alone.
struct DecodeInputs {
  Mesh cage;
  std::string coords_spec;
  int hc_resolution = 0;
  std::string note;  ///< appended to the summary
  Sequence cages;
};

DecodeInputs read_decode_inputs(const DecodeCommandOptions& o, const std::optional<EncodeFolder>& folder,
                                const std::string& dir, const std::string& name) {
  namespace fs = std::filesystem;
  DecodeInputs in;
  in.coords_spec = o.coords;
  in.hc_resolution = o.hc_resolution;
  if (folder) {
    const std::string report = (fs::path(dir) / "report.json").string();
    if (o.coords_given && o.coords != folder->coords &&
        !(folder->user_weights && o.coords.size() > 4 && o.coords.substr(o.coords.size() - 4) == ".npy"))
      throw InvalidInputError("--coords " + o.coords + " differs from the encode: " + report + " has `coords` " +
                              folder->coords + " (leave --coords out to use it)");
    if (!o.coords_given) {
      in.coords_spec = folder->coords;
      if (folder->user_weights && !fs::exists(in.coords_spec))
        throw InvalidInputError(o.cages + ": encoded with user weights " + in.coords_spec +
                                ", which is not there: give --coords W.npy");
    }
    if (o.hc_resolution_given && folder->coordinates.system == CoordinateSystem::harmonic &&
        o.hc_resolution != folder->coordinates.harmonic.resolution)
      throw InvalidInputError("--hc-resolution " + std::to_string(o.hc_resolution) + " differs from the encode: " +
                              report + " has `hc_resolution` " + std::to_string(folder->coordinates.harmonic.resolution));
    in.hc_resolution = folder->coordinates.harmonic.resolution;
    if (o.cage.empty()) {
      in.cage = folder->cage;
    } else {
      in.cage = read_cage(o.cage);
      check_same_cage(in.cage, o.cage, *folder);
    }
    in.cages = folder->vertices;  // its fps and start frame
    if (folder->unknowns) {
      // Green: the fitted face vectors, not the standard Green deformation of
      // the vertices alone (which can be far from what encode reconstructed).
      if (name == "cages.pc2")
        in.note = " (" + (fs::path(dir) / "unknowns.npy").string() + ": the fitted face vectors of the encode)";
      in.cages.X = *folder->unknowns;
    }
  } else {
    if (o.cage.empty())
      throw InvalidInputError("--cage is required unless --cages is in a `cager encode` output folder");
    in.cage = read_cage(o.cage);
    const bool npy = o.cages.size() > 4 && o.cages.substr(o.cages.size() - 4) == ".npy";
    if (npy) in.cages.X = read_npy(o.cages);
    else in.cages = read_pc2(o.cages);
  }
  return in;
}


void run_decode(const DecodeCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const auto start = std::chrono::steady_clock::now();
  Warnings warnings(global);
  OutputSet outputs;
  const std::string out_path = stage_sequence_output(outputs, o.out);
  warn_unremovable(outputs, warnings);
  const Mesh mesh = read_mesh(o.mesh);

  // --cages in an encode folder: the folder's report.json says how it was
  // encoded, and its manifest tells a stale or foreign file.
  namespace fs = std::filesystem;
  const fs::path cages_file(o.cages);
  const std::string name = cages_file.filename().string();
  const std::string dir = cages_file.has_parent_path() ? cages_file.parent_path().string() : ".";
  std::optional<EncodeFolder> folder;
  if ((name == "cages.pc2" || name == "unknowns.npy") && is_encode_folder(dir))
    folder = read_encode_folder(dir, warnings);

  DecodeInputs in = read_decode_inputs(o, folder, dir, name);
  const Mesh& cage = in.cage;
  const std::string& coords_spec = in.coords_spec;
  const int hc_resolution = in.hc_resolution;
  std::string& note = in.note;
  const Sequence& cages = in.cages;
  CoordsChoice coords = parse_coords(coords_spec, hc_resolution);
  coords.options.progress = make_progress(global);
  // Cage frames: a PC2 of vertex positions, or the full unknowns (m by 3T) as
  // .npy, as `encode` writes for Green coordinates. With Green coordinates a
  // PC2 (vertices only) is decoded by the standard Green deformation: each
  // face vector is the deformed face's normal times its stretch factor.
  const Index m = unknown_count(coords.options.system, cage.V.rows(), cage.F.rows());
  const bool green_vertices =
      green_vertex_only(coords.options.system, m, cage.V.rows(), cage.F.rows(), cages.X.rows());
  if ((cages.X.rows() != m && !green_vertices) || cages.X.cols() % 3 != 0)
    throw InvalidInputError(o.cages + ": " + std::to_string(cages.X.rows()) + " rows per frame, but " +
                            (o.cage.empty() ? dir + "/cage.obj" : o.cage) + " with " + coords_spec +
                            " coordinates has " + std::to_string(m) + " unknowns" +
                            (m > cage.V.rows() ? " (or " + std::to_string(cage.V.rows()) + " cage vertices)" : ""));
  check_weights_shape(coords, mesh.V.rows(), o.mesh, cage.V.rows(), o.cage.empty() ? dir + "/cage.obj" : o.cage);
  // Raised before anything is written: under --strict a warning is an error.
  const EnclosureResult enclosed = enclosure(cage.V, cage.F, mesh.V);
  check_enclosure(warnings, enclosed, o.cage.empty() ? dir + "/cage.obj" : o.cage, o.mesh);
  if (green_vertices)
    warnings.warn(o.cages + " holds cage vertices only: they are decoded by the standard Green deformation "
                  "(face vectors from each deformed cage), not the face vectors encode fitted, so the result "
                  "is not what encode reconstructed (its report's green_vertex_only); decode the encode "
                  "folder's unknowns.npy for that");
  // The encode's coordinate corrections (corrections.json) change the weights: W + S.
  // In an encode folder they come with it; cages copied out of it have lost
  // them (a PC2 cannot say it had any), so --corrections gives them back, and
  // a corrections.json lying beside such a file is not ignored in silence.
  CoordinateCorrections corrections;
  std::string corrections_file;
  if (!o.corrections.empty()) {
    if (folder)
      throw InvalidInputError("--corrections " + o.corrections + ": " + o.cages + " is in an encode folder, whose " +
                              "report.json says which corrections it has (leave --corrections out)");
    corrections = read_corrections_json(o.corrections, mesh.V.rows(), m);
    corrections_file = o.corrections;
  } else if (folder) {
    corrections = folder->corrections;
    corrections_file = dir + "/corrections.json";
  } else if (fs::exists(fs::path(dir) / "corrections.json")) {
    warnings.warn(o.cages + " is decoded without coordinate corrections, but " +
                  (fs::path(dir) / "corrections.json").string() + " lies beside it: if it is the encode's, " +
                  "give --corrections " + (fs::path(dir) / "corrections.json").string() +
                  " (without them the points a cage cannot follow come back as the cage alone moves them)");
  }
  if (coords.weights && coords.weights->rows() != mesh.V.rows())
    throw InvalidInputError(coords_spec + ": " + std::to_string(coords.weights->rows()) + " rows of weights, but " +
                            o.mesh + " has " + std::to_string(mesh.V.rows()) + " vertices");
  if (!corrections.empty() && corrections.points.maxCoeff() >= mesh.V.rows())
    throw InvalidInputError(corrections_file + " corrects point " + std::to_string(corrections.points.maxCoeff()) +
                            ", but " + o.mesh + " has " + std::to_string(mesh.V.rows()) + " vertices");
  FrameDecoder decoder;
  if (coords.weights) {
    Eigen::MatrixXd F = *coords.weights;
    add_corrections(corrections, F);
    decoder = make_frame_decoder(F, cage.V);
  } else {
    decoder = make_frame_decoder(mesh.V, cage.V, cage.F, coords.options, corrections);
  }
  if (!corrections.empty())
    note += fmt::format(" (the coordinates of {} points corrected by {})", corrections.size(), corrections_file);
  if (decoder.points() != mesh.V.rows())
    throw InvalidInputError(coords_spec + ": " + std::to_string(decoder.points()) + " rows of weights, but " +
                            o.mesh + " has " + std::to_string(mesh.V.rows()) + " vertices");
  // Green from the vertices alone: the face vectors of every frame from its deformed cage.
  // Decoded and written a chunk of frames at a time.
  const StreamDecodeResult out =
      decode_to_file(out_path, decoder, frame_unknowns(coords.options.system, m, cage.V, cage.F, cages.X), cages.fps,
                     cages.start_frame, mesh.F, folder ? folder->frame_times : std::vector<double>{}, o.chunk_frames);
  outputs.commit();
  say(global, fmt::format("cager decode\n  {} frames of {} points rebuilt from a {}-vertex cage in {:.0f} ms{}{}\n{}  wrote {}\n",
                          out.frames, out.points, cage.V.rows(), ms_since(start),
                          green_vertices ? " (Green deformation: face vectors from the deformed cages)" : "",
                          note, enclosure_summary(enclosed), o.out));
}

void add_decode_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<DecodeCommandOptions>();
  CLI::App* cmd = app.add_subcommand("decode", "Rebuild the animation from a cage animation");
  cmd->add_option("--mesh", o->mesh, "Reference mesh (OBJ or glTF) the cage animation was encoded against")
      ->required();
  cmd->add_option("--cage", o->cage, "Reference cage (OBJ); by default the cage.obj of the encode folder "
                  "--cages is in (a given one must match it)");
  cmd->add_option("--cages", o->cages, "Cage of every frame: cages.pc2 (vertices; with --coords green the face vectors "
                 "come from each deformed cage, the standard Green deformation), or unknowns.npy (Green: the "
                 "face vectors encode fitted, which rebuild what encode reconstructed). In an encode folder, its "
                 "report.json is checked and a Green encode is decoded from its unknowns.npy")
      ->required();
  cmd->add_option("-o,--out", o->out, "Output: a .pc2, .mdd or .gltf/.glb (morph targets) file, or a folder of OBJ frames "
                 "(a name without an extension, ending in /, or an existing folder)")
      ->required();
  CLI::Option* coords = cmd->add_option("--coords", o->coords, "Coordinates used to encode: mvc, green, harmonic or "
                  "W.npy; by default those of the encode folder --cages is in (report.json), else mvc")
      ->capture_default_str();
  CLI::Option* hc = cmd->add_option("--hc-resolution", o->hc_resolution, "Harmonic coordinates grid resolution")
      ->capture_default_str();
  cmd->add_option("--corrections", o->corrections, "Coordinate corrections (the corrections.json of an encode "
                  "with --correct-linf) for --cages copied out of their encode folder; in the folder they are read "
                  "from it");
  add_chunk_frames_option(*cmd, o->chunk_frames);
  add_global_flags(*cmd, global);
  cmd->callback([o, coords, hc, &global] {
    o->coords_given = coords->count() > 0;
    o->hc_resolution_given = hc->count() > 0;
    run_decode(*o, global);
  });
}

}  // namespace cager::cli
