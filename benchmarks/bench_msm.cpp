// SPDX-License-Identifier: BSD-3-Clause
// MSM evaluation benchmarks (docs/model.md §2).
//  a. BM_Msm3_Schur*: one full evaluation (charges, F, L, SS/ST/TT decomposition) of
//     MsmInteraction<3> for the 2 m servicer sphere and the 3-sphere box-and-panel target,
//     through the precompiled instantiation (src/msm.cpp, "extern") and inlined into this
//     executable (bench_msm_inline.cpp, "inline"); *_latency feeds each result into the
//     next position (a dependent chain, like an integrator step) instead of letting
//     successive evaluations overlap.
//  b. BM_Msm3_Full<LLT|LU|Inverse>: the whole 4 x 4 elastance, Eigen::LLT /
//     Eigen::PartialPivLU / explicit inverse, two solves, the same sums and checks.
//  c. BM_Schur_Fixed<N> (N = 1, 2, 3), BM_Schur_Dynamic/N and BM_FullLLT_Dynamic/N
//     (N = 1, 2, 3, 10, 30, 100): scaling with the target sphere count.
//  d. BM_Msm3_TotalsOnly: charges, F and L without the decomposition (what the reference
//     simulator's update computes), the floor of the Schur path (bench_baselines.hpp).
//  e. BM_Tabulated: one evaluation of a tabulated interaction (tabulated.hpp: all 21
//     coefficients, force, torque, charges) at the default grid (48 cells per face edge, 24
//     radial, 12.5-40 m); its cost depends on the grid, not on the model it was built from, so
//     the table is built here from Table 3's 3-sphere model. *_f64: the same evaluation on the
//     double node values (bench_baselines.hpp DoubleTable; the engine reads a float copy).
//     *_scattered: random positions over the whole shell (every evaluation in other cache lines).
// Every iteration takes the next position of a 64-entry ring at 17.5 m (bench_common.hpp).
// Before running, main() checks that every variant agrees with the engine.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>

#include "bench_baselines.hpp"
#include "bench_common.hpp"
#include "touchless/msm.hpp"
#include "touchless/tabulated.hpp"
#include <random>

using namespace touchless;
using namespace touchless::bench;

namespace touchless::bench {
// Defined in bench_msm_inline.cpp (templates instantiated in that translation unit).
void register_inline_benchmarks();
bool check_inline(const MsmInteraction<3>& engine);
}  // namespace touchless::bench

std::shared_ptr<const TableData> bench_table();  // e: the benchmark's table (below)

