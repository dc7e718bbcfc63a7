// Google Benchmark kernels of selection, factorisation and inversion on the
// real horse-gallop fitting matrix (skipped when ../shared/data is absent).

#include <cager/coordinates/coordinates.hpp>
#include <cager/inversion/corrections.hpp>
#include <cager/inversion/inversion.hpp>
#include <cager/inversion/terms.hpp>
#include <cager/io/obj.hpp>
#include <cager/io/pc2.hpp>
#include <cager/measures/measures.hpp>
#include <cager/pipeline.hpp>
#include <cager/selection/maxvol.hpp>

#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <string>

namespace {

struct Horse {
  cager::Mesh cage;
  cager::Sequence seq;
  Eigen::MatrixXd W;
  cager::MaxVolResult mv;
};

// Loaded once for all kernels (benchmark fixtures are per-kernel).
const Horse* horse() {
  static std::unique_ptr<Horse> h = [] {
    const std::string dir = std::string(CAGER_SHARED_DATA_DIR) + "/horse-gallop";
    if (!std::filesystem::exists(dir + "/animation.pc2")) return std::unique_ptr<Horse>();
    auto p = std::make_unique<Horse>();
    p->cage = cager::read_obj(dir + "/cage.obj");
    p->seq = cager::read_pc2(dir + "/animation.pc2");
    p->W = cager::compute_coordinates(p->cage.V, p->cage.F, p->seq.frame(0));
    p->mv = cager::maxvol(p->W);
    return p;
  }();
  return h.get();
}

#define REQUIRE_HORSE(state)                                  \
  const Horse* h = horse();                                   \
  if (!h) {                                                   \
    state.SkipWithError("../shared/data/horse-gallop absent"); \
    return;                                                   \
  }

Eigen::MatrixXd rows_of(const Eigen::MatrixXd& X, const Eigen::VectorXi& rows) {
  Eigen::MatrixXd B(rows.size(), X.cols());
  for (cager::Index i = 0; i < rows.size(); ++i) B.row(i) = X.row(rows(i));
  return B;
}

void BM_read_pc2_horse(benchmark::State& state) {
  const std::string path = std::string(CAGER_SHARED_DATA_DIR) + "/horse-gallop/animation.pc2";
  if (!std::filesystem::exists(path)) return state.SkipWithError("data absent");
  for (auto _ : state) benchmark::DoNotOptimize(cager::read_pc2(path));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(std::filesystem::file_size(path)));
}
BENCHMARK(BM_read_pc2_horse)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_maxvol_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  cager::MaxVolResult r;
  for (auto _ : state) r = cager::maxvol(h->W);
  state.counters["swaps"] = static_cast<double>(r.iterations);
  state.counters["log_vol_gain"] = r.log_volume_final - r.log_volume_initial;
  state.SetItemsProcessed(state.iterations() * h->W.rows());
}
BENCHMARK(BM_maxvol_horse)->Unit(benchmark::kMillisecond)->UseRealTime();

