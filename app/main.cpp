// cager command line. Parsing only: every subcommand's work is in its own file.

#include "commands.hpp"

#include <cager/errors.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>

#include <malloc.h>
#include <unistd.h>

namespace {

/// Fresh memory is expensive on virtual machines: a page fault for every
/// 4 KiB, at 10 to 20 us apiece under some hypervisors (about 4 ms per MiB on
/// the benchmark machine, a third of the whole encode of horse-gallop), and
/// the pipeline allocates matrices of tens of MiB stage after stage. Two
/// process settings, so they belong to the program, not to the library:
/// - glibc's transparent huge pages for malloc (tunable glibc.malloc.hugetlb,
///   read only at start-up, so the program re-executes itself once with it
///   set, unless GLIBC_TUNABLES is already the user's): one fault per 2 MiB;
/// - mmap and trim thresholds at their maximum, so that blocks freed by one
///   stage are reused by the next instead of going back to the system.
void tune_memory(char** argv) {
  if (std::getenv("GLIBC_TUNABLES") == nullptr && ::access("/proc/self/exe", X_OK) == 0) {
    ::setenv("GLIBC_TUNABLES", "glibc.malloc.hugetlb=1", 1);
    ::execv("/proc/self/exe", argv);  // returns only on failure: carry on as we are
  }
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace

int main(int argc, char** argv) {
  tune_memory(argv);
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
