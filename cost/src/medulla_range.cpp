#include "cost/medulla_range.h"

#include <algorithm>
#include <cmath>

#include "cost/parameter_block.h"

namespace hairceres {

MedullaRange ReachableMedullaRange(const FurParams<double>& values, const std::vector<int>& fixed) {
  if (!IsFixed(fixed, kKappa) && !IsFixed(fixed, kSigmaMS) && !IsFixed(fixed, kEta) && !IsFixed(fixed, kG)) {
    return DefaultMedullaRange();
  }
  const double kappa_max = IsFixed(fixed, kKappa) ? values.kappa() : kFurParamBounds[kKappa].upper;
  const double sigma_max = IsFixed(fixed, kSigmaMS) ? values.sigma_m_s() : kFurParamBounds[kSigmaMS].upper;
  const double eta_min = IsFixed(fixed, kEta) ? values.eta() : kFurParamBounds[kEta].lower;
  const double sin_t_max = 1.0 / eta_min;
  const double cos_t_min = std::sqrt(1.0 - sin_t_max * sin_t_max);
  // A floor keeps the s axes non-degenerate when sigma_m_s is fixed at 0
  // (the scattered lobes then vanish through F = 0 anyway).
  constexpr double kMinOpticalRadius = 1e-3;
  MedullaRange r;
  r.s_cn_max = std::max(kMinOpticalRadius, sigma_max * kappa_max / cos_t_min);
  r.s_cm_max = std::max(kMinOpticalRadius, sigma_max * kappa_max);
  r.ze_max = sin_t_max;
  r.g_lo = IsFixed(fixed, kG) ? values.g() : kFurParamBounds[kG].lower;
  r.g_hi = IsFixed(fixed, kG) ? values.g() : kFurParamBounds[kG].upper;
  return r;
}

}  // namespace hairceres
