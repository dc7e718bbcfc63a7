#include "codec/frame_codec.hpp"

#include "codec/prediction.hpp"

#include <cager/errors.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace cager::internal {
namespace {

constexpr std::uint8_t kPredictSecondOrder = 1;
constexpr std::uint8_t kPredictNeighbours = 2;
constexpr std::uint8_t kRowSteps = 4;  // per-row step shifts follow the block parameters
constexpr std::uint8_t kPredictorCount = 8;
constexpr int kMaxRowShift = 16;  // a row's step is at most 2^16 times its block's

QuantBlock make_block(const Eigen::MatrixXd& cages, Index begin, Index end, std::int64_t levels) {
  QuantBlock b;
  b.begin = begin;
  b.end = end;
  if (end <= begin || cages.cols() == 0) return b;
  double range = 0;
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (Index t = 0; 3 * t < cages.cols(); ++t) {
      const auto column = cages.col(3 * t + k).segment(begin, end - begin);
      lo = std::min(lo, column.minCoeff());
      hi = std::max(hi, column.maxCoeff());
    }
    b.lo[k] = lo;
    range = std::max(range, hi - lo);
  }
  b.step = range > 0 ? range / static_cast<double>(levels) : 1.0;
  if (!std::isfinite(b.step) || b.step <= 0)
    throw InvalidInputError("cages: range too large to quantise");
  return b;
}

/// `levels` intervals per block: at most max_level(bits), 0 for that many.
std::int64_t interval_count(int bits, std::int64_t levels) { return levels > 0 ? levels : max_level(bits); }

std::vector<QuantBlock> make_blocks(const Eigen::MatrixXd& cages, Index split, int bits, std::int64_t levels) {
  const std::int64_t n = interval_count(bits, levels);
  return {make_block(cages, 0, std::min(split, cages.rows()), n),
          make_block(cages, std::min(split, cages.rows()), cages.rows(), n)};
}

/// Step of row j: its block's step times 2^shift(j) (shifts empty: all 0).
double row_step(const QuantBlock& b, const std::vector<int>& shifts, Index j) {
  return shifts.empty() ? b.step : std::ldexp(b.step, shifts[static_cast<std::size_t>(j)]);
}

/// Quantised levels, laid out [axis][frame][row].
std::vector<std::int32_t> quantise(const Eigen::MatrixXd& cages, const std::vector<QuantBlock>& blocks,
                                   int bits, const std::vector<int>& shifts) {
  const Index m = cages.rows(), T = cages.cols() / 3;
  std::vector<std::int32_t> q(static_cast<std::size_t>(m * T * 3));
  for (const QuantBlock& b : blocks)
    for (int k = 0; k < 3; ++k)
      for (Index t = 0; t < T; ++t)
        for (Index j = b.begin; j < b.end; ++j) {
          const double level = std::round((cages(j, 3 * t + k) - b.lo[k]) / row_step(b, shifts, j));
          q[static_cast<std::size_t>((k * T + t) * m + j)] =
              static_cast<std::int32_t>(std::clamp(level, 0.0, static_cast<double>(max_level(bits))));
        }
  return q;
}

Eigen::MatrixXd dequantise(const std::vector<std::int32_t>& q, Index m, Index T,
                           const std::vector<QuantBlock>& blocks, const std::vector<int>& shifts) {
  Eigen::MatrixXd cages(m, 3 * T);
  for (const QuantBlock& b : blocks)
    for (int k = 0; k < 3; ++k)
      for (Index t = 0; t < T; ++t)
        for (Index j = b.begin; j < b.end; ++j)
          cages(j, 3 * t + k) =
              b.lo[k] + static_cast<double>(q[static_cast<std::size_t>((k * T + t) * m + j)]) * row_step(b, shifts, j);
  return cages;
}

