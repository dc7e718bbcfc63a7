// A long, dense capture for the streaming benchmark, made from a real one:
// the mesh is subdivided (each triangle into four, midpoints on the edges)
// until it has at least --points vertices, then cut to exactly that many
// (the faces whose corners all survive are kept), and its frames are the
// source's, looped and blended: frame t is the linear blend of source frames
// floor(s) and floor(s) + 1 (mod T) at s = t * --speed, so no two frames
// repeat. Frames are made and written one chunk at a time: the output may be
// far larger than memory.
//
//   make_long_sequence --mesh horse/reference.obj --frames horse/animation.pc2 \
//       --points 100000 --count 10000 -o /tmp/long     # writes long/reference.obj, long/animation.pc2
//   make_long_sequence --read long/animation.pc2       # time reading it through cager's reader
//
// The cage of the source still encloses the result (midpoints of the
// surface's edges lie on or inside the surface), so the source's cage.obj is
// copied beside them when it exists.

#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/io/obj.hpp>
#include <cager/mesh.hpp>
#include <cager/timer.hpp>

#include <Eigen/Sparse>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace {

using cager::Index;

struct Subdivision {
  Eigen::SparseMatrix<double> S;  ///< new points = S * old points
  Eigen::MatrixXi F;
};

/// One 1-to-4 midpoint subdivision of (n points, F).
Subdivision subdivide(Index n, const Eigen::MatrixXi& F) {
  std::map<std::pair<int, int>, int> midpoint;
  std::vector<Eigen::Triplet<double>> t;
  for (Index i = 0; i < n; ++i) t.emplace_back(static_cast<int>(i), static_cast<int>(i), 1.0);
  int next = static_cast<int>(n);
  auto mid = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto [it, added] = midpoint.emplace(std::pair<int, int>(key.first, key.second), next);
    if (added) {
      t.emplace_back(next, a, 0.5);
      t.emplace_back(next, b, 0.5);
      ++next;
    }
    return it->second;
  };
  Subdivision s;
  s.F.resize(4 * F.rows(), 3);
  for (Index f = 0; f < F.rows(); ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    s.F.row(4 * f) << a, ab, ca;
    s.F.row(4 * f + 1) << ab, b, bc;
    s.F.row(4 * f + 2) << ca, bc, c;
    s.F.row(4 * f + 3) << ab, bc, ca;
  }
  s.S.resize(next, n);
  s.S.setFromTriplets(t.begin(), t.end());
  return s;
}

struct Args {
  std::string mesh, frames, out, read;
  Index points = 100000, count = 10000, chunk = 64;
  double speed = 0.37;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw cager::InvalidInputError(k + " needs a value");
      return argv[++i];
    };
    if (k == "--mesh") a.mesh = value();
    else if (k == "--frames") a.frames = value();
    else if (k == "-o" || k == "--out") a.out = value();
    else if (k == "--read") a.read = value();
    else if (k == "--points") a.points = std::stol(value());
    else if (k == "--count") a.count = std::stol(value());
    else if (k == "--chunk") a.chunk = std::stol(value());
    else if (k == "--speed") a.speed = std::stod(value());
    else throw cager::InvalidInputError("unknown argument " + k);
  }
  if (a.read.empty() && (a.mesh.empty() || a.frames.empty() || a.out.empty()))
    throw cager::InvalidInputError("usage: make_long_sequence --mesh OBJ --frames ANIM -o DIR [--points N] [--count T] "
                                   "[--speed S] | --read ANIM");
  if (a.points < 4 || a.count < 1 || a.chunk < 1) throw cager::InvalidInputError("--points, --count and --chunk must be positive");
  return a;
}

