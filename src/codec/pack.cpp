#include <cager/codec/pack.hpp>

#include <cager/codec/decoder.hpp>
#include <cager/errors.hpp>
#include <cager/io/frame_stream.hpp>
#include <cager/timer.hpp>

#include "internal/atomic_file.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace cager {
namespace {

/// The archive of an encoding (its cages unquantised).
CagerArchive make_archive(const EncodeResult& result, IndexMatrixCRef faces, const Mesh& cage,
                          const Sequence& frames, const CoordinatesOptions& coordinates, Index reference_frame) {
  CagerArchive a;
  a.reference_points = frames.frame(reference_frame);
  a.reference_faces = faces;
  a.cage_vertices = cage.V;
  a.cage_faces = cage.F;
  a.coordinates = coordinates;
  a.coordinates.progress = {};  // the archive keeps what the file stores
  a.reference_frame = reference_frame;
  a.cages = result.cages;
  a.corrections = result.corrections;
  a.fps = frames.fps;
  a.start_frame = frames.start_frame;
  return a;
}

/// One quantisation policy (row steps from `influence`, or none when empty)
/// searched or fixed as `bits` says, then packed.
class QuantisationSearch {
 public:
  QuantisationSearch(const EncodeResult& result, const Mesh& cage, const Sequence& frames, Index reference_frame,
                     double l2_limit, double linf_limit)
      : result_(result), cage_(cage), frames_(frames), reference_frame_(reference_frame), l2_limit_(l2_limit),
        linf_limit_(linf_limit) {
    if (!result.corrections.empty()) {
      corrected_ = result.W;
      add_corrections(result.corrections, corrected_);
    }
  }

  bool within_budget(const SequenceMeasures& q) const { return q.l2_mean <= l2_limit_ && q.linf_max <= linf_limit_; }

  PackPlan choose(const CagerArchive& a, const Eigen::VectorXd& influence, int bits) const {
    PackPlan c;
    c.options.influence = influence;
    std::int64_t levels = 0;
    int b = bits;
    if (b == 0) {
      for (b = 6; b <= 24; ++b) {
        c.measures = measure(c.options, b, 0);
        if (within_budget(c.measures) || b == 24) break;
      }
      if (within_budget(c.measures)) levels = fewest_levels(c, b);
    } else {
      c.measures = measure(c.options, b, 0);
    }
    c.options.bits = b;
    c.options.levels = levels;
    const auto t0 = Clock::now();
    c.bytes = pack_cager(a, c.options);
    c.pack_ms = ms_since(t0);
    return c;
  }

 private:
  /// What quantisation adds: the encoding's measures on the cages a decoder sees.
  SequenceMeasures measure(PackOptions& options, int bits, std::int64_t levels) const {
    options.bits = bits;
    options.levels = levels;
    const Eigen::MatrixXd q = quantised_cages(result_.cages, cage_.V.rows(), options);
    // What a decoder rebuilds: W + S when the encode corrected coordinates.
    const Eigen::MatrixXd& F = result_.corrections.empty() ? result_.W : corrected_;
    return measure_sequence(F, q, frames_.X, cage_.V, cage_.F, frames_.frame(reference_frame_));
  }

  /// Bisection on [lo, hi]: lo = 2^(b-1) - 1 misses the budget, hi = 2^b - 1
  /// meets it (c.measures holds its measures, and those of the levels kept).
  std::int64_t fewest_levels(PackPlan& c, int b) const {
    std::int64_t lo = (std::int64_t{1} << (b - 1)) - 1, hi = (std::int64_t{1} << b) - 1;
    for (int step = 0; step < 6 && hi - lo > 1; ++step) {
      const std::int64_t mid = lo + (hi - lo) / 2;
      const SequenceMeasures q = measure(c.options, b, mid);
      if (within_budget(q)) {
        hi = mid;
        c.measures = q;
      } else {
        lo = mid;
      }
    }
    return hi;
  }

  const EncodeResult& result_;
  const Mesh& cage_;
  const Sequence& frames_;
  Index reference_frame_;
  double l2_limit_, linf_limit_;
  Eigen::MatrixXd corrected_;  // W + S (empty without corrections)
};

bool bit_equal(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.rows() == B.rows() && A.cols() == B.cols() &&
         std::equal(A.data(), A.data() + A.size(), B.data(), [](double x, double y) {
           return std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y);
         });
}

