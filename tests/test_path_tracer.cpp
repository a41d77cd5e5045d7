// Tests of the path tracer and path replay on a small swatch scene. Monte Carlo
// comparisons use fixed seeds and tolerances of 4 standard errors estimated
// from repeated independent renders.
#include <cmath>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "render/path_tracer.h"
#include "render/render_image.h"
#include "test_support.h"

namespace hairceres {
namespace {

using testing::DefaultTestProfiles;
using Jet10 = ceres::Jet<double, kNumFurParams>;

// A small straight swatch seen face-on, lit by a sphere light and a weak
// environment: every lobe and fibre-to-fibre scattering show.
struct SmallScene {
  std::unique_ptr<FiberScene> fibers;
  View view;
  BcsdfConfig config;

  explicit SmallScene(int size = 12, double environment = 0.05, bool sphere_light = true) {
    StraightSwatchOptions swatch;
    swatch.num_strands = 48;
    swatch.points_per_strand = 4;
    swatch.length = 1.0f;
    swatch.width = 0.5f;
    swatch.depth = 0.05f;
    swatch.radius = 0.01f;
    Groom groom = MakeStraightSwatch(swatch);
    const Eigen::AlignedBox3f box = groom.Bounds();
    fibers = std::make_unique<FiberScene>(std::move(groom));
    const Eigen::Vector3d c = box.center().cast<double>();
    view.name = "test";
    view.camera.position = c + Eigen::Vector3d(0.0, 0.0, 1.5);
    view.camera.look_at = c;
    view.camera.up = Eigen::Vector3d::UnitY();
    view.camera.fov_deg = 25.0;
    view.camera.width = size;
    view.camera.height = size;
    if (sphere_light) {
      view.lights.push_back(Light::Sphere(c + Eigen::Vector3d(0.6, 0.8, 1.0), 0.2, 20.0));
    }
    if (environment > 0.0) view.lights.push_back(Light::Environment(environment));
    config = BcsdfConfig{&DefaultTestProfiles(), kAllLobes};
  }

