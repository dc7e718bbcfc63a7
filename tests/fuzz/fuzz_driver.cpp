// Runs every fuzz entry point on a fixed, seeded set of mutations of valid
// files built in code, so that the parsers are fuzzed in every CI build with
// any compiler (libFuzzer needs clang), and replays the committed regression
// inputs (inputs that once crashed a parser, one folder per parser).
//
//   cager_fuzz_driver [inputs per parser, default 2000] [--regression DIR]
//   cager_fuzz_driver --write-seeds DIR
//
// Exits non-zero if a parser throws anything but a cager::Error, if a valid
// seed is rejected, or if no mutation is accepted (a harness that rejects
// everything tests nothing); a crash or a broken invariant aborts.
// --write-seeds writes the seeds as files DIR/<parser>/seed_<k>, the corpus
// tests/fuzz/run_fuzz.sh starts libFuzzer from.

#include <cager/codec/cager_file.hpp>
#include <cager/io/gltf.hpp>
#include <cager/io/mdd.hpp>
#include <cager/io/npy.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>

#include "fuzz/fuzz_common.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

namespace cager::fuzz {
namespace {

using Bytes = std::vector<std::uint8_t>;
using Entry = bool (*)(const std::uint8_t*, std::size_t);

/// Writes a file with one of the library's writers and returns its bytes.
template <typename Write>
Bytes bytes_written_by(Write&& write, const std::string& ext) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("cager_fuzz_seed_" + std::to_string(::getpid()) + ext))
                               .string();
  write(path);
  std::ifstream in(path, std::ios::binary);
  Bytes bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  std::filesystem::remove(path);
  return bytes;
}

Bytes text(const std::string& s) { return Bytes(s.begin(), s.end()); }

/// Small n by 3T values in [-2, 2] with a fixed seed.
Eigen::MatrixXd values(Index n, Index frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Eigen::MatrixXd X(n, 3 * frames);
  for (Index i = 0; i < X.size(); ++i) X.data()[i] = u(rng);
  return X;
}

std::vector<Bytes> obj_seeds() {
  Eigen::MatrixXd V(8, 3);
  V << -1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1;
  Eigen::MatrixXi F(12, 3);
  F << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5,
      0, 4, 7, 0, 7, 3;
  return {bytes_written_by([&](const std::string& p) { write_obj(p, V, F, "cube"); }, ".obj"),
          text("# hand written\nmtllib a.mtl\no thing\nv 0 0 0\nv 1 0 0 1\nv 1 1 0 0.1 0.2 0.3\n"
               "v 0 1 0\r\nvt 0 0\nvn 0 0 1\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4//1 -2//1 -1//1\n"
               "f 1/1 3/1 4/1 # tail\n")};
}

std::vector<Bytes> pc2_seeds() {
  return {bytes_written_by([](const std::string& p) { write_pc2(p, values(5, 3, 1), 2.0, 0.5); },
                           ".pc2"),
          bytes_written_by([](const std::string& p) { write_pc2(p, values(1, 1, 2)); }, ".pc2")};
}

std::vector<Bytes> npy_seeds() {
  Eigen::MatrixXi I(4, 3);
  I << 0, 1, 2, 3, -4, 5, 6, 7, 8, 9, 10, 2147483647;
  return {bytes_written_by([](const std::string& p) { write_npy(p, values(3, 1, 3)); }, ".npy"),
          bytes_written_by([&](const std::string& p) { write_npy(p, I); }, ".npy")};
}

std::vector<Bytes> mdd_seeds() {
  return {bytes_written_by([](const std::string& p) { write_mdd(p, values(4, 3, 4), 24.0, 1.0); },
                           ".mdd"),
          bytes_written_by(
              [](const std::string& p) { write_mdd_with_times(p, values(2, 2, 5), {0.0, 0.3}); },
              ".mdd")};
}

