// Whole-image rendering of one view: radiance, and optionally the ten
// derivative images, in parallel and deterministic whatever the thread count.
#pragma once

#include <array>
#include <functional>
#include <string>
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
  // Polled before each pixel and every PathTracer::kCancelGrain paths inside
  // one, from any thread: once it returns true the remaining pixels are
  // skipped and the result is marked cancelled.
  CancelCheck cancelled;
};

struct ImageRenderResult {
  Image radiance;     // channel "Y"
  Image derivatives;  // channels named after the parameters (if asked)
  RenderCounters counters;
  EffectEnergy energy;  // the image's energy by effect (at the render's parameters)
  double trace_seconds = 0.0;  // tracing and evaluation together, wall
  bool cancelled = false;      // some pixels were skipped: the images are incomplete
  // Pixels whose estimate (radiance or a derivative, as stored) is not finite:
  // the first few, in row order, and how many in all. They are reported,
  // never dropped or patched.
  std::vector<std::array<int, 2>> non_finite_pixels;
  int num_non_finite = 0;

  // "view 'front': pixel (12, 30) has a non-finite estimate (inf), and 3 more";
  // empty when every pixel is finite.
  std::string NonFiniteMessage(const std::string& view_name) const;
};

ImageRenderResult RenderViewImage(const PathTracer& tracer, const FurParams<double>& p,
                                  const BcsdfConfig& config, const ImageRenderOptions& options);

}  // namespace hairceres
