#include "solve/adam.h"

#include <algorithm>
#include <cmath>

#include <ceres/jet.h>

#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "cost/pixel_sampling.h"
#include "render/rng.h"
#include "solve/interrupt.h"
#include "solve/stopwatch.h"

namespace hairceres {
namespace {

using Jet10 = ceres::Jet<double, kNumFurParams>;

// Adam's parameter vector: the ten parameters, then the log exposure of each
// fitted group.
struct AdamVector {
  std::vector<double> z;
  std::vector<AdamBounds> bounds;
  std::vector<int> free;
  std::vector<int> entry_of_group;  // -1: fixed

  AdamVector(const Experiment& e, const FurParams<double>& x, const Exposures& exposure) {
    for (int i = 0; i < kNumFurParams; ++i) {
      z.push_back(x[i]);
      bounds.push_back({kFurParamBounds[i].lower, kFurParamBounds[i].upper});
    }
    free = FreeParameters(e.fixed);
    for (const ExposureGroup& g : e.exposure_groups) {
      entry_of_group.push_back(g.fitted ? int(z.size()) : -1);
      if (!g.fitted) continue;
      free.push_back(int(z.size()));
      z.push_back(std::log(exposure[g.views.front()]));
      bounds.push_back({std::log(kMinExposure), std::log(kMaxExposure)});
    }
  }
  FurParams<double> Params() const { return FurParams<double>::FromArray(z.data()); }
  Exposures ExposuresOf(const Experiment& e, const Exposures& fixed) const {
    Exposures out = fixed;
    for (size_t v = 0; v < out.size(); ++v) {
      const int k = entry_of_group[e.view_group[v]];
      if (k >= 0) out[v] = std::exp(z[k]);
    }
    return out;
  }
};

// The batch's gradient of the mean squared error at x (in Adam's vector);
// pixels with a non-finite value or derivative are left out with a note.
// Returns false when the gradient itself is not finite. Throws Interruption on
// Ctrl-C.
bool BatchGradient(const Experiment& e, const std::vector<PixelRef>& pixels, const PathRecords& radiance,
                   const PathRecords& derivative, const AdamVector& a, const Exposures& exposure, int step,
                   std::vector<double>* grad, double* loss, std::vector<std::string>* notes) {
  const FurParams<double> x = a.Params();
  FurParams<Jet10> xj;
  for (int i = 0; i < kNumFurParams; ++i) xj[i] = Jet10(x[i], i);
  const double n = double(pixels.size());
  const std::vector<double> values = ReplayPixels(e, radiance, x);
  const std::vector<Jet10> derivatives = ReplayPixels(e, derivative, xj);
  for (size_t j = 0; j < pixels.size(); ++j) {
    const double s = exposure[pixels[j].view];
    const double value = values[j];
    const Jet10& d = derivatives[j];
    const double r = pixels[j].target - s * value;
    const double term = r * r * RelativeWeight(pixels[j].level) / n;
    bool finite = std::isfinite(term) && std::isfinite(d.a);
    for (int i = 0; i < kNumFurParams; ++i) finite = finite && std::isfinite(r * d.v[i]);
    if (!finite) {
      AddNote(notes, "step " + std::to_string(step) + ": " + e.DescribePixel(pixels[j]) +
                         " has a non-finite estimate or derivative; left out of this step");
      continue;
    }
    *loss += term;
    for (int i = 0; i < kNumFurParams; ++i) (*grad)[i] += -2.0 * r * (s * d.v[i]) / n;
    const int k = a.entry_of_group[e.view_group[pixels[j].view]];
    if (k >= 0) (*grad)[k] += -2.0 * r * (s * d.a) / n;  // d (s I) / d log s = s I
  }
  return std::all_of(grad->begin(), grad->end(), [](double g) { return std::isfinite(g); });
}

}  // namespace

double AdamLearningRate(const AdamOptions& o, int step) {
  return o.lr_decay_steps > 0 ? o.lr / (1.0 + step / o.lr_decay_steps) : o.lr;
}

void AdamMoments::Step(const std::vector<double>& grad, int step, double lr, const std::vector<AdamBounds>& bounds,
                       const std::vector<int>& free, std::vector<double>* x) {
  const double t = step + 1.0;
  for (int i : free) {
    m_[i] = kBeta1 * m_[i] + (1.0 - kBeta1) * grad[i];
    v_[i] = kBeta2 * v_[i] + (1.0 - kBeta2) * grad[i] * grad[i];
    const double m_hat = m_[i] / (1.0 - std::pow(kBeta1, t));
    const double v_hat = v_[i] / (1.0 - std::pow(kBeta2, t));
    const AdamBounds& b = bounds[i];
    (*x)[i] = std::clamp((*x)[i] - lr * b.range() * m_hat / (std::sqrt(v_hat) + kEpsilon), b.lower, b.upper);
  }
}

SolveResult SolveAdam(const Experiment& e, const AdamOptions& o, uint64_t seed, double time_budget) {
  SolveResult result;
  const Stopwatch clock;
  const double budget = time_budget > 0.0 ? time_budget : o.default_budget;
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(seed, {0x21}));
  AdamVector a(e, e.init, e.StartExposures());
  AdamMoments moments(a.z.size());
  Exposures exposure = e.StartExposures();
  for (int step = 0; o.steps <= 0 || step < o.steps; ++step) {
    if (Interrupted() || clock.Seconds() > budget) break;
    const FurParams<double> x = a.Params();
    std::vector<PixelRef> pixels;
    for (const SampledPixel& s : sampler.DrawSubset(o.batch, rng)) pixels.push_back(sampler.pixel(s.index));
    std::vector<double> grad(a.z.size(), 0.0);
    double loss = 0.0;
    bool finite = false;
    try {
      const PathRecords radiance = TracePixels(e, pixels, x, o.spp, HashSeed(seed, {0x22, uint64_t(step)}));
      const PathRecords derivative = TracePixels(e, pixels, x, o.deriv_spp, HashSeed(seed, {0x23, uint64_t(step)}));
      finite = BatchGradient(e, pixels, radiance, derivative, a, exposure, step, &grad, &loss, &result.notes);
    } catch (const Interruption&) {
      break;  // the step is incomplete: the estimate is that of the finished ones
    }
    result.history.push_back({clock.Seconds(), loss, x, exposure});
    if (step % 10 == 0) PrintProgress("adam", step, loss, clock.Seconds());
    if (!finite) {
      AddNote(&result.notes, "step " + std::to_string(step) + ": non-finite gradient rejected");
      continue;
    }
    moments.Step(grad, step, AdamLearningRate(o, step), a.bounds, a.free, &a.z);
    exposure = a.ExposuresOf(e, exposure);
    ++result.iterations;
  }
  result.interrupted = Interrupted();
  result.params = a.Params();
  result.exposure = exposure;
  result.wall_seconds = clock.Seconds();
  return result;
}

}  // namespace hairceres
