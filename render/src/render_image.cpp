#include "render/render_image.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <sstream>

#include <ceres/jet.h>
#include <glog/logging.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace hairceres {

std::string ImageRenderResult::NonFiniteMessage(const std::string& view_name) const {
  if (num_non_finite == 0) return "";
  const auto [x, y] = non_finite_pixels.front();
  std::ostringstream s;
  s << "view '" << view_name << "': pixel (" << x << ", " << y << ") has a non-finite estimate ("
    << radiance.at(x, y, 0) << ")";
  if (num_non_finite > 1) s << ", and " << num_non_finite - 1 << " more";
  return s.str();
}

ImageRenderResult RenderViewImage(const PathTracer& tracer, const FurParams<double>& p,
                                  const BcsdfConfig& config, const ImageRenderOptions& options) {
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  const Camera& camera = tracer.view().camera;
  const int width = camera.width, height = camera.height;
  ImageRenderResult result;
  result.radiance = Image(width, height, {"Y"});
  if (options.derivatives) {
    result.derivatives = Image(width, height, {kFurParamNames.begin(), kFurParamNames.end()});
  }
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);

  tbb::enumerable_thread_specific<RenderCounters> counters;
  tbb::enumerable_thread_specific<EffectEnergy> energies;
  tbb::enumerable_thread_specific<PathRecord> records;
  std::atomic<int> rows_done{0};
  std::atomic<bool> cancelled{false};
  std::mutex progress_mutex, non_finite_mutex;
  const auto start = std::chrono::steady_clock::now();
  const int threads = options.threads > 0 ? options.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(0, height, [&](int y) {
      RenderCounters& c = counters.local();
      EffectEnergy& energy = energies.local();
      PathRecord& record = records.local();
      for (int x = 0; x < width; ++x) {
        if (cancelled.load(std::memory_order_relaxed)) return;
        if (options.cancelled && options.cancelled()) {
          cancelled = true;
          return;
        }
        record.Clear();
        if (!tracer.TracePixel(x, y, p, options.spp, options.seed, &record, &c, options.cancelled)) {
          cancelled = true;
          return;
        }
        const size_t pixel = size_t(y) * width + x;
        if (options.derivatives) {
          const Jet10 v = ReplayPath(record, pj, config, &energy);
          result.radiance.pixels[pixel] = float(v.a);
          for (int i = 0; i < kNumFurParams; ++i) {
            result.derivatives.pixels[pixel * kNumFurParams + i] = float(v.v[i]);
          }
        } else {
          result.radiance.pixels[pixel] = float(ReplayPath(record, p, config, &energy));
        }
        bool finite = std::isfinite(result.radiance.pixels[pixel]);
        for (int i = 0; options.derivatives && i < kNumFurParams; ++i) {
          finite = finite && std::isfinite(result.derivatives.pixels[pixel * kNumFurParams + i]);
        }
        if (!finite) {
          std::lock_guard<std::mutex> lock(non_finite_mutex);
          ++result.num_non_finite;
          result.non_finite_pixels.push_back({x, y});
        }
      }
      const int done = ++rows_done;
      if (options.progress && progress_mutex.try_lock()) {
        options.progress(double(done) / height);
        progress_mutex.unlock();
      }
    });
  });
  result.trace_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const RenderCounters& c : counters) result.counters.Add(c);
  // Rows finish in any order; report the first ones in row order.
  std::sort(result.non_finite_pixels.begin(), result.non_finite_pixels.end(),
            [](const auto& a, const auto& b) { return a[1] != b[1] ? a[1] < b[1] : a[0] < b[0]; });
  if (result.non_finite_pixels.size() > 8) result.non_finite_pixels.resize(8);
  for (const EffectEnergy& e : energies) result.energy.Add(e);
  result.cancelled = cancelled;
  return result;
}

}  // namespace hairceres
