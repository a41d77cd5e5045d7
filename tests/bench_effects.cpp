// What simulating only the effects a scene calls for saves (render/effects.h):
// the default scene's groom with and without medulla (goal: >= 1.5x faster
// without), as a whole-image render and as the estimator's work per LM
// iteration, and the "auto" depth against a fixed deep depth, with the image
// difference it costs (relative MSE between the two images, same seed, so
// that the paths agree up to the shallower depth and only the truncation
// differs).
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <ceres/ceres.h>

#include "cost/fur_problem.h"
#include "cost/pixel_residual.h"
#include "render/render_image.h"
#include "render/scene_setup.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

// The default scene with its "effects" section replaced, written to a
// temporary file (the benchmarks never write into the source tree).
std::string DefaultSceneWithEffects(const nlohmann::json& effects, const std::string& name) {
  std::ifstream in(fs::path(HAIRCERES_SOURCE_DIR) / "data" / "scenes" / "default.json");
  nlohmann::json scene = nlohmann::json::parse(in);
  scene["effects"] = effects;
  const fs::path dir = fs::temp_directory_path() / "hairceres_bench_effects";
  fs::create_directories(dir);
  const fs::path path = dir / (name + ".json");
  std::ofstream(path) << scene.dump(2);
  return path.string();
}

// Setups by name, built once: the pilot and the medulla profiles are not timed.
const SceneSetup& Setup(const std::string& name, const nlohmann::json& effects, const KnownParams& known) {
  static std::map<std::string, std::unique_ptr<SceneSetup>> setups;
  auto& s = setups[name];
  if (!s) s = std::make_unique<SceneSetup>(SetUpScene(DefaultSceneWithEffects(effects, name), 0, DefaultMedullaRange(), known));
  return *s;
}

ImageRenderResult Render(const SceneSetup& s, const FurParams<double>& p, int spp,
                         bool derivatives = false) {
  const PathTracer tracer(*s.fibers, s.scene.views[0], 0, s.scene.background, s.config,
                          s.render_settings);
  ImageRenderOptions options;
  options.spp = spp;
  options.seed = 5;
  options.derivatives = derivatives;
  return RenderViewImage(tracer, p, s.config, options);
}