/// The prediction shared by encoder and decoder. `q` holds every level of
/// frames before t and of rows before j in frame t (same axis). With row
/// steps, a level of row u counts 2^(shift(u) - shift(j)) levels of row j.
class Predictor {
 public:
  Predictor(std::uint8_t kind, Index m, const EarlierNeighbours& nbrs, const std::vector<int>& shifts)
      : second_(kind & kPredictSecondOrder), spatial_(kind & kPredictNeighbours), m_(m), nbrs_(nbrs),
        shifts_(shifts) {}

  /// `axis` points at the [frame][row] levels of one axis.
  std::int64_t operator()(const std::int32_t* axis, Index t, Index j) const {
    const auto row = static_cast<std::size_t>(j);
    const std::uint32_t begin = nbrs_.begin(row), end = nbrs_.end(row);
    const bool spatial = spatial_ && begin != end;
    const std::int64_t count = end - begin;
    if (t == 0) {
      if (spatial) {
        std::int64_t s = 0;
        for (std::uint32_t k = begin; k < end; ++k) s += axis[nbrs_.list[k]] * scale(nbrs_.list[k]);
        return round_div<std::int64_t>(s, count * scale(j));
      }
      return j > 0 ? round_div<std::int64_t>(axis[j - 1] * scale(j - 1), scale(j)) : 0;
    }
    std::int64_t p = temporal(axis, t, j);
    if (spatial) {
      std::int64_t s = 0;
      for (std::uint32_t k = begin; k < end; ++k) {
        const Index u = nbrs_.list[k];
        s += (axis[t * m_ + u] - temporal(axis, t, u)) * scale(u);
      }
      p += round_div<std::int64_t>(s, count * scale(j));
    }
    return p;
  }

 private:
  std::int64_t temporal(const std::int32_t* axis, Index t, Index j) const {
    const std::int64_t a = axis[(t - 1) * m_ + j];
    if (!second_ || t == 1) return a;
    return 2 * a - axis[(t - 2) * m_ + j];
  }
  std::int64_t scale(Index j) const {
    return shifts_.empty() ? 1 : std::int64_t{1} << shifts_[static_cast<std::size_t>(j)];
  }
  bool second_, spatial_;
  Index m_;
  const EarlierNeighbours& nbrs_;
  const std::vector<int>& shifts_;
};

/// Residuals as `planes` byte planes (least significant first), so zstd sees
/// the mostly-zero high bytes as long runs.
std::string residual_planes(const std::vector<std::int32_t>& q, Index m, Index T, std::uint8_t kind,
                            const EarlierNeighbours& nbrs, const std::vector<int>& shifts, int& planes) {
  const Predictor predict(kind, m, nbrs, shifts);
  std::vector<std::uint32_t> z(q.size());
  for (int k = 0; k < 3; ++k) {
    const std::int32_t* axis = q.data() + static_cast<std::size_t>(k * T * m);
    for (Index t = 0; t < T; ++t)
      for (Index j = 0; j < m; ++j) {
        const std::size_t i = static_cast<std::size_t>((k * T + t) * m + j);
        z[i] = static_cast<std::uint32_t>(zigzag(q[i] - predict(axis, t, j)));
      }
  }
  return to_planes(z, planes);
}

/// Row steps from the influence of each row (PackOptions::influence): the
/// mean squared error a row's quantisation adds to the points grows as its
/// influence squared times its step squared, so for the fewest bits at a
/// given error the step goes as 1 / influence (rounded to a power of two,
/// relative to the most influential row of its block). Empty: no row steps.
std::vector<int> row_shifts(const Eigen::VectorXd& influence, Index split) {
  if (influence.size() == 0) return {};
  const Index m = influence.size();
  std::vector<int> shifts(static_cast<std::size_t>(m), 0);
  bool any = false;
  for (const auto& [begin, end] : {std::pair<Index, Index>{0, std::min(split, m)}, {std::min(split, m), m}}) {
    if (end <= begin) continue;
    const double top = influence.segment(begin, end - begin).maxCoeff();
    if (!(top > 0)) continue;
    for (Index j = begin; j < end; ++j) {
      const double w = influence(j);
      const int s = w > 0 ? static_cast<int>(std::lround(std::log2(top / w))) : kMaxRowShift;
      shifts[static_cast<std::size_t>(j)] = std::clamp(s, 0, kMaxRowShift);
      any = any || shifts[static_cast<std::size_t>(j)] > 0;
    }
  }
  if (!any) return {};
  return shifts;
}

}  // namespace

