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

// The batch's gradient of the mean relative squared error at x; pixels with
// a non-finite value or derivative are left out with a note. Returns false
// when the gradient itself is not finite.
bool BatchGradient(const Experiment& e, const std::vector<PixelRef>& pixels, const PathRecords& radiance,
                   const PathRecords& derivative, const FurParams<double>& x, int step,
                   std::array<double, kNumFurParams>* grad, double* loss, std::vector<std::string>* notes) {
  FurParams<Jet10> xj;
  for (int i = 0; i < kNumFurParams; ++i) xj[i] = Jet10(x[i], i);
  const double n = double(pixels.size());
  for (size_t j = 0; j < pixels.size(); ++j) {
    const double value = ReplayPath(*radiance[j], x, e.setup.config);
    const Jet10 d = ReplayPath(*derivative[j], xj, e.setup.config);
    const double r = pixels[j].target - value;
    const double term = r * r * RelativeWeight(pixels[j].level) / n;
    bool finite = std::isfinite(term) && std::isfinite(d.a);
    for (int i = 0; i < kNumFurParams; ++i) finite = finite && std::isfinite(r * d.v[i]);
    if (!finite) {
      AddNote(notes, "step " + std::to_string(step) + ": " + e.DescribePixel(pixels[j]) +
                         " has a non-finite estimate or derivative; left out of this step");
      continue;
    }
    *loss += term;
    for (int i = 0; i < kNumFurParams; ++i) (*grad)[i] += -2.0 * r * d.v[i] / n;
  }
  return std::all_of(grad->begin(), grad->end(), [](double g) { return std::isfinite(g); });
}

}  // namespace

double AdamLearningRate(const AdamOptions& o, int step) {
  return o.lr_decay_steps > 0 ? o.lr / (1.0 + step / o.lr_decay_steps) : o.lr;
}

void AdamMoments::Step(const std::array<double, kNumFurParams>& grad, int step, double lr,
                       const std::vector<int>& fixed, FurParams<double>* x) {
  const double t = step + 1.0;
  for (int i : FreeParameters(fixed)) {
    m_[i] = kBeta1 * m_[i] + (1.0 - kBeta1) * grad[i];
    v_[i] = kBeta2 * v_[i] + (1.0 - kBeta2) * grad[i] * grad[i];
    const double m_hat = m_[i] / (1.0 - std::pow(kBeta1, t));
    const double v_hat = v_[i] / (1.0 - std::pow(kBeta2, t));
    const ParamBounds& b = kFurParamBounds[i];
    (*x)[i] = std::clamp((*x)[i] - lr * b.range() * m_hat / (std::sqrt(v_hat) + kEpsilon), b.lower, b.upper);
  }
}

SolveResult SolveAdam(const Experiment& e, const AdamOptions& o, uint64_t seed, double time_budget) {
  SolveResult result;
  const Stopwatch clock;
  const double budget = time_budget > 0.0 ? time_budget : o.default_budget;
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(seed, {0x21}));
  FurParams<double> x = e.init;
  AdamMoments moments;
  for (int step = 0; o.steps <= 0 || step < o.steps; ++step) {
    if (Interrupted() || clock.Seconds() > budget) break;
    std::vector<PixelRef> pixels;
    for (const SampledPixel& s : sampler.Draw(o.batch, rng)) pixels.push_back(sampler.pixel(s.index));
    const PathRecords radiance = TracePixels(e, pixels, x, o.spp, HashSeed(seed, {0x22, uint64_t(step)}));
    const PathRecords derivative = TracePixels(e, pixels, x, o.deriv_spp, HashSeed(seed, {0x23, uint64_t(step)}));
    std::array<double, kNumFurParams> grad{};
    double loss = 0.0;
    const bool finite = BatchGradient(e, pixels, radiance, derivative, x, step, &grad, &loss, &result.notes);
    result.history.push_back({clock.Seconds(), loss, x});
    if (step % 10 == 0) PrintProgress("adam", step, loss, clock.Seconds());
    if (!finite) {
      AddNote(&result.notes, "step " + std::to_string(step) + ": non-finite gradient rejected");
      continue;
    }
    moments.Step(grad, step, AdamLearningRate(o, step), e.fixed, &x);
    ++result.iterations;
  }
  result.interrupted = Interrupted();
  result.params = x;
  result.wall_seconds = clock.Seconds();
  return result;
}

}  // namespace hairceres
