// Benchmarks that chose the Embree curve type of FiberScene (see the comment
// at the top of render/fiber_scene.h), on the 11,400-strand Sintel groom:
//   BM_FiberBuild/<type>         rtcCommitScene wall time (manual time), BVH MB
//   BM_FiberRays/<type>          random primary rays into the bbox, 1 thread
//   BM_FiberRaysParallel/<type>  the same through IntersectMany (TBB)
//   BM_FiberHAccuracy/<type>_{straight,curved}
//                                h error against ground truth on one fiber
//                                (errors as counters; the time is irrelevant)
// Run: build/tests/hairceres_bench --benchmark_filter=Fiber
//      (add --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//       on a busy machine and read the _min times / _max rates)

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "render/fiber_scene.h"
#include "render/groom.h"
#include "render/rng.h"

namespace hairceres {
namespace {

constexpr float kSintelRadius = 3e-5f;  // metres: 60 um hair
constexpr int kNumRays = 1 << 16;

const Groom* SintelGroom() {
  static const std::unique_ptr<Groom> groom = []() -> std::unique_ptr<Groom> {
    const std::filesystem::path path = std::filesystem::path(HAIRCERES_SHARED_DATA_DIR) / "hair" /
                                       "SintelHairOriginal-sintel_hair.16points.tfx";
    if (!std::filesystem::exists(path)) return nullptr;
    return std::make_unique<Groom>(LoadTfx(path.string(), kSintelRadius));
  }();
  return groom.get();
}


// Origins on a sphere around the bbox (radius = its diagonal), aimed at
// uniform points inside the bbox: every ray crosses the groom's volume.
std::vector<FiberRay> RandomRaysIntoBox(const Eigen::AlignedBox3f& box, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<FiberRay> rays(n);
  const Eigen::Vector3f c = box.center();
  const float distance = box.diagonal().norm();
  for (FiberRay& r : rays) {
    Eigen::Vector3f d;
    do d = Eigen::Vector3f(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    while (d.squaredNorm() > 1.0f || d.squaredNorm() < 1e-4f);
    r.origin = c + distance * d.normalized();
    const Eigen::Vector3f target(rng.Uniform(box.min().x(), box.max().x()), rng.Uniform(box.min().y(), box.max().y()),
                                 rng.Uniform(box.min().z(), box.max().z()));
    r.dir = (target - r.origin).normalized();
  }
  return rays;
}

// One scene per curve type, built on first use and kept for the process.
const FiberScene* SintelScene(FiberCurveType type) {
  static std::map<FiberCurveType, std::unique_ptr<FiberScene>> scenes;
  auto& scene = scenes[type];
  if (!scene && SintelGroom()) {
    FiberSceneOptions options;
    options.curve_type = type;
    scene = std::make_unique<FiberScene>(*SintelGroom(), options);
  }
  return scene.get();
}

void BM_FiberBuild(benchmark::State& state, FiberCurveType type) {
  if (!SintelGroom()) return state.SkipWithError("Sintel groom absent");
  FiberSceneOptions options;
  options.curve_type = type;
  double mb = 0.0;
  for (auto _ : state) {
    FiberScene scene(*SintelGroom(), options);
    state.SetIterationTime(scene.build_seconds());
    mb = double(scene.embree_bytes()) / (1 << 20);
  }
  state.counters["segments"] = SintelGroom()->num_segments();
  state.counters["embree_MB"] = mb;
}

void BM_FiberRays(benchmark::State& state, FiberCurveType type) {
  const FiberScene* scene = SintelScene(type);
  if (!scene) return state.SkipWithError("Sintel groom absent");
  const std::vector<FiberRay> rays = RandomRaysIntoBox(SintelGroom()->Bounds(), kNumRays, 1);
  int64_t hits = 0;
  for (auto _ : state) {
    for (const FiberRay& r : rays) {
      const auto hit = scene->Intersect(r);
      hits += hit.has_value();
      benchmark::DoNotOptimize(hit);
    }
  }
  state.SetItemsProcessed(state.iterations() * kNumRays);
  state.counters["hit_fraction"] = double(hits) / double(state.iterations() * kNumRays);
}

void BM_FiberRaysParallel(benchmark::State& state, FiberCurveType type) {
  const FiberScene* scene = SintelScene(type);
  if (!scene) return state.SkipWithError("Sintel groom absent");
  const std::vector<FiberRay> rays = RandomRaysIntoBox(SintelGroom()->Bounds(), kNumRays, 1);
  std::vector<std::optional<FiberHit>> hits;
  for (auto _ : state) {
    scene->IntersectMany(rays, &hits);
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(state.iterations() * kNumRays);
}

// The fiber axis as the scene represents it, in double: the polyline for
// linear types, the phantom-padded Catmull-Rom / B-spline otherwise (the same
// construction as fiber_scene.cpp). Used as ground truth for h.
class Axis {
 public:
  Axis(const std::vector<Eigen::Vector3f>& points, FiberCurveType type) : type_(type) {
    for (const auto& p : points) cp_.push_back(p.cast<double>());
    if (!IsLinear(type)) {
      const Eigen::Vector3d first = 2.0 * cp_[0] - cp_[1];
      cp_.push_back(2.0 * cp_[cp_.size() - 1] - cp_[cp_.size() - 2]);
      cp_.insert(cp_.begin(), first);
    }
  }
  int num_segments() const { return int(cp_.size()) - (IsLinear(type_) ? 1 : 3); }

  // Point and derivative on segment k at u in [0, 1].
  void Eval(int k, double u, Eigen::Vector3d* c, Eigen::Vector3d* dc) const {
    if (IsLinear(type_)) {
      *c = (1 - u) * cp_[k] + u * cp_[k + 1];
      *dc = cp_[k + 1] - cp_[k];
      return;
    }
    double w[4], dw[4];
    const double u2 = u * u, u3 = u2 * u;
    if (type_ == FiberCurveType::kRoundCatmullRom || type_ == FiberCurveType::kFlatCatmullRom) {
      w[0] = 0.5 * (-u3 + 2 * u2 - u), w[1] = 0.5 * (3 * u3 - 5 * u2 + 2);
      w[2] = 0.5 * (-3 * u3 + 4 * u2 + u), w[3] = 0.5 * (u3 - u2);
      dw[0] = 0.5 * (-3 * u2 + 4 * u - 1), dw[1] = 0.5 * (9 * u2 - 10 * u);
      dw[2] = 0.5 * (-9 * u2 + 8 * u + 1), dw[3] = 0.5 * (3 * u2 - 2 * u);
    } else {  // uniform cubic B-spline
      const double v = 1 - u;
      w[0] = v * v * v / 6, w[1] = (3 * u3 - 6 * u2 + 4) / 6, w[2] = (-3 * u3 + 3 * u2 + 3 * u + 1) / 6,
      w[3] = u3 / 6;
      dw[0] = -v * v / 2, dw[1] = (3 * u2 - 4 * u) / 2, dw[2] = (-3 * u2 + 2 * u + 1) / 2, dw[3] = u2 / 2;
    }
    c->setZero();
    dc->setZero();
    for (int i = 0; i < 4; ++i) *c += w[i] * cp_[k + i], *dc += dw[i] * cp_[k + i];
  }

  // Closest approach of the ray line to the axis: distance, and the signed h
  // of the convention in fiber_scene.h (before dividing by the radius).
  void Closest(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* distance, double* signed_offset) const {
    auto dist = [&](int k, double u) {
      Eigen::Vector3d c, dc;
      Eval(k, u, &c, &dc);
      const Eigen::Vector3d w = c - o;
      return (w - w.dot(d) * d).norm();
    };
    // Coarse samples then a ternary search on every segment (a minimum at a
    // segment's end may belong to its neighbour's window).
    constexpr int kSamples = 16;
    int best_k = 0;
    double best_u = 0.0, best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < num_segments(); ++k) {
      double coarse_u = 0.0, coarse = std::numeric_limits<double>::infinity();
      for (int i = 0; i <= kSamples; ++i) {
        const double u = double(i) / kSamples, dd = dist(k, u);
        if (dd < coarse) coarse = dd, coarse_u = u;
      }
      double lo = std::max(0.0, coarse_u - 1.0 / kSamples), hi = std::min(1.0, coarse_u + 1.0 / kSamples);
      for (int it = 0; it < 40; ++it) {  // distance is unimodal this close
        const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
        if (dist(k, a) < dist(k, b)) {
          hi = b;
        } else {
          lo = a;
        }
      }
      const double u = 0.5 * (lo + hi), dd = dist(k, u);
      if (dd < best) best = dd, best_k = k, best_u = u;
    }
    Eigen::Vector3d c, dc;
    Eval(best_k, best_u, &c, &dc);
    *distance = best;
    *signed_offset = (o - c).dot(d.cross(dc.normalized()).normalized());
  }

 private:
  FiberCurveType type_;
  std::vector<Eigen::Vector3d> cp_;
};

// h against ground truth, for a 60 um fiber of Sintel-like scale (16 points):
// straight (0.1 m along y, rays at up to 60 degrees from face-on, random
// azimuth) or curved (a 90-degree arc of 1 cm radius of curvature in the x-y
// plane, like curly fur, rays within 45 degrees of -z). Each ray is aimed at a
// random axis point offset by b in [-1.2, 1.2] radii along cross(dir, u) and
// starts 0.5 m away. The truth is the closest approach of the (float) ray to
// the axis the scene represents, in double. Counters: max / RMS |h - h_true|
// over hits; missed (true |h| < 0.999 but no hit) and spurious (true |h| >
// 1.001 but a hit) as fractions of all rays; KS statistic of the hit h against
// U[-1, 1] with its 1% critical value.
void BM_FiberHAccuracy(benchmark::State& state, FiberCurveType type, bool curved) {
  const float r = kSintelRadius;
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 16; ++i) {
    const float t = float(i) / 15.0f;
    if (curved) {
      const float a = 0.5f * 3.14159265f * t, rc = 0.01f;
      points.emplace_back(rc * std::cos(a), 1.5f + rc * std::sin(a), 0.0f);
    } else {
      points.emplace_back(0.0f, 1.5f + 0.1f * t, 0.0f);
    }
  }
  Groom groom;
  groom.default_radius = r;
  groom.AddStrand(points);
  FiberSceneOptions options;
  options.curve_type = type;
  const FiberScene scene(groom, options);
  const Axis axis(points, type);

  const int n = 20000;
  double max_err = 0.0, sum_sq = 0.0, ks = 0.0;
  int num_hits = 0, missed = 0, spurious = 0;
  for (auto _ : state) {
    Rng rng(2);
    std::vector<double> hs;
    max_err = sum_sq = 0.0;
    num_hits = missed = spurious = 0;
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3f dir;
      if (curved) {
        do dir = Eigen::Vector3f(rng.Uniform(-1, 1), rng.Uniform(-1, 1), -1.0f);
        while (dir.head<2>().norm() > 1.0f);  // within 45 degrees of -z
        dir.normalize();
      } else {
        const float theta = rng.Uniform(-1.047f, 1.047f), phi = rng.Uniform(0.0f, 6.2831853f);
        dir = Eigen::Vector3f(std::cos(theta) * std::cos(phi), std::sin(theta), std::cos(theta) * std::sin(phi));
      }
      Eigen::Vector3d c, dc;
      axis.Eval(std::min(int(rng.Uniform() * axis.num_segments()), axis.num_segments() - 1), rng.Uniform(), &c, &dc);
      const Eigen::Vector3f side = dir.cross(dc.cast<float>()).normalized();
      const float b = rng.Uniform(-1.2f, 1.2f);
      const Eigen::Vector3f origin = c.cast<float>() + (b * r) * side - 0.5f * dir;
      double distance, offset;
      axis.Closest(origin.cast<double>(), dir.cast<double>().normalized(), &distance, &offset);
      const double h_true = offset / r;
      const auto hit = scene.Intersect(origin, dir);
      if (hit) {
        ++num_hits;
        const double err = std::abs(double(hit->h) - h_true);
        max_err = std::max(max_err, err);
        sum_sq += err * err;
        hs.push_back(hit->h);
      }
      if (distance < 0.999 * r && !hit) ++missed;
      if (distance > 1.001 * r && hit) ++spurious;
    }
    std::sort(hs.begin(), hs.end());
    ks = 0.0;
    for (size_t i = 0; i < hs.size(); ++i) {
      const double f = 0.5 * (hs[i] + 1.0);
      ks = std::max({ks, double(i + 1) / hs.size() - f, f - double(i) / hs.size()});
    }
    benchmark::DoNotOptimize(ks);
  }
  state.counters["h_max_err"] = max_err;
  state.counters["h_rms_err"] = std::sqrt(sum_sq / std::max(num_hits, 1));
  state.counters["missed"] = double(missed) / n;
  state.counters["spurious"] = double(spurious) / n;
  state.counters["ks"] = ks;
  state.counters["ks_crit_1pct"] = 1.6276 / std::sqrt(double(std::max(num_hits, 1)));
}

// The machine may be shared: with --benchmark_repetitions=N, the "min" time
// and the "max" rate are the least disturbed runs.
double MinOf(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double MaxOf(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

#define HAIRCERES_FIBER_BENCH(type_enum, name)                                                        \
  BENCHMARK_CAPTURE(BM_FiberBuild, name, FiberCurveType::type_enum)                                   \
      ->UseManualTime()                                                                               \
      ->Unit(benchmark::kMillisecond)                                                                 \
      ->MinTime(0.5)                                                                                  \
      ->ComputeStatistics("min", MinOf);                                                              \
  BENCHMARK_CAPTURE(BM_FiberRays, name, FiberCurveType::type_enum)                                    \
      ->Unit(benchmark::kMillisecond)                                                                 \
      ->ComputeStatistics("min", MinOf)                                                               \
      ->ComputeStatistics("max", MaxOf);                                                              \
  BENCHMARK_CAPTURE(BM_FiberRaysParallel, name, FiberCurveType::type_enum)                            \
      ->Unit(benchmark::kMillisecond)                                                                 \
      ->UseRealTime()                                                                                 \
      ->ComputeStatistics("min", MinOf)                                                               \
      ->ComputeStatistics("max", MaxOf);                                                              \
  BENCHMARK_CAPTURE(BM_FiberHAccuracy, name##_straight, FiberCurveType::type_enum, false)->Iterations(1); \
  BENCHMARK_CAPTURE(BM_FiberHAccuracy, name##_curved, FiberCurveType::type_enum, true)->Iterations(1)

HAIRCERES_FIBER_BENCH(kRoundLinear, round_linear);
HAIRCERES_FIBER_BENCH(kConeLinear, cone_linear);
HAIRCERES_FIBER_BENCH(kFlatLinear, flat_linear);
HAIRCERES_FIBER_BENCH(kRoundCatmullRom, round_catmull_rom);
HAIRCERES_FIBER_BENCH(kFlatCatmullRom, flat_catmull_rom);
HAIRCERES_FIBER_BENCH(kRoundBSpline, round_bspline);
HAIRCERES_FIBER_BENCH(kFlatBSpline, flat_bspline);

}  // namespace
}  // namespace hairceres
