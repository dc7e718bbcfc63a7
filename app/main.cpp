// cager command line. Parsing only: every subcommand's work is in its own file.

#include "commands.hpp"

#include <cager/errors.hpp>
#include <cager/process_memory.hpp>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  cager::tune_process_memory(argv);  // huge pages, memory kept between stages
  CLI::App app{
      "cager: cage-based reverse engineering of animated 3D shapes.\n"
      "Turns an animated mesh (same points, every frame) into one cage per frame\n"
      "that drives the shape through cage coordinates (Thiery, Tierny, Boubekeur 2012)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cager 0.1.0");
  cager::cli::GlobalOptions global;
  cager::cli::add_encode_command(app, global);
  cager::cli::add_decode_command(app, global);
  cager::cli::add_demo_command(app, global);
  cager::cli::add_bench_command(app, global);
  cager::cli::add_batch_command(app, global);
  cager::cli::add_codec_commands(app, global);
  cager::cli::add_coords_command(app, global);
  cager::cli::add_spectra_command(app, global);
#ifdef CAGER_WITH_CAGEGEN
  cager::cli::add_cage_command(app, global);
#endif
  cager::cli::add_compare_command(app, global);
  cager::cli::add_report_command(app, global);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cager::Error& e) {
    std::fprintf(stderr, "cager: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cager: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