// Green coordinates: 1,049 unknowns (vertices and faces) on 8,431 points, the
// selection behind issue 15's "horse-gallop with Green under 1 s".
void BM_maxvol_green_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  static const Eigen::MatrixXd W = [h] {
    cager::CoordinatesOptions green;
    green.system = cager::CoordinateSystem::green;
    return cager::compute_coordinates(h->cage.V, h->cage.F, h->seq.frame(0), green);
  }();
  cager::MaxVolOptions options;
  options.keep_coefficients = true;  // as the encode asks
  cager::MaxVolResult r;
  for (auto _ : state) r = cager::maxvol(W, options);
  state.counters["swaps"] = static_cast<double>(r.iterations);
  state.SetItemsProcessed(state.iterations() * W.rows());
}
BENCHMARK(BM_maxvol_green_horse)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_precompute_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  const auto reg = static_cast<cager::Regularization>(state.range(0));
  const Eigen::MatrixXd A = rows_of(h->W, h->mv.rows);
  const auto term = cager::make_term(cager::TermKind::laplacian, h->cage.V, h->cage.F, A.cols());
  for (auto _ : state)
    benchmark::DoNotOptimize(cager::precompute_inverse(A, term, {.regularization = reg}));
  state.SetLabel(cager::to_string(reg));
}
BENCHMARK(BM_precompute_horse)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// All 48 frames through the precomputed map: one product. With and without
// regularization the per-frame cost is the same product.
void BM_apply_all_frames_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  const auto reg = static_cast<cager::Regularization>(state.range(0));
  const Eigen::MatrixXd A = rows_of(h->W, h->mv.rows);
  const auto term = cager::make_term(cager::TermKind::laplacian, h->cage.V, h->cage.F, A.cols());
  const cager::LinearInverse inv = cager::precompute_inverse(A, term, {.regularization = reg});
  const Eigen::MatrixXd B = rows_of(h->seq.X, h->mv.rows);
  for (auto _ : state) benchmark::DoNotOptimize(cager::apply_inverse(inv, B));
  state.SetItemsProcessed(state.iterations() * h->seq.frames());
  state.SetLabel(cager::to_string(reg) + ", items = frames");
}
BENCHMARK(BM_apply_all_frames_horse)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_measures_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  const Eigen::MatrixXd A = rows_of(h->W, h->mv.rows);
  const cager::LinearInverse inv = cager::precompute_inverse(A, {}, {});
  const Eigen::MatrixXd C = cager::apply_inverse(inv, rows_of(h->seq.X, h->mv.rows));
  for (auto _ : state)
    benchmark::DoNotOptimize(cager::measure_sequence(h->W, C, h->seq.X, h->cage.V, h->cage.F, h->seq.frame(0)));
  state.SetItemsProcessed(state.iterations() * h->seq.frames());
}
BENCHMARK(BM_measures_horse)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_conditioning_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  for (auto _ : state) benchmark::DoNotOptimize(cager::conditioning(h->W, h->mv.rows));
}
BENCHMARK(BM_conditioning_horse)->Unit(benchmark::kMillisecond)->UseRealTime();

// The coordinate corrections of the provided cage's MaxVol fit: the sums
// over all 48 frames, then the greedy fit of every point above 0.45% of the
// diagonal (Arg 0), or the fit alone from sums made once (Arg 1).
void BM_corrections_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  const Eigen::MatrixXd A = rows_of(h->W, h->mv.rows);
  const cager::LinearInverse inv = cager::precompute_inverse(A, {}, {});
  const Eigen::MatrixXd C = cager::apply_inverse(inv, rows_of(h->seq.X, h->mv.rows));
  const Eigen::MatrixXd P_R = h->seq.frame(0);
  const Eigen::MatrixXd U_R = cager::apply_inverse(inv, rows_of(P_R, h->mv.rows));
  const double diag = (P_R.colwise().maxCoeff() - P_R.colwise().minCoeff()).norm();
  cager::CorrectionOptions o;
  o.linf = 0.0045;
  Eigen::VectorXd worst = Eigen::VectorXd::Zero(h->W.rows());
  cager::add_worst_errors(worst, h->W, C, h->seq.X);
  cager::CorrectionSums sums = cager::start_correction_sums(cager::points_to_correct(worst, o.linf * diag, 0), h->W.cols());
  cager::add_correction_sums(sums, h->W, C, h->seq.X);
  cager::CoordinateCorrections c;
  for (auto _ : state) {
    if (state.range(0) == 0) c = cager::fit_corrections(h->W, C, h->seq.X, U_R, h->cage.V.rows(), diag, o);
    else c = cager::fit_corrections(sums, U_R, h->cage.V.rows(), diag, o);
  }
  state.counters["points"] = static_cast<double>(c.size());
  state.counters["nonzeros"] = static_cast<double>(c.nonzeros());
  state.SetLabel(state.range(0) == 0 ? "sums and fit" : "fit alone");
}
BENCHMARK(BM_corrections_horse)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole encode, coordinates to measures, on data already in memory.
void BM_encode_horse(benchmark::State& state) {
  REQUIRE_HORSE(state);
  cager::EncodeOptions o;
  o.compute_measures = state.range(0) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(cager::encode(h->seq, h->cage.V, h->cage.F, o));
  state.SetLabel(o.compute_measures ? "with measures" : "without measures");
}
BENCHMARK(BM_encode_horse)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
