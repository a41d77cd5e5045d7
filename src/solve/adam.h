// Adam as the paper ran it: each step draws `batch` random pixels, estimates
// their radiance with `spp` paths and their derivatives with `deriv_spp`
// independent paths, forms the gradient of the squared error, takes an Adam
// step (per parameter, scaled by its range) and projects it onto the bounds.
// The step decays as lr / (1 + step / lr_decay_steps) (Robbins-Monro), so
// that the noise of small batches averages out. Fitted exposures are further
// parameters, in log space.
#pragma once

#include <cstdint>
#include <vector>

#include "render/fur_params.h"
#include "solve/experiment.h"
#include "solve/options.h"
#include "solve/solve_result.h"

namespace hairceres {

SolveResult SolveAdam(const Experiment& e, const AdamOptions& options, uint64_t seed, double time_budget);

// The step size of step `step` (0-based).
double AdamLearningRate(const AdamOptions& options, int step);

// A parameter's bounds for Adam's step (the step is a fraction of the range).
struct AdamBounds {
  double lower, upper;
  double range() const { return upper - lower; }
};

// Adam's moment estimates of a parameter vector. Step moves the entries
// `free` of x by one bias-corrected step of `lr` of their ranges against
// `grad`, then clamps them to their bounds; `step` (0-based) sets the bias
// correction.
class AdamMoments {
 public:
  explicit AdamMoments(size_t size) : m_(size, 0.0), v_(size, 0.0) {}
  void Step(const std::vector<double>& grad, int step, double lr, const std::vector<AdamBounds>& bounds,
            const std::vector<int>& free, std::vector<double>* x);

  static constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEpsilon = 1e-8;

 private:
  std::vector<double> m_, v_;
};

}  // namespace hairceres