/// Two small archives: MVC with a mesh, Green with face vectors and a point cloud.
std::vector<Bytes> cager_seeds() {
  CagerArchive a;
  a.reference_points = values(6, 1, 6);
  a.reference_faces.resize(2, 3);
  a.reference_faces << 0, 1, 2, 3, 4, 5;
  a.cage_vertices.resize(4, 3);
  a.cage_vertices << 1, 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1;
  a.cage_faces.resize(4, 3);
  a.cage_faces << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;
  a.cages = values(4, 3, 7);
  const std::string mvc = pack_cager(a);
  a.coordinates.system = CoordinateSystem::green;
  a.reference_faces.resize(0, 3);
  a.cages = values(8, 2, 8);
  const std::string green = pack_cager(a, {.bits = 16});
  // row steps (FRAM predictor bit 2): a shift per row
  Eigen::VectorXd influence(8);
  influence << 1, 0.5, 0.25, 1, 1, 0.1, 1, 0;
  const std::string steps = pack_cager(a, {.bits = 10, .influence = influence});
  return {Bytes(mvc.begin(), mvc.end()), Bytes(green.begin(), green.end()), Bytes(steps.begin(), steps.end())};
}

std::vector<Bytes> gltf_seeds() {
  Sequence seq;
  seq.X = values(4, 3, 9);
  Eigen::MatrixXi F(4, 3);
  F << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;
  return {bytes_written_by([&](const std::string& p) { write_gltf(p, seq, F); }, ".glb"),
          bytes_written_by([&](const std::string& p) { write_gltf(p, seq, F); }, ".gltf")};
}

/// One seeded mutation of `seed`: a few byte edits chosen to hit parsers'
/// edge cases (digits, signs, separators, extreme binary values), then maybe
/// a truncation.
Bytes mutate(const Bytes& seed, std::mt19937_64& rng) {
  static constexpr std::uint8_t kInteresting[] = {
      0, 1, 0x7f, 0x80, 0xff, ' ', '\n', '\r', '\t', '#', '-', '+', '.', '/', '0', '9', 'e',
      'n', 'v', 'f', '(', ')', ',', '\'', ':'};
  Bytes b = seed;
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 6);
  for (int e = 0; e < edits && !b.empty(); ++e) {
    switch (rng() % 7) {
      case 0: b[pick(b.size())] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
      case 1: b[pick(b.size())] = kInteresting[pick(sizeof kInteresting)]; break;
      case 2: b[pick(b.size())] = static_cast<std::uint8_t>(rng()); break;
      case 3: {  // an extreme 32-bit value at a 4-byte boundary (counts, floats)
        static constexpr std::uint32_t kWords[] = {0u,          1u,          0x7fffffffu,
                                                   0x80000000u, 0xffffffffu, 0x7f800000u,
                                                   0x7fc00000u, 0x0000807fu, 0x00010000u};
        const std::size_t at = pick(b.size() / 4 + 1) * 4;
        const std::uint32_t w = kWords[pick(std::size(kWords))];
        for (std::size_t k = 0; k < 4 && at + k < b.size(); ++k)
          b[at + k] = static_cast<std::uint8_t>(w >> (8 * k));
        break;
      }
      case 4: b.erase(b.begin() + static_cast<std::ptrdiff_t>(pick(b.size()))); break;
      case 5: {
        const std::size_t at = pick(b.size() + 1);
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), kInteresting[pick(sizeof kInteresting)]);
        break;
      }
      default: {  // duplicate a short run
        const std::size_t from = pick(b.size());
        const std::size_t len = std::min<std::size_t>(1 + pick(16), b.size() - from);
        const Bytes run(b.begin() + static_cast<std::ptrdiff_t>(from),
                        b.begin() + static_cast<std::ptrdiff_t>(from + len));
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(b.size() + 1)), run.begin(), run.end());
        break;
      }
    }
  }
  if (rng() % 4 == 0) b.resize(pick(b.size() + 1));
  return b;
}

struct Parser {
  const char* name;
  Entry entry;
  std::vector<Bytes> (*seeds)();
};