// The default groom at depth 4 with the medulla (arg 1, the seed truth) and
// without (arg 0, kappa = 0): every other effect as "auto" decides, the
// lobes all on (their parameters are free). The second arg adds the ten
// derivative images: the Jet replay that the estimator's Jacobians run.
void BM_RenderDefaultMedulla(benchmark::State& state) {
  const bool medulla = state.range(0) != 0;
  const bool derivatives = state.range(1) != 0;
  FurParams<double> p = SeedTruth();
  if (!medulla) p[kKappa] = 0.0;
  KnownParams known;
  known.values = p;
  known.known[kKappa] = true;
  const SceneSetup& s = Setup(medulla ? "medulla" : "no_medulla", {{"max_depth", 4}}, known);
  if (s.effects.medulla != medulla) state.SkipWithError("medulla not as asked");
  RenderCounters total;
  for (auto _ : state) total.Add(Render(s, p, 1, derivatives).counters);
  state.counters["rays/s"] = benchmark::Counter(double(total.rays()), benchmark::Counter::kIsRate);
  state.counters["paths/s"] = benchmark::Counter(double(total.paths), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderDefaultMedulla)
    ->ArgNames({"medulla", "derivatives"})
    ->ArgsProduct({{1, 0}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// What the effects save the estimator, whose work is tracing pixel subsets
// and replaying them with derivatives: the work of one LM outer iteration as
// SolveLm does it by default, on 32 covered pixels of the default groom:
// tracing 128 value and 256 variation paths per pixel at the seed's start,
// and four evaluations of the subset's residuals and Jacobians (three LM
// iterations' worth; the evaluations are counted, not left to a solve whose
// path differs between the two cases), with the medulla (arg 1) and without
// (arg 0: kappa = 0, four parameters frozen, their Jacobian columns not
// read). One thread.
void BM_LmIterationMedulla(benchmark::State& state) {
  const bool medulla = state.range(0) != 0;
  FurParams<double> start = SeedInitial();
  if (!medulla) start[kKappa] = 0.0;
  KnownParams known;
  known.values = start;
  known.known[kKappa] = true;
  const SceneSetup& s = Setup(medulla ? "medulla" : "no_medulla", {{"max_depth", 4}}, known);
  if (s.effects.medulla != medulla) state.SkipWithError("medulla not as asked");
  const PathTracer tracer(*s.fibers, s.scene.views[0], 0, s.scene.background, s.config,
                          s.render_settings);
  const std::array<bool, kNumFurParams> shown = ParametersShown(s.effects.lobes, s.effects.medulla);
  std::vector<int> fixed;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (!shown[i]) fixed.push_back(i);
  }
  const Camera& cam = s.scene.views[0].camera;
  RenderCounters counters;
  uint64_t iteration = 0;
  for (auto _ : state) {
    ceres::Problem problem;
    FurParams<double> y = start;
    ++iteration;
    for (int k = 0; k < 32; ++k) {
      const int x = cam.width / 2 - 16 + k, py = cam.height / 2 - 8 + (k % 4) * 4;
      PathRecord value_paths;
      auto variation_paths = std::make_shared<PathRecord>();
      tracer.TracePixel(x, py, start, 128, 11 + iteration, &value_paths, &counters);
      tracer.TracePixel(x, py, start, 256, 13 + iteration, variation_paths.get(), &counters);
      const double value = ReplayPath(value_paths, start, s.config);
      problem.AddResidualBlock(new PixelResidual(variation_paths, value, 1.0, s.config), nullptr,
                               y.v.data());
    }
    ConfigureFurParameterBlock(&problem, y.v.data(), fixed, 0.05);
    double cost = 0.0;
    ceres::CRSMatrix jacobian;
    for (int evaluation = 0; evaluation < 4; ++evaluation) {
      y[kAlpha] = start[kAlpha] + 0.01 * evaluation;  // a new point each time
      problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &jacobian);
      benchmark::DoNotOptimize(jacobian.values.data());
    }
  }
  state.counters["paths/s"] =
      benchmark::Counter(double(counters.paths), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LmIterationMedulla)->ArgName("medulla")->Arg(1)->Arg(0)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Rendering the seed truth (every parameter known); the lobes are held on so
// that only the depth differs.
KnownParams Truth() { return KnownParams::All(SeedTruth()); }
nlohmann::json WithDepth(const nlohmann::json& depth) {
  return {{"max_depth", depth},
          {"lobes", {{"R", "on"}, {"TT", "on"}, {"TRT", "on"}, {"TTs", "on"}, {"TRTs", "on"}}}};
}

// The default scene at the seed truth with max_depth "auto" (arg 0) or a
// fixed deep depth of 8 (arg 8).
void BM_RenderDefaultDepth(benchmark::State& state) {
  const int depth = int(state.range(0));
  const SceneSetup& s =
      depth == 0 ? Setup("depth_auto", WithDepth("auto"), Truth())
                 : Setup("depth_" + std::to_string(depth), WithDepth(depth), Truth());
  RenderCounters total;
  for (auto _ : state) total.Add(Render(s, SeedTruth(), 1).counters);
  state.counters["max_depth"] = s.render_settings.max_depth;
  state.counters["paths/s"] = benchmark::Counter(double(total.paths), benchmark::Counter::kIsRate);
  if (s.seconds.contains("pilot")) state.counters["pilot_s"] = s.seconds["pilot"].get<double>();
}
BENCHMARK(BM_RenderDefaultDepth)->ArgName("depth")->Arg(0)->Arg(8)->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The image the auto depth costs: image_rel_mse of the auto-depth render
// against the depth-8 render, both with 16 paths per pixel and the same seed.
void BM_AutoDepthImageDifference(benchmark::State& state) {
  const SceneSetup& automatic = Setup("depth_auto", WithDepth("auto"), Truth());
  const SceneSetup& deep = Setup("depth_8", WithDepth(8), Truth());
  double rel_mse = 0.0, energy_lost = 0.0;
  for (auto _ : state) {
    const ImageRenderResult a = Render(automatic, SeedTruth(), 16);
    const ImageRenderResult d = Render(deep, SeedTruth(), 16);
    double sum = 0.0;
    for (size_t k = 0; k < d.radiance.pixels.size(); ++k) {
      const double diff = double(a.radiance.pixels[k]) - double(d.radiance.pixels[k]);
      sum += diff * diff / (double(d.radiance.pixels[k]) * d.radiance.pixels[k] + 0.01);
    }
    rel_mse = sum / double(d.radiance.pixels.size());
    energy_lost = 1.0 - a.energy.total / d.energy.total;
  }
  state.counters["auto_depth"] = automatic.render_settings.max_depth;
  state.counters["rel_mse"] = rel_mse;
  state.counters["energy_lost"] = energy_lost;
}
BENCHMARK(BM_AutoDepthImageDifference)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace hairceres