/// Reads every frame through cager's frame source, chunk by chunk: what an
/// encode's input costs at the least.
void time_read(const Args& a) {
  const auto start = cager::Clock::now();
  auto source = cager::open_frame_source(a.read);
  Eigen::MatrixXd chunk;
  double checksum = 0;
  for (Index t = 0; t < source->frames(); t += a.chunk) {
    source->read(t, std::min(a.chunk, source->frames() - t), chunk);
    checksum += chunk(0, 0);
  }
  const double s = cager::seconds_since(start);
  const double bytes = 12.0 * static_cast<double>(source->points()) * static_cast<double>(source->frames());
  std::printf("{\"read_seconds\": %.3f, \"points\": %ld, \"frames\": %ld, \"bytes\": %.0f, \"gb_per_s\": %.3f, "
              "\"checksum\": %.6g}\n",
              s, static_cast<long>(source->points()), static_cast<long>(source->frames()), bytes, bytes / s / 1e9,
              checksum);
}

void make(const Args& a) {
  namespace fs = std::filesystem;
  const cager::Mesh mesh = cager::read_obj(a.mesh);
  auto source = cager::open_frame_source(a.frames);
  if (source->points() != mesh.V.rows())
    throw cager::InvalidInputError(a.frames + " has " + std::to_string(source->points()) + " points, " + a.mesh +
                                   " has " + std::to_string(mesh.V.rows()));
  // Subdivide until there are enough points; the composed map takes the
  // source's points to the new ones.
  Eigen::SparseMatrix<double> S(mesh.V.rows(), mesh.V.rows());
  S.setIdentity();
  Eigen::MatrixXi F = mesh.F;
  while (S.rows() < a.points) {
    const Subdivision s = subdivide(S.rows(), F);
    S = (s.S * S).pruned();
    F = s.F;
  }
  Eigen::SparseMatrix<double> keep = S.topRows(a.points);
  std::vector<Index> faces;
  for (Index f = 0; f < F.rows(); ++f)
    if (F.row(f).maxCoeff() < a.points) faces.push_back(f);
  Eigen::MatrixXi kept(static_cast<Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) kept.row(static_cast<Index>(i)) = F.row(faces[i]);

  fs::create_directories(a.out);
  Eigen::MatrixXd all;
  source->read(0, source->frames(), all);  // the source is small: a few MB
  const Index T = source->frames();
  cager::write_obj(a.out + "/reference.obj", keep * all.leftCols(3), kept);
  const fs::path cage = fs::path(a.mesh).parent_path() / "cage.obj";
  if (fs::exists(cage)) fs::copy_file(cage, fs::path(a.out) / "cage.obj", fs::copy_options::overwrite_existing);

  auto sink = cager::open_frame_sink(a.out + "/animation.pc2",
                                     {.points = a.points, .frames = a.count, .fps = source->fps(), .start_frame = 0.0},
                                     kept);
  const auto start = cager::Clock::now();
  Eigen::MatrixXd src(mesh.V.rows(), 3), chunk;
  for (Index t0 = 0; t0 < a.count; t0 += a.chunk) {
    const Index k = std::min(a.chunk, a.count - t0);
    chunk.resize(a.points, 3 * k);
    for (Index j = 0; j < k; ++j) {
      const double s = static_cast<double>(t0 + j) * a.speed;
      const Index f0 = static_cast<Index>(s) % T, f1 = (f0 + 1) % T;
      const double w = s - static_cast<double>(static_cast<Index>(s));
      src = (1.0 - w) * all.middleCols(3 * f0, 3) + w * all.middleCols(3 * f1, 3);
      chunk.middleCols(3 * j, 3) = keep * src;
    }
    sink->write(chunk);
    if ((t0 / a.chunk) % 16 == 0)
      std::fprintf(stderr, "\rmake_long_sequence: %ld / %ld frames", static_cast<long>(t0 + k), static_cast<long>(a.count));
  }
  sink->commit();
  std::fprintf(stderr, "\rmake_long_sequence: %ld frames of %ld points in %.1f s\n", static_cast<long>(a.count),
               static_cast<long>(a.points), cager::seconds_since(start));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args a = parse(argc, argv);
    if (!a.read.empty()) time_read(a);
    else make(a);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_long_sequence: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
