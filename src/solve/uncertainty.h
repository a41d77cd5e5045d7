// Standard deviations of an estimate from ceres::Covariance on a fresh
// subset, scaled by the residuals' variance and widened by the factor by which
// the Jacobians' own sampling noise overstates their information
// (cost/jacobian_noise.h). Null for fixed parameters and for those the images
// cannot determine: where the covariance is singular, the widening factor
// is undefined, or the sd exceeds 10% of the range (the verdict's rule). Beside it, the Fisher information's verdict and bound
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

// The verdict's own rule on a reported sd: one above 10% of the range (or
// not finite) says the images do not determine the parameter, and it is
// reported null. Over the kept suite runs the suite's bound at the truth
// agreed on 41 of the 45 parameters it calls undetermined with the rule, on
// 27 without it (docs/experiments/2026-12-18-calibration.md).
bool SdDetermines(int param, double sd);

// `deriv_spp` paths per pixel on up to 2048 pixels, at p and the views'
// exposures; fitted exposures are estimated jointly, so that the trade-off of
// a scale against the absorptions widens both. Notes say why nothing was
// computed (a non-finite pixel). Throws Interruption on Ctrl-C.
Uncertainty EstimateUncertainty(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                                int deriv_spp, uint64_t seed, std::vector<std::string>* notes);

}  // namespace hairceres
