#include "solve/probe.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <limits>

#include "cost/image_metric.h"
#include "cost/pixel_sampling.h"
#include "render/rng.h"
#include "solve/interrupt.h"
#include "solve/progress.h"

namespace hairceres {

double ProbeLoss(const std::vector<double>& targets, const std::vector<double>& first,
                 const std::vector<double>& second, double covered_fraction) {
  double sum = 0.0;
  int used = 0;
  for (size_t j = 0; j < targets.size(); ++j) {
    const double t = targets[j];
    const double term = (t - first[j]) * (t - second[j]) * RelativeWeight(t);
    if (!std::isfinite(term)) continue;
    sum += term;
    ++used;
  }
  return used > 0 ? covered_fraction * sum / used : std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> ProbeLosses(const Experiment& e, const std::vector<Solution>& points, const ProbeOptions& probe) {
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(probe.seed, {0x41}));
  std::vector<PixelRef> pixels;
  std::vector<double> targets;
  for (const SampledPixel& s : sampler.Draw(probe.pixels, rng)) {
    pixels.push_back(sampler.pixel(s.index));
    targets.push_back(pixels.back().target);
  }
  const double covered_fraction = double(e.pool.size()) / double(e.NumPixels());
  std::vector<double> losses;
  // compare's and sweep's probes of a few hundred estimates take minutes.
  std::function<void(double)> progress;
  if (points.size() > 1) progress = PercentProgress("probe (" + std::to_string(points.size()) + " estimates)", 5);
  for (const Solution& point : points) {
    if (Interrupted()) throw Interruption("probe interrupted");
    const FurParams<double>& p = point.params;
    const Exposures exposure = point.exposure.empty() ? e.StartExposures() : point.exposure;
    const PathRecords a = TracePixels(e, pixels, p, probe.spp, HashSeed(probe.seed, {0x42}));
    const PathRecords b = TracePixels(e, pixels, p, probe.spp, HashSeed(probe.seed, {0x43}));
    std::vector<double> first = ReplayPixels(e, a, p), second = ReplayPixels(e, b, p);
    for (size_t j = 0; j < pixels.size(); ++j) {
      first[j] *= exposure[pixels[j].view];
      second[j] *= exposure[pixels[j].view];
    }
    losses.push_back(ProbeLoss(targets, first, second, covered_fraction));
    if (progress) progress(double(losses.size()) / double(points.size()));
  }
  if (progress) std::fprintf(stderr, "\n");
  return losses;
}

}  // namespace hairceres
