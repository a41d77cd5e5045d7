// Standard deviations of an estimate from ceres::Covariance on a fresh
// subset, scaled by the residuals' variance and widened by the factor by which
// the Jacobians' own sampling noise overstates their information
// (cost/jacobian_noise.h). Null for fixed parameters and for those the images
// cannot determine: their direction lies in the near-null space of J, or of
// J^T J without its noise.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "solve/experiment.h"

namespace hairceres {

struct Uncertainty {
  std::array<std::optional<double>, kNumFurParams> sd;
  std::vector<std::string> undetermined;  // names of the free parameters left null
  std::vector<std::optional<double>> exposure_sd;  // per view: null where fixed (or not computed)
};

// `deriv_spp` paths per pixel on up to 2048 pixels, at p and the views'
// exposures; fitted exposures are estimated jointly, so that the trade-off of
// a scale against the absorptions widens both. Notes say why nothing was
// computed (a non-finite pixel). Throws Interruption on Ctrl-C.
Uncertainty EstimateUncertainty(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                                int deriv_spp, uint64_t seed, std::vector<std::string>* notes);

}  // namespace hairceres
