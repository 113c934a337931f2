// SPDX-License-Identifier: BSD-3-Clause
// The MSM evaluation with the templates instantiated in this translation unit
// (TOUCHLESS_NO_EXTERN_TEMPLATES, set in CMakeLists.txt), so that evaluate() can be
// inlined into the benchmark loop; compare with BM_Msm3_Schur_extern (bench_msm.cpp),
// which calls the instantiation precompiled in src/msm.cpp.
#ifndef TOUCHLESS_NO_EXTERN_TEMPLATES
#error "bench_msm_inline.cpp must be compiled with TOUCHLESS_NO_EXTERN_TEMPLATES"
#endif
#include <benchmark/benchmark.h>

#include <cstdio>

#include "bench_common.hpp"
#include "touchless/msm.hpp"

namespace touchless::bench {
namespace {

void BM_Msm3_Schur_inline(benchmark::State& state) {
  const MsmInteraction<3> msm(paper_target<3>(), servicer());
  MsmInteraction<3>::Result res;
  msm.resize(res);
  evaluate_on_ring(state, msm, res);
}

void BM_Msm3_Schur_inline_latency(benchmark::State& state) {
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

}  // namespace

void register_inline_benchmarks() {
  benchmark::RegisterBenchmark("BM_Msm3_Schur_inline", BM_Msm3_Schur_inline);
  benchmark::RegisterBenchmark("BM_Msm3_Schur_inline_latency", BM_Msm3_Schur_inline_latency);
}

bool check_inline(const MsmInteraction<3>& engine) {
  const MsmInteraction<3> msm(paper_target<3>(), servicer());
  MsmInteraction<3>::Result res;
  msm.resize(res);
  for (const auto& r : ring()) {
    msm.evaluate(r, kPhiS, kPhiT, res);
    const auto ref = engine.evaluate(r, kPhiS, kPhiT);
    const double e = (res.L_T_B - ref.L_T_B).norm() / ref.L_T_B.norm() +
                     (res.F_T_B - ref.F_T_B).norm() / ref.F_T_B.norm();
    if (!(e <= 1e-13)) {
      std::fprintf(stderr, "bench_msm: inlined evaluation disagrees with the engine: %g\n", e);
      return false;
    }
  }
  return true;
}

}  // namespace touchless::bench
