// Adam as the paper ran it: each step draws `batch` random pixels, estimates
// their radiance with `spp` paths and their derivatives with `deriv_spp`
// independent paths, forms the gradient of the relative squared error, takes
// an Adam step (per parameter, scaled by its range) and projects it onto the
// bounds. The step decays as lr / (1 + step / lr_decay_steps) (Robbins-Monro),
// so that the noise of small batches averages out.
#pragma once

#include <array>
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

// Adam's moment estimates. Step moves the free parameters of x by one
// bias-corrected step of `lr` of their ranges against `grad`, then clamps them
// to the bounds; `step` (0-based) sets the bias correction.
class AdamMoments {
 public:
  void Step(const std::array<double, kNumFurParams>& grad, int step, double lr, const std::vector<int>& fixed,
            FurParams<double>* x);

  static constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEpsilon = 1e-8;

 private:
  std::array<double, kNumFurParams> m_{}, v_{};
};

}  // namespace hairceres
