// Renderer benchmarks: rays/s and paths/s on the 11,400-strand Sintel groom,
// replay against tracing per path (goal: replay >= 10x cheaper), the
// derivative pass against the radiance-only pass (goal: <= 2x), and one
// thread against two (goal: >= 1.7x).
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>

#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include "render/render_image.h"
#include "render/scene_setup.h"

namespace hairceres {
namespace {

using Jet10 = ceres::Jet<double, kNumFurParams>;

std::string SourcePath(const char* relative) {
  return (std::filesystem::path(HAIRCERES_SOURCE_DIR) / relative).string();
}

const SceneSetup* Setup(const char* scene) {
  static std::map<std::string, std::unique_ptr<SceneSetup>> setups;
  auto& s = setups[scene];
  if (!s) {
    const std::string path = SourcePath(scene);
    s = std::make_unique<SceneSetup>(SetUpScene(path, 0));
  }
  return s.get();
}

const SceneSetup* SintelOrSkip(benchmark::State& state) {
  if (!std::filesystem::exists(std::string(HAIRCERES_SHARED_DATA_DIR) +
                               "/hair/SintelHairOriginal-sintel_hair.16points.tfx")) {
    state.SkipWithError("../shared/data/hair is absent");
    return nullptr;
  }
  return Setup("tests/scenes/sintel.json");
}

ImageRenderResult RenderOnce(const SceneSetup& s, int spp, int threads, bool derivatives) {
  const PathTracer tracer(*s.fibers, s.scene.views[0], 0, s.scene.background, s.config,
                          s.render_settings);
  ImageRenderOptions options;
  options.spp = spp;
  options.threads = threads;
  options.derivatives = derivatives;
  return RenderViewImage(tracer, SeedTruth(), s.config, options);
}

void ReportRates(benchmark::State& state, const RenderCounters& c) {
  state.counters["rays/s"] = benchmark::Counter(double(c.rays()), benchmark::Counter::kIsRate);
  state.counters["paths/s"] = benchmark::Counter(double(c.paths), benchmark::Counter::kIsRate);
}

// Whole-image render of the Sintel groom: radiance only (arg 0) or with the
// ten derivative images (arg 1), on all cores.
void BM_RenderSintel(benchmark::State& state) {
  const SceneSetup* s = SintelOrSkip(state);
  if (!s) return;
  RenderCounters total;
  for (auto _ : state) total.Add(RenderOnce(*s, 1, 0, state.range(0) != 0).counters);
  ReportRates(state, total);
}
BENCHMARK(BM_RenderSintel)->ArgName("derivatives")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The default scene, radiance only vs with derivatives, and 1 vs 2 threads.
void BM_RenderDefault(benchmark::State& state) {
  const SceneSetup* s = Setup("data/scenes/default.json");
  RenderCounters total;
  for (auto _ : state) {
    total.Add(RenderOnce(*s, 1, int(state.range(1)), state.range(0) != 0).counters);
  }
  ReportRates(state, total);
}
BENCHMARK(BM_RenderDefault)
    ->ArgNames({"derivatives", "threads"})
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Per path: tracing a pixel's paths (which records them) against replaying
// the records, in double and in Jet<double, 10>. One thread.
struct PixelRecords {
  std::vector<PathRecord> records;
  uint64_t paths = 0;
};

const PixelRecords& DefaultRecords(const SceneSetup& s, const PathTracer& tracer) {
  static PixelRecords r = [&] {
    PixelRecords out;
    RenderCounters c;
    const Camera& cam = s.scene.views[0].camera;
    for (int y = cam.height / 4; y < 3 * cam.height / 4; y += 4) {
      for (int x = cam.width / 4; x < 3 * cam.width / 4; x += 4) {
        out.records.emplace_back();
        tracer.TracePixel(x, y, SeedTruth(), 8, 1, &out.records.back(), &c);
        out.paths += 8;
      }
    }
    return out;
  }();
  return r;
}

void BM_TracePaths(benchmark::State& state) {
  const SceneSetup* s = Setup("data/scenes/default.json");
  const PathTracer tracer(*s->fibers, s->scene.views[0], 0, s->scene.background, s->config,
                          s->render_settings);
  const Camera& cam = s->scene.views[0].camera;
  PathRecord record;
  RenderCounters c;
  uint64_t paths = 0;
  for (auto _ : state) {
    for (int y = cam.height / 4; y < 3 * cam.height / 4; y += 4) {
      for (int x = cam.width / 4; x < 3 * cam.width / 4; x += 4) {
        record.Clear();
        tracer.TracePixel(x, y, SeedTruth(), 8, 1, &record, &c);
        paths += 8;
      }
    }
  }
  state.SetItemsProcessed(int64_t(paths));
}
BENCHMARK(BM_TracePaths)->Unit(benchmark::kMillisecond);

// The same pixels with 64 paths each, without (arg 0) and with (arg 1) a
// cancel check, which TracePixel polls every PathTracer::kCancelGrain paths
// (as the estimate's traces and the renders do). One thread.
void BM_TracePixelPolled(benchmark::State& state) {
  const SceneSetup* s = Setup("data/scenes/default.json");
  const PathTracer tracer(*s->fibers, s->scene.views[0], 0, s->scene.background, s->config,
                          s->render_settings);
  const Camera& cam = s->scene.views[0].camera;
  std::atomic<bool> stop{false};
  const CancelCheck cancelled =
      state.range(0) != 0 ? CancelCheck([&] { return stop.load(std::memory_order_relaxed); }) : CancelCheck();
  PathRecord record;
  RenderCounters c;
  uint64_t paths = 0;
  for (auto _ : state) {
    for (int y = cam.height / 4; y < 3 * cam.height / 4; y += 8) {
      for (int x = cam.width / 4; x < 3 * cam.width / 4; x += 8) {
        record.Clear();
        benchmark::DoNotOptimize(tracer.TracePixel(x, y, SeedTruth(), 64, 1, &record, &c, cancelled));
        paths += 64;
      }
    }
  }
  state.SetItemsProcessed(int64_t(paths));
}
BENCHMARK(BM_TracePixelPolled)->ArgName("polled")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

template <typename T>
void BM_ReplayPaths(benchmark::State& state) {
  const SceneSetup* s = Setup("data/scenes/default.json");
  const PathTracer tracer(*s->fibers, s->scene.views[0], 0, s->scene.background, s->config,
                          s->render_settings);
  const PixelRecords& r = DefaultRecords(*s, tracer);
  FurParams<T> p;
  const FurParams<double> truth = SeedTruth();
  for (int i = 0; i < kNumFurParams; ++i) {
    if constexpr (std::is_same_v<T, double>) p[i] = truth[i];
    else p[i] = T(truth[i], i);
  }
  uint64_t paths = 0;
  for (auto _ : state) {
    for (const PathRecord& record : r.records) benchmark::DoNotOptimize(ReplayPath(record, p, s->config));
    paths += r.paths;
  }
  state.SetItemsProcessed(int64_t(paths));
}
BENCHMARK_TEMPLATE(BM_ReplayPaths, double)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_ReplayPaths, Jet10)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hairceres