  PathTracer Tracer(int max_depth = 3, double background = 0.0) const {
    RenderSettings settings;
    settings.max_depth = max_depth;
    return PathTracer(*fibers, view, 0, background, config, settings);
  }
};

ImageRenderResult Render(const PathTracer& tracer, const FurParams<double>& p,
                         const BcsdfConfig& config, int spp, uint64_t seed, int threads,
                         bool derivatives) {
  ImageRenderOptions options;
  options.spp = spp;
  options.seed = seed;
  options.threads = threads;
  options.derivatives = derivatives;
  return RenderViewImage(tracer, p, config, options);
}

double ImageSum(const Image& image, int channel = 0) {
  const int n = int(image.channels.size());
  double sum = 0.0;
  for (size_t k = channel; k < image.pixels.size(); k += n) sum += image.pixels[k];
  return sum;
}

// Cancelling (Ctrl-C in the commands) skips the remaining pixels and says so.
TEST(RenderViewImage, StopsWhenCancelled) {
  const SmallScene scene(12);
  const PathTracer tracer = scene.Tracer();
  ImageRenderOptions options;
  options.spp = 2;
  options.threads = 1;
  int polls = 0;
  options.cancelled = [&] { return ++polls > 20; };
  const ImageRenderResult cancelled = RenderViewImage(tracer, SeedTruth(), scene.config, options);
  EXPECT_TRUE(cancelled.cancelled);
  EXPECT_EQ(polls, 21);                         // one poll per pixel, none after the stop
  EXPECT_EQ(cancelled.counters.camera_rays, 20u * 2u);
  options.cancelled = [] { return false; };
  const ImageRenderResult whole = RenderViewImage(tracer, SeedTruth(), scene.config, options);
  EXPECT_FALSE(whole.cancelled);
  EXPECT_EQ(whole.counters.camera_rays, 12u * 12u * 2u);
}

// Replaying a pixel's records at the tracing parameters gives the render's
// pixel value, and the records trace no ray.
TEST(PathTracer, ReplayEqualsFreshRender) {
  const SmallScene scene;
  const PathTracer tracer = scene.Tracer();
  const FurParams<double> p = SeedTruth();
  const ImageRenderResult fresh = Render(tracer, p, scene.config, 8, 3, 1, false);
  int nonzero = 0;
  for (int y = 0; y < scene.view.camera.height; ++y) {
    for (int x = 0; x < scene.view.camera.width; ++x) {
      PathRecord record;
      RenderCounters counters;
      tracer.TracePixel(x, y, p, 8, 3, &record, &counters);
      const double replay = ReplayPath(record, p, scene.config);
      const double rendered = fresh.radiance.pixels[size_t(y) * scene.view.camera.width + x];
      // The image stores float; compare to float rounding of the replay.
      EXPECT_EQ(float(replay), float(rendered)) << x << "," << y;
      const Jet10 jet = ReplayPath(record, [&] {
        FurParams<Jet10> pj;
        for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
        return pj;
      }(), scene.config);
      EXPECT_NEAR(jet.a, replay, 1e-12 * std::abs(replay));
      // Path by path: one contribution per path, averaging to the estimate.
      std::vector<double> path_values;
      ReplayPath(record, PrepareBcsdfParams(p, scene.config), nullptr, &path_values);
      ASSERT_EQ(int(path_values.size()), record.num_paths);
      double sum = 0.0;
      for (double v : path_values) sum += v;
      EXPECT_NEAR(sum / record.num_paths, replay, 1e-12 * std::abs(replay));
      if (replay > 0.0) ++nonzero;
    }
  }
  EXPECT_GT(nonzero, 20);
}

// Ending a path drops its trailing continuations and their vertices, which no
// light connection or emission reads: the estimate and its derivatives stay
// bit-identical to those of the full record.
TEST(PathRecord, EndPathDropsOnlyDeadContinuations) {
  testing::TestRng rng(17);
  PathRecord full, ended;
  const auto vertex = [&] {
    return PathOp::AtVertex(rng.Uniform(-1.2, 1.2), rng.Uniform(-1.0, 1.0));
  };
  const auto direction = [&](bool connect) {
    const double theta_o = rng.Uniform(-1.2, 1.2), phi = rng.Uniform(-kPi, kPi);
    const double factor = rng.Uniform(0.5, 2.0);
    return connect ? PathOp::Connect(theta_o, phi, factor) : PathOp::Continue(theta_o, phi, factor);
  };
  for (int k = 0; k < 6; ++k) {
    // A connection at the first vertex, then continuations through two more
    // vertices, the last path with an emission after the second.
    std::vector<PathOp> path = {vertex(), direction(true), direction(false), vertex(),
                                direction(false)};
    if (k == 5) path.push_back(PathOp::Emit(0.7));
    path.push_back(vertex());
    path.push_back(direction(false));
    for (PathRecord* r : {&full, &ended}) {
      r->ops.insert(r->ops.end(), path.begin(), path.end());
      ++r->num_paths;
    }
    full.ops.push_back(PathOp::PathEnd());
    ended.EndPath();
  }
  // Paths 0-4 keep their first vertex and its connection; path 5 keeps up to
  // its emission.
  EXPECT_EQ(ended.ops.size(), 5 * 3 + 7u);
  for (size_t i = 0; i + 1 < ended.ops.size(); ++i) {
    if (ended.ops[i + 1].kind == PathOp::kPathEnd) {
      EXPECT_TRUE(ended.ops[i].kind == PathOp::kConnect || ended.ops[i].kind == PathOp::kEmit);
    }
  }
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(SeedInitial()[i], i);
  const Jet10 a = ReplayPath(full, pj, config), b = ReplayPath(ended, pj, config);
  EXPECT_GT(a.a, 0.0);
  EXPECT_EQ(a.a, b.a);
  for (int i = 0; i < kNumFurParams; ++i) EXPECT_EQ(a.v[i], b.v[i]) << kFurParamNames[i];
}

// Replay is a smooth function of the parameters: its Jet derivatives match
// central differences of replays of the same records.
TEST(PathTracer, ReplayIsSmoothInTheParameters) {
  const SmallScene scene;
  const PathTracer tracer = scene.Tracer();
  const FurParams<double> p = SeedTruth();
  const int cx = scene.view.camera.width / 2;
  int checked = 0;
  for (int x = cx - 2; x <= cx + 2; ++x) {
    PathRecord record;
    RenderCounters counters;
    tracer.TracePixel(x, cx, p, 16, 5, &record, &counters);
    FurParams<Jet10> pj;
    for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
    const Jet10 v = ReplayPath(record, pj, scene.config);
    if (!(v.a > 0.0)) continue;
    ++checked;
    for (int i = 0; i < kNumFurParams; ++i) {
      const double step = 1e-5 * kFurParamBounds[i].range();
      FurParams<double> hi = p, lo = p;
      hi[i] += step;
      lo[i] -= step;
      const double fd =
          (ReplayPath(record, hi, scene.config) - ReplayPath(record, lo, scene.config)) /
          (2.0 * step);
      EXPECT_NEAR(v.v[i], fd, 1e-5 * std::abs(v.v[i]) + 1e-9 * v.a / kFurParamBounds[i].range())
          << kFurParamNames[i];
    }
  }
  EXPECT_GT(checked, 0);
}

// The same seed gives the same image whatever the thread count.
TEST(PathTracer, DeterministicAcrossThreadCounts) {
  const SmallScene scene;
  const PathTracer tracer = scene.Tracer();
  const FurParams<double> p = SeedTruth();
  const ImageRenderResult one = Render(tracer, p, scene.config, 4, 11, 1, true);
  const ImageRenderResult two = Render(tracer, p, scene.config, 4, 11, 2, true);
  EXPECT_EQ(one.radiance.pixels, two.radiance.pixels);
  EXPECT_EQ(one.derivatives.pixels, two.derivatives.pixels);
  const ImageRenderResult other_seed = Render(tracer, p, scene.config, 4, 12, 2, false);
  EXPECT_NE(one.radiance.pixels, other_seed.radiance.pixels);
}

// The derivative image (summed over pixels) against central differences of
// renders with common random numbers, for each parameter: both estimate the
// derivative of the expected image, so their paired difference over 8
// independent seeds must be within 4 standard errors of 0.
TEST(PathTracer, DerivativeImagesMatchCentralDifferences) {
  const SmallScene scene(10);
  const PathTracer tracer = scene.Tracer(2);
  FurParams<double> p = SeedTruth();
  p[kSigmaMA] = 0.5;  // off its bound, so that the differences are central
  constexpr int kSeeds = 8;
  std::array<std::vector<double>, kNumFurParams> diffs;
  std::array<double, kNumFurParams> mean_derivative{};
  for (int s = 0; s < kSeeds; ++s) {
    const ImageRenderResult base = Render(tracer, p, scene.config, 4, 100 + s, 0, true);
    const auto image_sum_at = [&](int i, double delta) {
      FurParams<double> x = p;
      x[i] += delta;
      return ImageSum(Render(tracer, x, scene.config, 4, 100 + s, 0, false).radiance);
    };
    for (int i = 0; i < kNumFurParams; ++i) {
      // Richardson-extrapolated central difference (truncation O(step^4));
      // the step is small against the curvature, large against the path
      // flips that a CRN difference suffers from.
      const double step = 0.005 * kFurParamBounds[i].range();
      const double d1 = image_sum_at(i, step) - image_sum_at(i, -step);
      const double d2 = image_sum_at(i, 2.0 * step) - image_sum_at(i, -2.0 * step);
      const double fd = (8.0 * d1 - d2) / (12.0 * step);
      const double derivative = ImageSum(base.derivatives, i);
      diffs[i].push_back(derivative - fd);
      mean_derivative[i] += derivative / kSeeds;
    }
  }
  for (int i = 0; i < kNumFurParams; ++i) {
    double mean = 0.0, var = 0.0;
    for (double d : diffs[i]) mean += d / kSeeds;
    for (double d : diffs[i]) var += (d - mean) * (d - mean) / (kSeeds - 1);
    const double se = std::sqrt(var / kSeeds);
    EXPECT_LE(std::abs(mean), 4.0 * se + 1e-12)
        << kFurParamNames[i] << ": derivative " << mean_derivative[i] << ", mean difference "
        << mean << " +- " << se;
  }
}

// A furnace-like scene: no absorption, constant environment and background
// L: the image stays bounded by L (within 4 standard errors over pixels).
TEST(PathTracer, FurnaceSceneStaysBounded) {
  constexpr double kL = 1.0;
  const SmallScene scene(12, kL, /*sphere_light=*/false);
  const PathTracer tracer = scene.Tracer(6, kL);
  FurParams<double> p = SeedTruth();
  p[kSigmaCA] = p[kSigmaMS] = p[kSigmaMA] = 0.0;
  const ImageRenderResult r = Render(tracer, p, scene.config, 16, 21, 0, false);
  std::vector<double> v(r.radiance.pixels.begin(), r.radiance.pixels.end());
  double mean = 0.0, var = 0.0;
  for (double x : v) {
    ASSERT_TRUE(std::isfinite(x));
    ASSERT_GE(x, 0.0);
    mean += x / v.size();
  }
  for (double x : v) var += (x - mean) * (x - mean) / (v.size() - 1);
  EXPECT_LE(mean, kL + 4.0 * std::sqrt(var / v.size()));
  EXPECT_GT(mean, 0.5 * kL);  // fibres scatter most of what they receive
}

}  // namespace
}  // namespace hairceres