std::string encode_frame_section(const Eigen::MatrixXd& cages, Index split, const Eigen::MatrixXi& CF,
                                 const PackOptions& options) {
  const Index m = cages.rows(), T = cages.cols() / 3;
  const int bits = options.bits;
  const std::vector<QuantBlock> blocks = make_blocks(cages, split, bits, options.levels);
  const std::vector<int> shifts = row_shifts(options.influence, split);
  const std::vector<std::int32_t> q = quantise(cages, blocks, bits, shifts);
  const EarlierNeighbours nbrs = earlier_neighbours(m, CF);

  std::string best;
  std::uint8_t best_kind = 0;
  int best_planes = 1;
  const std::uint8_t steps = shifts.empty() ? 0 : kRowSteps;
  for (std::uint8_t kind = 0; kind < kRowSteps; ++kind) {
    int planes = 1;
    std::string coded =
        zstd_compress(residual_planes(q, m, T, kind | steps, nbrs, shifts, planes), options.zstd_level);
    if (best.empty() || coded.size() < best.size()) {
      best = std::move(coded);
      best_kind = kind | steps;
      best_planes = planes;
    }
  }
  ByteWriter out;
  out.u32(static_cast<std::uint32_t>(m));
  out.u32(static_cast<std::uint32_t>(T));
  out.u8(static_cast<std::uint8_t>(bits));
  out.u8(best_kind);
  out.u8(static_cast<std::uint8_t>(best_planes));
  out.u8(0);
  for (const QuantBlock& b : blocks) {
    for (double lo : b.lo) out.f64(lo);
    out.f64(b.step);
  }
  for (int shift : shifts) out.u8(static_cast<std::uint8_t>(shift));
  out.bytes(best);
  return std::move(out.str());
}