/// What differs between the archive read back and the one packed ("" if nothing).
std::string archive_difference(const CagerArchive& back, const CagerArchive& a, const PackOptions& options) {
  if (!bit_equal(back.reference_points, a.reference_points)) return "reference points differ";
  if (back.reference_faces != a.reference_faces) return "mesh triangles differ";
  if (!bit_equal(back.cage_vertices, a.cage_vertices) || back.cage_faces != a.cage_faces) return "cage differs";
  if (back.coordinates.system != a.coordinates.system || back.coordinates.harmonic.resolution != a.coordinates.harmonic.resolution ||
      back.reference_frame != a.reference_frame || back.fps != a.fps || back.start_frame != a.start_frame)
    return "parameters differ";
  if (!bit_equal(back.cages, quantised_cages(a.cages, a.cage_vertices.rows(), options)))
    return "cage frames differ from their quantisation";
  const CoordinateCorrections &x = back.corrections, &y = a.corrections;
  if (x.points != y.points || x.offsets != y.offsets || x.columns != y.columns ||
      !std::equal(x.values.data(), x.values.data() + x.values.size(), y.values.data(), y.values.data() + y.values.size(),
                  [](float u, float v) { return std::bit_cast<std::uint32_t>(u) == std::bit_cast<std::uint32_t>(v); }))
    return "coordinate corrections differ";
  return {};
}

std::string format(const char* pattern, double a, double b, double c, double d) {
  char text[256];
  std::snprintf(text, sizeof text, pattern, a, b, c, d);
  return text;
}

}  // namespace

PackPlan plan_pack(const EncodeResult& result, IndexMatrixCRef faces, const Mesh& cage, const Sequence& frames,
                   const CoordinatesOptions& coordinates, Index reference_frame, const PackPlanOptions& options) {
  if (!(options.max_l2_increase >= 0) || !(options.max_linf_increase >= 0))
    throw InvalidInputError("plan_pack: the budgets (max_l2_increase, max_linf_increase) must be >= 0");
  CagerArchive a = make_archive(result, faces, cage, frames, coordinates, reference_frame);
  const double l2 = result.measures.l2_mean, linf = result.measures.linf_max;
  const QuantisationSearch search(result, cage, frames, reference_frame, (1.0 + options.max_l2_increase) * l2,
                                  (1.0 + options.max_linf_increase) * linf);
  PackPlan best = search.choose(a, result.W.colwise().norm().transpose(), options.bits);
  {
    PackPlan uniform = search.choose(a, Eigen::VectorXd(), options.bits);
    const bool a_ok = search.within_budget(best.measures), b_ok = search.within_budget(uniform.measures);
    if ((b_ok && !a_ok) || (a_ok == b_ok && (a_ok ? uniform.bytes.size() < best.bytes.size()
                                                  : uniform.measures.l2_mean < best.measures.l2_mean)))
      best = std::move(uniform);
  }
  best.archive = std::move(a);
  best.searched = options.bits == 0;
  best.encode_l2_mean = l2;
  best.encode_linf_max = linf;
  best.budget = options;
  best.within_budget = search.within_budget(best.measures);
  return best;
}

std::string pack_budget_warning(const PackPlan& plan) {
  if (!plan.searched || plan.within_budget) return {};
  const double l2 = plan.l2_mean_increase(), linf = plan.linf_max_increase();
  std::string over;
  if (l2 > plan.budget.max_l2_increase)
    over = format("%.2f%% to the mean L2 of the fit (%.3e of the diagonal, %.3e quantised), over its %.4g%% budget",
                  100.0 * l2, plan.encode_l2_mean, plan.measures.l2_mean, 100.0 * plan.budget.max_l2_increase);
  if (linf > plan.budget.max_linf_increase)
    over += (over.empty() ? "" : ", and ") +
            format("%.2f%% to the max Linf of the fit (%.3e of the diagonal, %.3e quantised), over its %.4g%% budget",
                   100.0 * linf, plan.encode_linf_max, plan.measures.linf_max, 100.0 * plan.budget.max_linf_increase);
  return "--pack: quantisation at " + std::to_string(plan.options.bits) + " bits, the most, adds " + over +
         "; the file keeps that error";
}

