#include "cmd_encode.hpp"
#include "commands.hpp"

#include <cager/demo.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include <fmt/core.h>

#include <filesystem>
#include <memory>

namespace cager::cli {

struct DemoCommandOptions {
  std::string out = "cager-demo";
  Index frames = DemoOptions{}.frames;
  Index resolution = DemoOptions{}.resolution;
};

/// Builds the demo scene, writes it as ordinary input files, then runs the
/// same encode (and a decode) a user would: the demo exercises the real path.
void run_demo(const DemoCommandOptions& o, const GlobalOptions& global) {
  apply_threads(global);
  const DemoScene scene = make_demo_scene({.frames = o.frames, .resolution = o.resolution});
  make_directory(o.out);
  const std::string input = o.out + "/input";
  make_directory(input);
  write_obj(input + "/bar.obj", scene.shape.V, scene.shape.F, "cager demo: reference shape");
  write_obj(input + "/cage.obj", scene.cage.V, scene.cage.F, "cager demo: reference cage");
  write_pc2(input + "/bar.pc2", scene.sequence.X, 0.0, 1.0);
  say(global, fmt::format("cager demo: a bar of {} points bending, twisting and stretching over {} frames,\n"
                          "inside a box cage of {} vertices\n",
                          scene.shape.V.rows(), scene.sequence.frames(), scene.cage.V.rows()));

  EncodeCommandOptions e;
  e.mesh = input + "/bar.obj";
  e.frames = input + "/bar.pc2";
  e.cage = input + "/cage.obj";
  e.out = o.out + "/encoded";
  run_encode(e, global);

  // Decode back through the library (what `cager decode` does) and compare.
  const Sequence cages = read_pc2(e.out + "/cages.pc2");
  const Eigen::MatrixXd rebuilt = decode(scene.shape.V, scene.cage.V, scene.cage.F, cages.X);
  write_pc2(o.out + "/decoded.pc2", rebuilt, 0.0, 1.0);
  const double diag = bounding_box_diagonal(scene.shape.V);
  const double err = (rebuilt - scene.sequence.X).cwiseAbs().maxCoeff() / diag;
  say(global, fmt::format("  decoded {} frames; max coordinate error {:.3e} of the diagonal\n"
                          "outputs in {}:\n"
                          "  input/bar.obj, input/bar.pc2, input/cage.obj   the demo's own inputs\n"
                          "  encoded/cage.obj, encoded/cages.pc2            the cage animation\n"
                          "  encoded/report.json                            every measure\n"
                          "  decoded.pc2                                    the bar rebuilt from the cages\n"
                          "Load input/bar.obj in Blender with a Mesh Cache modifier on decoded.pc2 to watch it.\n",
                          rebuilt.cols() / 3, err, std::filesystem::absolute(o.out).string()));
}

void add_demo_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<DemoCommandOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Run encode and decode on a built-in animated shape (no files needed)");
  cmd->add_option("-o,--out", o->out, "Output directory")->capture_default_str();
  cmd->add_option("--frames", o->frames, "Frames")->capture_default_str()->check(positive_number());
  cmd->add_option("--resolution", o->resolution, "Vertices along the bar")->capture_default_str()->check(CLI::Range(4, 400));
  add_global_flags(*cmd, global);
  cmd->callback([o, &global] { run_demo(*o, global); });
}

}  // namespace cager::cli
