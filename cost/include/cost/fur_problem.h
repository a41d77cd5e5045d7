// The fur parameter block on a ceres::Problem: its bounds, and freezing of any
// subset of parameters (held bit-identical) through a SubsetManifold.
#pragma once

#include <string>
#include <vector>

#include <ceres/problem.h>

#include "cost/parameter_block.h"

namespace hairceres {

// Parses "kappa,g" into parameter indices (sorted, unique); throws ParamError
// naming an unknown name.
std::vector<int> ParseFixedParameters(const std::string& names);

// Adds the block (if needed), sets the spec's bounds on every free parameter
// and freezes `fixed`. All parameters fixed: the block is constant. A
// step_limit > 0 also keeps each free parameter within that fraction of its
// range of its current value (a box trust region). `floor`, if given, raises
// each free parameter's lower bound to floor[i] (never above its current value).
void ConfigureFurParameterBlock(ceres::Problem* problem, double* params,
                                const std::vector<int>& fixed, double step_limit = 0.0,
                                const double* floor = nullptr);

}  // namespace hairceres