namespace {

template <int N>
void BM_Schur(benchmark::State& state, int n) {
  SphereSet<N> target;
  if constexpr (N == Eigen::Dynamic)
    target = generated_target(n);
  else
    target = paper_target<N>(n);
  const MsmInteraction<N> msm(target, servicer());
  typename MsmInteraction<N>::Result res;
  msm.resize(res);
  evaluate_on_ring(state, msm, res);
  state.counters["spheres"] = double(n);
}

void BM_Msm3_Schur_extern(benchmark::State& state) { BM_Schur<3>(state, 3); }

void BM_Msm3_Schur_extern_latency(benchmark::State& state) {
  const MsmInteraction<3> msm(paper_target<3>(), servicer());
  MsmInteraction<3>::Result res;
  msm.resize(res);
  res.F_T_B.setZero();
  const auto& pos = ring();
  std::size_t k = 0;
  for (auto _ : state) {
    Eigen::Vector3d r = pos[k];
    r.x() += 0.0 * res.F_T_B.x();  // exact no-op on the value, but a true data dependency
    msm.evaluate(r, kPhiS, kPhiT, res);
    benchmark::DoNotOptimize(res);
    k = (k + 1) & (kRing - 1);
  }
}

template <Solve How>
void BM_Msm3_Full(benchmark::State& state) {
  const FullMsm<3> msm(paper_target<3>(), servicer());
  FullMsm<3>::Result res;
  msm.resize(res);
  const auto& pos = ring();
  std::size_t k = 0;
  for (auto _ : state) {
    msm.evaluate<How>(pos[k], kPhiS, kPhiT, res);
    benchmark::DoNotOptimize(res);
    k = (k + 1) & (kRing - 1);
  }
}

void BM_Schur_Dynamic(benchmark::State& state) { BM_Schur<Eigen::Dynamic>(state, int(state.range(0))); }
template <int N>
void BM_Schur_Fixed(benchmark::State& state) {
  BM_Schur<N>(state, N);
}

void BM_FullLLT_Dynamic(benchmark::State& state) {
  const int n = int(state.range(0));
  const FullMsm<Eigen::Dynamic> msm(generated_target(n), servicer());
  FullMsm<Eigen::Dynamic>::Result res;
  msm.resize(res);
  const auto& pos = ring();
  std::size_t k = 0;
  for (auto _ : state) {
    msm.evaluate<Solve::LLT>(pos[k], kPhiS, kPhiT, res);
    benchmark::DoNotOptimize(res);
    k = (k + 1) & (kRing - 1);
  }
  state.counters["spheres"] = double(n);
}

// --- agreement of every variant with the engine --------------------------------------
double rel(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / b.norm(); }

template <class R>
double result_diff(const R& a, const R& b) {
  Eigen::VectorXd qa(1 + a.q_T.size()), qb(1 + b.q_T.size());
  qa << a.q_S, a.q_T;
  qb << b.q_S, b.q_T;
  double e = rel(qa, qb);
  for (auto m : {&R::F_T_B, &R::L_T_B, &R::L_SS_B, &R::L_ST_B, &R::L_TT_B, &R::F_SS_B, &R::F_ST_B, &R::F_TT_B})
    e = std::max(e, rel(a.*m, b.*m));
  return e;
}

bool check_all() {
  bool ok = true;
  auto report = [&](const char* what, double e, double tol) {
    if (!(e <= tol)) {
      std::fprintf(stderr, "bench_msm: %s disagrees with the engine: rel. error %g > %g\n", what, e, tol);
      ok = false;
    }
  };
  const MsmInteraction<3> engine(paper_target<3>(), servicer());
  const FullMsm<3> full(paper_target<3>(), servicer());
  for (const auto& r : ring()) {
    const auto ref = engine.evaluate(r, kPhiS, kPhiT);
    FullMsm<3>::Result o;
    full.evaluate<Solve::LLT>(r, kPhiS, kPhiT, o);
    report("FullLLT<3>", result_diff(o, ref), 1e-10);
    full.evaluate<Solve::LU>(r, kPhiS, kPhiT, o);
    report("FullLU<3>", result_diff(o, ref), 1e-10);
    full.evaluate<Solve::Inverse>(r, kPhiS, kPhiT, o);
    report("FullInverse<3>", result_diff(o, ref), 1e-10);
  }
  const TotalsOnlyMsm3 totals(paper_target<3>(), servicer());
  for (const auto& r : ring()) {
    const auto ref = engine.evaluate(r, kPhiS, kPhiT);
    TotalsOnlyMsm3::Result o;
    totals.evaluate(r, kPhiS, kPhiT, o);
    report("TotalsOnly<3>", std::max({(o.F_T_B - ref.F_T_B).norm() / ref.F_T_B.norm(),
                                      (o.L_T_B - ref.L_T_B).norm() / ref.L_T_B.norm(),
                                      std::abs(o.q_S - ref.q_S[0]) / std::abs(ref.q_S[0])}), 1e-12);
  }
  ok = check_inline(engine) && ok;
  {  // the single-precision evaluation against the double one: float rounding only
    const TabulatedInteraction ti(bench_table());
    const DoubleTable dt(bench_table());
    for (const auto& r : ring()) {
      double a[kTableStride], b[kTableStride];
      ti.coefficients(r, a);
      dt.coefficients(r, b);
      for (int k = 0; k < kTableChannels; ++k) {  // relative to the coefficient's 3-vector (or C entry)
        const double scale = k < 18 ? Eigen::Map<const Eigen::Vector3d>(b + k / 3 * 3).norm() : std::abs(b[k]);
        report("Tabulated vs f64", std::abs(a[k] - b[k]) / scale, 1e-6);
      }
    }
  }
  for (int n : {1, 2, 3, 10, 30, 100}) {
    const MsmInteraction<Eigen::Dynamic> dyn(generated_target(n), servicer());
    const FullMsm<Eigen::Dynamic> fd(generated_target(n), servicer());
    FullMsm<Eigen::Dynamic>::Result o;
    fd.resize(o);
    for (const auto& r : ring()) {
      fd.evaluate<Solve::LLT>(r, kPhiS, kPhiT, o);
      report("FullLLT_Dynamic", result_diff(o, dyn.evaluate(r, kPhiS, kPhiT)), 1e-9);
    }
  }
  return ok;
}

}  // namespace

