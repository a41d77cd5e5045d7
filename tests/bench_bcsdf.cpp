// One BCSDF evaluation in double and in Jet<double, 10>, with and without the
// medulla lobes. Goal: the Jet evaluation costs at most 6x the double one.
#include <cstdlib>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include "render/bcsdf.h"

namespace hairceres {
namespace {

using Jet10 = ceres::Jet<double, kNumFurParams>;

const MedullaProfiles& BenchProfiles() {
  static const auto profiles =
      MedullaProfiles::LoadOrBuild(MedullaSettings{}, DefaultMedullaRange());
  return *profiles;
}

// A fixed set of queries at the seed truth, hitting the medulla about as
// often as a render does.
const std::vector<BcsdfQuery>& Queries() {
  static const std::vector<BcsdfQuery> queries = [] {
    std::mt19937_64 rng(5);
    const auto u = [&] { return double(rng() >> 11) * 0x1.0p-53; };
    std::vector<BcsdfQuery> q(1024);
    for (BcsdfQuery& x : q) {
      x = {(u() - 0.5) * 2.8, (u() - 0.5) * 2.8, (u() - 0.5) * 2.0 * kPi, 2.0 * u() - 1.0};
    }
    return q;
  }();
  return queries;
}

template <typename T>
void BM_Bcsdf(benchmark::State& state) {
  const bool medulla = state.range(0) != 0;
  const BcsdfConfig config{medulla ? &BenchProfiles() : nullptr, kAllLobes};
  FurParams<T> p;
  const FurParams<double> truth = SeedTruth();
  for (int i = 0; i < kNumFurParams; ++i) {
    if constexpr (std::is_same_v<T, double>) {
      p[i] = truth[i];
    } else {
      p[i] = T(truth[i], i);
    }
  }
  const std::vector<BcsdfQuery>& queries = Queries();
  size_t k = 0;
  for (auto _ : state) {
    BcsdfValue<T> v = EvaluateBcsdf(p, queries[k++ & 1023], config);
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_TEMPLATE(BM_Bcsdf, double)->ArgName("medulla")->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_Bcsdf, Jet10)->ArgName("medulla")->Arg(0)->Arg(1);

void BM_BcsdfSample(benchmark::State& state) {
  const BcsdfConfig config{&BenchProfiles(), kAllLobes};
  const FurParams<double> p = SeedTruth();
  std::mt19937_64 rng(9);
  const auto u = [&] { return double(rng() >> 11) * 0x1.0p-53; };
  const std::vector<BcsdfQuery>& queries = Queries();
  size_t k = 0;
  for (auto _ : state) {
    const BcsdfQuery& q = queries[k++ & 1023];
    BcsdfSample s;
    benchmark::DoNotOptimize(SampleBcsdf(p, config, q.theta_i, q.h, {u(), u(), u(), u()}, &s));
  }
}
BENCHMARK(BM_BcsdfSample);

}  // namespace
}  // namespace hairceres
