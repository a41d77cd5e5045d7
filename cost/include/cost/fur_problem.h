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
// and freezes `fixed`. All parameters fixed: the block is constant.
void ConfigureFurParameterBlock(ceres::Problem* problem, double* params,
                                const std::vector<int>& fixed);

// Projects onto the bounds (used by the Adam baseline after each step).
void ProjectOntoBounds(double* params);

}  // namespace hairceres