PackVerification write_verified_pack(const std::string& path, const PackPlan& plan, const Sequence& frames) {
  const std::unique_ptr<FrameSource> source = sequence_frame_source(frames, "the packed frames");
  return write_verified_pack(path, plan, *source, frames.frames());
}

PackVerification write_verified_pack(const std::string& path, const PackPlan& plan, FrameSource& frames,
                                     Index chunk) {
  const CagerArchive& a = plan.archive;
  const SequenceMeasures& m = plan.measures;
  if (frames.points() != a.reference_points.rows() || frames.frames() != a.cages.cols() / 3)
    throw InvalidInputError(path + ": " + frames.name() + " has " + std::to_string(frames.points()) + " points and " +
                            std::to_string(frames.frames()) + " frames, the pack " +
                            std::to_string(a.reference_points.rows()) + " and " + std::to_string(a.cages.cols() / 3));
  internal::write_file_atomic(path, plan.bytes);
  // What a player does with the file alone, from the disk: parse it, compute
  // the coordinates, rebuild every frame; and the error of what it rebuilds.
  // The file is kept only if it gives back what was packed.
  auto reject = [&](const std::string& what) {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
    throw Error(path + ": the packed file does not read back as written (" + what + "); removed it");
  };
  PackVerification v;
  auto t1 = Clock::now();
  CagerArchive back;
  try {
    back = read_cager_file(path);
  } catch (const FormatError& e) {
    reject(e.what());  // a file this program cannot read is not left behind
  }
  v.unpack_ms = ms_since(t1);
  if (const std::string difference = archive_difference(back, a, plan.options); !difference.empty())
    reject(difference);
  t1 = Clock::now();
  const FrameDecoder decoder =
      make_frame_decoder(back.reference_points, back.cage_vertices, back.cage_faces, back.coordinates, back.corrections);
  v.decode_coordinates_ms = ms_since(t1);
  const Index T = back.cages.cols() / 3;
  // Frame by frame, a chunk at a time: the precision chosen once over all
  // the frames, so the measures do not depend on the chunk.
  const bool float64 = decodes_in_float64(decoder, back.cages);
  Eigen::MatrixXd original;
  frames.read(a.reference_frame, 1, original);
  const double diag = bounding_box_diagonal(original);
  if (chunk <= 0) chunk = std::max<Index>(T, 1);
  for (Index first = 0; first < T; first += chunk) {
    const Index count = std::min(chunk, T - first);
    t1 = Clock::now();
    const Eigen::MatrixXd decoded = decode_frames(decoder, back.cages.middleCols(3 * first, 3 * count), float64);
    v.decode_frames_ms += ms_since(t1);
    frames.read(first, count, original);
    for (Index k = 0; k < count; ++k) {
      const Eigen::VectorXd e = (decoded.middleCols(3 * k, 3) - original.middleCols(3 * k, 3)).rowwise().norm();
      v.l2_mean_decoded += std::sqrt(e.squaredNorm() / static_cast<double>(e.size())) / diag;
      v.linf_max_decoded = std::max(v.linf_max_decoded, e.maxCoeff() / diag);
    }
  }
  v.l2_mean_decoded /= static_cast<double>(T);
  // The decoder rebuilds the points in float32 within 1e-4 of the cage's
  // diagonal (decoder.hpp); beyond that, what it rebuilds is not what was measured.
  const double slack = decoder.tolerance / (diag > 0 ? diag : 1.0);
  if (!(v.l2_mean_decoded <= m.l2_mean + slack) || !(v.linf_max_decoded <= m.linf_max + slack))
    reject(format("decoded frames: L2 mean %.3e, Linf max %.3e against the %.3e and %.3e measured",
                  v.l2_mean_decoded, v.linf_max_decoded, m.l2_mean, m.linf_max));
  v.verify_ms = ms_since(t1) + v.decode_coordinates_ms + v.unpack_ms;
  return v;
}

}  // namespace cager