DecodedFrames decode_frame_section(std::string_view bytes, Index split, Index max_rows, Index frames,
                                   const Eigen::MatrixXi& CF, const std::string& name, DecodeBudget& budget) {
  ByteReader in(bytes, name, "section FRAM");
  const std::uint32_t m = in.u32();
  const std::uint32_t T = in.u32();
  DecodedFrames out;
  out.bits = in.u8();
  out.predictor = in.u8();
  const std::uint8_t planes = in.u8();
  if (in.u8() != 0) in.fail("reserved field is not zero");
  if (m != split && m != max_rows)
    in.fail(std::to_string(m) + " rows of unknowns, expected " + std::to_string(split) +
            (max_rows != split ? " or " + std::to_string(max_rows) : std::string()));
  if (T != frames) in.fail(std::to_string(T) + " frames, META says " + std::to_string(frames));
  if (out.bits < 2 || out.bits > 24) in.fail("bits " + std::to_string(out.bits) + " outside [2, 24]");
  if (out.predictor >= kPredictorCount) in.fail("unknown predictor " + std::to_string(out.predictor));
  if (planes < 1 || planes > 4) in.fail("bad byte-plane count " + std::to_string(planes));
  out.blocks.resize(2);
  out.blocks[0].end = split;
  out.blocks[1].begin = split;
  out.blocks[1].end = m;
  for (QuantBlock& b : out.blocks) {
    for (double& lo : b.lo) lo = in.f64();
    b.step = in.f64();
    for (double lo : b.lo)
      if (!std::isfinite(lo)) in.fail("non-finite quantisation offset");
    if (!std::isfinite(b.step) || b.step <= 0) in.fail("quantisation step must be positive and finite");
  }
  if (out.predictor & kRowSteps) {
    const std::string_view bytes_of_shifts = in.bytes(m);
    out.shifts.resize(m);
    for (std::uint32_t j = 0; j < m; ++j) {
      out.shifts[j] = static_cast<unsigned char>(bytes_of_shifts[j]);
      if (out.shifts[j] > kMaxRowShift)
        in.fail("row step shift " + std::to_string(out.shifts[j]) + " above " + std::to_string(kMaxRowShift));
    }
  }
  const std::uint64_t values = std::uint64_t{m} * T * 3;
  const std::size_t plane_bytes = budget.take(values, planes, "section FRAM");
  budget.take(values, sizeof(std::int32_t) + sizeof(double), "section FRAM");
  const std::string residuals = zstd_decompress(in.rest(), plane_bytes, true, in);

  const EarlierNeighbours nbrs = earlier_neighbours(m, CF);
  const Predictor predict(out.predictor, m, nbrs, out.shifts);
  std::vector<std::int32_t> q(static_cast<std::size_t>(values));
  const std::int64_t top = max_level(out.bits);
  for (int k = 0; k < 3; ++k) {
    std::int32_t* axis = q.data() + static_cast<std::size_t>(k) * T * m;
    for (Index t = 0; t < T; ++t)
      for (Index j = 0; j < m; ++j) {
        const std::size_t i = static_cast<std::size_t>((k * T + t) * m + j);
        const auto r = static_cast<std::uint32_t>(from_planes(residuals, values, planes, i));
        const std::int64_t level = predict(axis, t, j) + unzigzag(r);
        if (level < 0 || level > top)
          in.fail("decoded level " + std::to_string(level) + " outside [0, " + std::to_string(top) + "]");
        axis[t * m + j] = static_cast<std::int32_t>(level);
      }
  }
  out.cages = dequantise(q, m, T, out.blocks, out.shifts);
  if (!out.cages.allFinite()) in.fail("quantisation parameters overflow");
  return out;
}

std::string predictor_name(std::uint8_t kind) {
  std::string name = (kind & kPredictSecondOrder) ? "second-order temporal" : "first-order temporal";
  if (kind & kPredictNeighbours) name += " + cage neighbours";
  if (kind & kRowSteps) name += ", row steps";
  return name;
}

}  // namespace cager::internal

namespace cager {

using internal::QuantBlock;

Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, int bits, std::int64_t levels) {
  PackOptions options;
  options.bits = bits;
  options.levels = levels;
  return quantised_cages(cages, cage_vertex_count, options);
}

Eigen::MatrixXd quantised_cages(MatrixCRef cages, Index cage_vertex_count, const PackOptions& options) {
  const int bits = options.bits;
  if (bits < 2 || bits > 24) throw InvalidInputError("bits must be in [2, 24]");
  if (options.levels < 0 || options.levels > internal::max_level(bits))
    throw InvalidInputError("levels must be in [1, 2^bits - 1], or 0 for 2^bits - 1");
  if (options.influence.size() != 0 && options.influence.size() != cages.rows())
    throw InvalidInputError("influence: one value per row of the cages expected");
  if (cages.cols() % 3 != 0) throw InvalidInputError("cages must be m by 3T");
  if (!cages.allFinite()) throw InvalidInputError("cages: non-finite value");
  const Eigen::MatrixXd C = cages;
  const std::vector<QuantBlock> blocks = internal::make_blocks(C, cage_vertex_count, bits, options.levels);
  const std::vector<int> shifts = internal::row_shifts(options.influence, cage_vertex_count);
  return internal::dequantise(internal::quantise(C, blocks, bits, shifts), C.rows(), C.cols() / 3, blocks, shifts);
}

}  // namespace cager