const Parser kParsers[] = {{"obj", fuzz_obj, obj_seeds},       {"pc2", fuzz_pc2, pc2_seeds},
                           {"npy", fuzz_npy, npy_seeds},       {"mdd", fuzz_mdd, mdd_seeds},
                           {"cager", fuzz_cager, cager_seeds}, {"gltf", fuzz_gltf, gltf_seeds}};

Bytes file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Replays every file of `dir`/<parser>/ (sorted, so runs are reproducible);
/// false if a parser throws anything but a cager::Error (a crash aborts).
bool replay(const Parser& parser, const std::filesystem::path& dir, long& replayed) {
  const std::filesystem::path folder = dir / parser.name;
  if (!std::filesystem::is_directory(folder)) return true;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(folder))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const Bytes input = file_bytes(f);
    try {
      parser.entry(input.data(), input.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s threw a non-cager exception: %s\n", parser.name, f.string().c_str(),
                   e.what());
      return false;
    }
    ++replayed;
  }
  return true;
}

/// Runs one parser on its seeds and `count` mutations; false on a failure.
bool run(const char* name, Entry entry, const std::vector<Bytes>& seeds, long count) {
  for (std::size_t s = 0; s < seeds.size(); ++s)
    if (!entry(seeds[s].data(), seeds[s].size())) {
      std::fprintf(stderr, "%s: valid seed %zu rejected\n", name, s);
      return false;
    }
  std::mt19937_64 rng(20120901);  // fixed: the same inputs on every run
  long accepted = 0;
  for (long i = 0; i < count; ++i) {
    const Bytes input = mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
    try {
      accepted += entry(input.data(), input.size()) ? 1 : 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: input %ld threw a non-cager exception: %s\n", name, i, e.what());
      return false;
    }
  }
  std::printf("%s: %ld inputs, %ld accepted, %ld rejected\n", name, count, accepted,
              count - accepted);
  if (accepted == 0 || accepted == count) {
    std::fprintf(stderr, "%s: the mutations are all %s: the harness tests nothing\n", name,
                 accepted == 0 ? "rejected" : "accepted");
    return false;
  }
  return true;
}

}  // namespace
}  // namespace cager::fuzz

int main(int argc, char** argv) {
  using namespace cager::fuzz;
  long count = 2000;
  std::string regression, seeds_out;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--regression" && i + 1 < argc) {
      regression = argv[++i];
    } else if (arg == "--write-seeds" && i + 1 < argc) {
      seeds_out = argv[++i];
    } else {
      char* end = nullptr;
      count = std::strtol(argv[i], &end, 10);
      if (*end != '\0' || count <= 0) {
        std::fprintf(stderr,
                     "usage: %s [inputs per parser > 0] [--regression DIR] | --write-seeds DIR\n",
                     argv[0]);
        return 2;
      }
    }
  }
  if (!seeds_out.empty()) {
    for (const Parser& p : kParsers) {
      const std::filesystem::path folder = std::filesystem::path(seeds_out) / p.name;
      std::filesystem::create_directories(folder);
      const std::vector<Bytes> seeds = p.seeds();
      for (std::size_t k = 0; k < seeds.size(); ++k) {
        std::ofstream out(folder / ("seed_" + std::to_string(k)), std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(seeds[k].data()), static_cast<std::streamsize>(seeds[k].size()));
        if (!out) {
          std::fprintf(stderr, "cannot write %s\n", folder.string().c_str());
          return 1;
        }
      }
    }
    return 0;
  }
  bool ok = true;
  long replayed = 0;
  for (const Parser& p : kParsers) {
    ok &= run(p.name, p.entry, p.seeds(), count);
    if (!regression.empty()) ok &= replay(p, regression, replayed);
  }
  if (!regression.empty()) {
    std::printf("regression inputs replayed: %ld\n", replayed);
    if (replayed == 0) {
      std::fprintf(stderr, "no regression input under %s\n", regression.c_str());
      ok = false;
    }
  }
  return ok ? 0 : 1;
}
