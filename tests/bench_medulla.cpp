// Benchmarks of the medulla profiles: lookups (double and Jet<double, 10>, as
// in the BCSDF hot loop), sampling, and optionally the default build.
//
// The lookups use tables with the default grid and range (same sizes and
// memory traffic as the real ones) but few walks, so that setting them up
// takes a fraction of a second. The full default build (~25 CPU s) runs only
// if HAIRCERES_BENCH_MEDULLA_BUILD is set (CI runs the benchmarks as a smoke
// test).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <random>

#include "ceres/jet.h"
#include "render/medulla_profiles.h"

namespace hairceres {
namespace {

const MedullaProfiles& BenchTables() {
  static const MedullaProfiles tables = [] {
    MedullaSettings st;
    st.walks_per_node = 64;
    st.cm_walks_per_node = 64;
    return MedullaProfiles::Build(st, DefaultMedullaRange());
  }();
  return tables;
}

struct Query {
  double s, psi, g, phi0, phi1, z_e, z_s;
};

// Fixed pseudo-random queries inside the default range.
const std::array<Query, 64>& Queries() {
  static const std::array<Query, 64> queries = [] {
    std::mt19937_64 rng(1);
    auto u = [&](double lo, double hi) {
      return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    };
    std::array<Query, 64> q;
    for (Query& x : q) {
      x = {u(0.0, 10.0), u(-1.5, 1.5), u(-0.9, 0.95), u(-M_PI, M_PI), u(-M_PI, M_PI),
           u(-0.9, 0.9), u(-1.0, 1.0)};
    }
    return q;
  }();
  return queries;
}

template <typename T>
T Seed(double v, int k) {
  if constexpr (IsJet<T>::value) {
    return T(v, k);
  } else {
    return v;
  }
}

// Two azimuths per call with Lbar: the BCSDF's TT^s and TRT^s lobes.
template <typename T>
void BM_MedullaEvalCN(benchmark::State& state) {
  const MedullaProfiles& p = BenchTables();
  const auto& qs = Queries();
  size_t k = 0;
  for (auto _ : state) {
    const Query& q = qs[k++ & 63];
    const T phi[2] = {Seed<T>(q.phi0, 3), Seed<T>(q.phi1, 3)};
    T cn[2], lbar;
    p.EvalCN(Seed<T>(q.s, 0), Seed<T>(q.psi, 1), Seed<T>(q.g, 2), phi, 2, cn, &lbar);
    benchmark::DoNotOptimize(cn);
    benchmark::DoNotOptimize(lbar);
  }
}
BENCHMARK_TEMPLATE(BM_MedullaEvalCN, double);
BENCHMARK_TEMPLATE(BM_MedullaEvalCN, ceres::Jet<double, 10>);

template <typename T>
void BM_MedullaEvalCMz(benchmark::State& state) {
  const MedullaProfiles& p = BenchTables();
  const auto& qs = Queries();
  size_t k = 0;
  for (auto _ : state) {
    const Query& q = qs[k++ & 63];
    T v = p.EvalCMz(Seed<T>(0.4 * q.s, 0), Seed<T>(q.z_e, 1), Seed<T>(q.g, 2), Seed<T>(q.z_s, 3));
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK_TEMPLATE(BM_MedullaEvalCMz, double);
BENCHMARK_TEMPLATE(BM_MedullaEvalCMz, ceres::Jet<double, 10>);

void BM_MedullaSamplePhi(benchmark::State& state) {
  const MedullaProfiles& p = BenchTables();
  const auto& qs = Queries();
  size_t k = 0;
  for (auto _ : state) {
    const Query& q = qs[k++ & 63];
    double pdf;
    const double phi = p.SamplePhi(q.s, q.psi, q.g, 0.5 + 0.15 * q.z_e, 0.5 + 0.4 * q.z_s, &pdf);
    benchmark::DoNotOptimize(phi);
    benchmark::DoNotOptimize(pdf);
  }
}
BENCHMARK(BM_MedullaSamplePhi);

// The first build of the default tables (no cache), opt-in.
void BM_MedullaBuildDefault(benchmark::State& state) {
  for (auto _ : state) {
    const MedullaProfiles p = MedullaProfiles::Build(MedullaSettings{}, DefaultMedullaRange());
    state.counters["bytes"] = static_cast<double>(p.bytes());
    state.counters["build_s"] = p.build_seconds();
  }
}
const bool kBuildRegistered = [] {
  if (std::getenv("HAIRCERES_BENCH_MEDULLA_BUILD") != nullptr) {
    benchmark::RegisterBenchmark("BM_MedullaBuildDefault", BM_MedullaBuildDefault)
        ->Iterations(1)
        ->Unit(benchmark::kSecond)
        ->UseRealTime();
  }
  return true;
}();

}  // namespace
}  // namespace hairceres
