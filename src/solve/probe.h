// The probe: one fixed yardstick for parameters, common to both solvers
// (whose own losses use different pixels and samples). `pixels` pixels are
// drawn once, uniformly from the covered pool, each with two independent sets
// of `spp` paths traced at every point with the same seeds. The loss
//   covered/all pixels * mean_j (t_j - I1_j)(t_j - I2_j) / (t_j^2 + 0.01)
// is an unbiased estimate of image_rel_mse without the evaluation render's
// own noise (the product of independent errors has the squared error's mean).
// docs/probe.md has its noise and why the paths are fresh at every point.
#pragma once

#include <cstdint>
#include <vector>

#include "solve/experiment.h"
#include "solve/solve_result.h"

namespace hairceres {

struct ProbeOptions {
  int pixels = 2048;
  int spp = 256;
  uint64_t seed = 0x9be;
};

// The probe loss of each point (an empty exposure: the experiment's start
// exposures). Throws Interruption on Ctrl-C.
std::vector<double> ProbeLosses(const Experiment& e, const std::vector<Solution>& points, const ProbeOptions& probe);

// The loss from the pixels' targets and their two independent estimates;
// pixels with a non-finite term are left out (NaN if none is left).
double ProbeLoss(const std::vector<double>& targets, const std::vector<double>& first,
                 const std::vector<double>& second, double covered_fraction);

}  // namespace hairceres
