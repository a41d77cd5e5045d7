// Standard deviations of an estimate from ceres::Covariance on a fresh
// subset, scaled by the residuals' variance and widened by the factor by which
// the Jacobians' own sampling noise overstates their information
// (cost/jacobian_noise.h). Null for fixed parameters and for those the images
// cannot determine: where the covariance is singular or the widening factor
// is undefined. Beside it, the Fisher information's verdict and bound
// (solve/fisher.h) at the estimate, from the same paths split into two
// independent halves; informational only (on heavy-tailed scenes the cross
// estimate is indefinite), except that no sd below an existing bound is
// reported, as no unbiased estimate beats it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "solve/experiment.h"
#include "solve/fisher.h"

namespace hairceres {

struct Uncertainty {
  std::array<std::optional<double>, kNumFurParams> sd;
  std::vector<std::string> undetermined;  // names of the free parameters left null: no covariance, or resolved undetermined
  // The Fisher verdict at the estimate (fixed for fixed parameters); null
  // when it was not computed.
  std::array<std::optional<Verdict>, kNumFurParams> verdict;
  std::array<bool, kNumFurParams> verdict_resolved{};  // the bound's own sd at most a quarter of it
  std::array<std::optional<double>, kNumFurParams> bound_percent;  // the bound of our loss, % of the range
  std::vector<std::optional<double>> exposure_sd;  // per view: null where fixed (or not computed)
};

// `deriv_spp` paths per pixel on up to 2048 pixels, at p and the views'
// exposures; fitted exposures are estimated jointly, so that the trade-off of
// a scale against the absorptions widens both. Notes say why nothing was
// computed (a non-finite pixel). Throws Interruption on Ctrl-C.
Uncertainty EstimateUncertainty(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                                int deriv_spp, uint64_t seed, std::vector<std::string>* notes);

}  // namespace hairceres
