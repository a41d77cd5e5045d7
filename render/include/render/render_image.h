// Whole-image rendering of one view: radiance, and optionally the ten
// derivative images, in parallel and deterministic whatever the thread count.
#pragma once

#include <functional>
#include <vector>

#include "render/image_io.h"
#include "render/path_tracer.h"

namespace hairceres {

struct ImageRenderOptions {
  int spp = 16;
  uint64_t seed = 1;
  int threads = 0;           // 0: all cores
  bool derivatives = false;  // also the ten partial-derivative images
  // Called now and then with the fraction done (from one thread at a time).
  std::function<void(double)> progress;
  // Polled before each pixel, from any thread: once it returns true the
  // remaining pixels are skipped and the result is marked cancelled.
  std::function<bool()> cancelled;
};

struct ImageRenderResult {
  Image radiance;     // channel "Y"
  Image derivatives;  // channels named after the parameters (if asked)
  RenderCounters counters;
  double trace_seconds = 0.0;  // tracing and evaluation together, wall
  bool cancelled = false;      // some pixels were skipped: the images are incomplete
};

ImageRenderResult RenderViewImage(const PathTracer& tracer, const FurParams<double>& p,
                                  const BcsdfConfig& config, const ImageRenderOptions& options);

}  // namespace hairceres
