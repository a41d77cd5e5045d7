#include "cost/fur_problem.h"

#include <algorithm>
#include <sstream>

#include <ceres/manifold.h>
#include <glog/logging.h>

namespace hairceres {

std::vector<int> ParseFixedParameters(const std::string& names) {
  std::vector<int> fixed;
  std::stringstream ss(names);
  std::string name;
  while (std::getline(ss, name, ',')) {
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    if (name.empty()) continue;
    const int i = FurParamIndexOf(name);
    if (i < 0) throw ParamError("--fix: unknown parameter '" + name + "'");
    fixed.push_back(i);
  }
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  return fixed;
}

void ConfigureFurParameterBlock(ceres::Problem* problem, double* params,
                                const std::vector<int>& fixed, double step_limit, const double* floor) {
  CHECK_GE(step_limit, 0.0);
  problem->AddParameterBlock(params, kNumFurParams);
  if (int(fixed.size()) == kNumFurParams) {
    problem->SetParameterBlockConstant(params);
    return;
  }
  if (!fixed.empty()) {
    // Ceres owns the manifold and deletes it with the problem.
    problem->SetManifold(params, new ceres::SubsetManifold(kNumFurParams, fixed));
  }
  for (int i = 0; i < kNumFurParams; ++i) {
    if (IsFixed(fixed, i)) continue;
    const ParamBounds& b = kFurParamBounds[i];
    const double reach = step_limit > 0.0 ? step_limit * b.range() : b.range();
    double lower = std::max(b.lower, params[i] - reach);
    if (floor != nullptr) lower = std::max(lower, std::min(floor[i], params[i]));
    problem->SetParameterLowerBound(params, i, lower);
    problem->SetParameterUpperBound(params, i, std::min(b.upper, params[i] + reach));
  }
}

}  // namespace hairceres
