// The part of the medulla profiles' argument space that the parameter bounds
// and the fixed parameters can reach: the tables are built only over it.
#pragma once

#include <vector>

#include "render/fur_params.h"
#include "render/medulla_profiles.h"

namespace hairceres {

// With nothing relevant fixed this is DefaultMedullaRange(), so that every
// such run shares one cache file. Fixed kappa, sigma_m_s and eta shrink the
// optical radii (s_cn = sigma_m_s kappa / cos t, cos t >= sqrt(1 - 1/eta^2)),
// a fixed g collapses the g axis.
MedullaRange ReachableMedullaRange(const FurParams<double>& values, const std::vector<int>& fixed);

}  // namespace hairceres