// e
std::shared_ptr<const TableData> bench_table() {
  static const std::shared_ptr<const TableData> t = [] {
    const SphereSet<3> p = paper_target<3>();
    const SphereSet<Eigen::Dynamic> target(Eigen::VectorXd(p.radius()), Eigen::Matrix3Xd(p.r_B()));
    const SphereSet<Eigen::Dynamic> serv(Eigen::VectorXd::Constant(1, servicer().radius()[0]),
                                         Eigen::Matrix3Xd::Zero(3, 1));
    TableGrid g;
    g.r_min_m = 12.5;
    return std::make_shared<const TableData>(build_table(msm_sampler(target, serv, kCoulomb), g, 1));
  }();
  return t;
}

void BM_Tabulated(benchmark::State& state) {
  const TabulatedInteraction ti(bench_table());
  TabulatedResult res;
  evaluate_on_ring(state, ti, res);
  state.counters["table_MB"] = double(ti.table().values.size() * 8) / 1e6;  // the doubles
  state.counters["eval_MB"] = double(ti.table().values.size() * 4) / 1e6;   // the float copy read
}

void BM_Tabulated_scattered(benchmark::State& state) {
  const TabulatedInteraction ti(bench_table());
  TabulatedResult res;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> r(12.5, 40.0);
  std::vector<Eigen::Vector3d> pos(4096);
  for (auto& p : pos) p = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * r(rng);
  std::size_t k = 0;
  for (auto _ : state) {
    ti.evaluate(pos[k], kPhiS, kPhiT, res);
    benchmark::DoNotOptimize(res);
    k = (k + 1) & 4095;
  }
}
void BM_Tabulated_f64(benchmark::State& state) {
  const DoubleTable ti(bench_table());
  TabulatedResult res;
  evaluate_on_ring(state, ti, res);
}
BENCHMARK(BM_Tabulated);
BENCHMARK(BM_Tabulated_f64);
BENCHMARK(BM_Tabulated_scattered);

// a
void BM_Msm3_TotalsOnly(benchmark::State& state) {
  const TotalsOnlyMsm3 msm(paper_target<3>(), servicer());
  TotalsOnlyMsm3::Result res;
  evaluate_on_ring(state, msm, res);
}

BENCHMARK(BM_Msm3_Schur_extern);
BENCHMARK(BM_Msm3_TotalsOnly);
BENCHMARK(BM_Msm3_Schur_extern_latency);
// b
BENCHMARK(BM_Msm3_Full<Solve::LLT>)->Name("BM_Msm3_FullLLT");
BENCHMARK(BM_Msm3_Full<Solve::LU>)->Name("BM_Msm3_FullLU");
BENCHMARK(BM_Msm3_Full<Solve::Inverse>)->Name("BM_Msm3_FullInverse");
// c
BENCHMARK(BM_Schur_Fixed<1>);
BENCHMARK(BM_Schur_Fixed<2>);
BENCHMARK(BM_Schur_Fixed<3>);
BENCHMARK(BM_Schur_Dynamic)->Arg(1)->Arg(2)->Arg(3)->Arg(10)->Arg(30)->Arg(100);
BENCHMARK(BM_FullLLT_Dynamic)->Arg(1)->Arg(2)->Arg(3)->Arg(10)->Arg(30)->Arg(100);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  if (!check_all()) return 2;
  register_inline_benchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
