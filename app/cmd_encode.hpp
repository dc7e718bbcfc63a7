#pragma once

#include "cli_common.hpp"

#include <cager/codec/cager_file.hpp>
#include <cager/codec/pack.hpp>
#include <cager/io/sequence_io.hpp>
#include <cager/pipeline.hpp>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>

namespace cager::cli {

struct EncodeCommandOptions {
  std::string mesh, frames, cage, out;
  std::string coords = "mvc";
  int hc_resolution = CoordinatesOptions{}.harmonic.resolution;
  std::string solver = "maxvol";
  Index reference = 0;
  Index rows = 0;  ///< rectangular maxvol rows (0: 2m)
  std::string reg = "spectral";
  std::optional<Index> spectrum = std::nullopt;  ///< unset: default_spectrum(unknowns)
  double spectrum_tau = InversionOptions{}.spectrum_tau;
  double lambda = InversionOptions{}.lambda;
  double mu = InversionOptions{}.mu;
  std::string term = "laplacian";  ///< a TermKind name or a D.npy path
  std::string target;              ///< d.npy for a user term
  Index term_neighbours = LocalRigidOptions{}.neighbours;  ///< rotated / rigid terms
  double delta = MaxVolOptions{}.delta;
  int lawson_iterations = LawsonOptions{}.iterations;  ///< --solver lawson
  double lawson_exponent = LawsonOptions{}.exponent;
  std::string lawson_norm = to_string(LawsonOptions{}.frame_norm);
  double lawson_budget = LawsonOptions{}.rms_budget;
  bool enclose = false;                            ///< move each frame's cage to enclose its points
  double enclose_margin = EncloseOptions{}.margin;  ///< fraction of the diagonal
  int enclose_rounds = EncloseOptions{}.rounds;
  bool untangle = false;                           ///< move each frame's cage until it is valid
  int untangle_rounds = UntangleOptions{}.rounds;
  double untangle_stiffness = UntangleOptions{}.stiffness;
  double untangle_max_change = UntangleOptions{}.max_change;
  /// Correct the coordinates of points above this worst error (0: off;
  /// unset: kDefaultCorrectLinf, or off with --measures none).
  std::optional<double> correct_linf = std::nullopt;
  Index correct_nonzeros = CorrectionOptions{}.max_nonzeros;
  Index correct_points = CorrectionOptions{}.max_points;
  int correct_rounds = CorrectionOptions{}.rounds;
  double correct_radius = CorrectionOptions{}.radius;
  std::string pack;  ///< also write a .cager file here
  std::string gltf;  ///< also write the cage animation as a morph-target glTF here
  double fps = SequenceReadOptions{}.gltf_fps;  ///< baking rate of glTF --frames
  Index cage_vertices = 400;  ///< with cage = "auto": target vertices of the generated cage
  /// With cage = "auto": the plain automatic cage, not caging by example.
  bool cage_no_example = false;
  int cage_example_iterations = 6;  ///< with cage = "auto": rounds of caging by example
  /// With cage = "auto", at most one (0: off): the smallest cage reaching this
  /// Linf max or mean L2 (fractions of the diagonal), or the most accurate
  /// one packing within these bytes; the search starts at cage_vertices.
  double target_linf = 0, target_l2 = 0, max_bytes = 0;
  Index min_cage_vertices = 50, max_cage_vertices = 2000;  ///< range of the search
  int size_trials = 8;                                     ///< sizes tried at most
  /// --pack's quantisation: --bits (0: searched), --pack-l2-budget, --pack-linf-budget.
  PackPlanOptions pack_plan;
  /// Noise study: displace every input point by up to noise x diagonal (0: off).
  double noise = 0.0;
  unsigned seed = 1;  ///< seed of the noise
  bool report = false;  ///< also write OUT/report.html (cager report)
  /// Frames read, encoded and written at a time (0: the whole sequence in
  /// memory). --cage auto, --noise, --pack, --gltf and --report read the
  /// whole sequence whatever this is.
  Index chunk_frames = kDefaultChunkFrames;
  /// all, errors (no per-frame validity) or none.
  std::string measures = "all";
};

/// Builds the library options from the command's (parses names, reads .npy terms).
EncodeOptions make_encode_options(const EncodeCommandOptions& o, Index cage_vertices,
                                  Index cage_faces, ProgressCallback progress);

/// The "noise" object of a report: measures of an encode of noisy input
/// against the noisy input (as encoded) and against the clean input.
nlohmann::json noise_report(const EncodeResult& result, const Sequence& clean, const Mesh& cage,
                            double sigma, unsigned seed, Index reference);

/// The knobs of the fit that encode and compare share (--rows, --reference,
/// --delta, the regularization's --spectrum, --spectrum-tau, --lambda, --mu,
/// --term, --target, and the noise study's --noise, --seed).
void add_fit_options(CLI::App& cmd, EncodeCommandOptions& o);

/// Runs `cager encode`: reads, encodes, writes OUT/cage.obj, OUT/cages.pc2,
/// OUT/report.json (and OUT/unknowns.npy when m > #V). Returns the report.
nlohmann::json run_encode(const EncodeCommandOptions& o, const GlobalOptions& global);

}  // namespace cager::cli
