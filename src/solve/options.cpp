#include "solve/options.h"

#include <cmath>

namespace hairceres {

std::string_view SolverName(Solver solver) { return solver == Solver::kAdam ? "adam" : "lm"; }

std::optional<Solver> SolverFromName(std::string_view name) {
  if (name == "lm") return Solver::kLm;
  if (name == "adam") return Solver::kAdam;
  return std::nullopt;
}

std::string_view PixelSamplingName(PixelSampling sampling) {
  return sampling == PixelSampling::kBalanced ? "balanced" : "uniform";
}

std::optional<PixelSampling> PixelSamplingFromName(std::string_view name) {
  if (name == "uniform") return PixelSampling::kUniform;
  if (name == "balanced") return PixelSampling::kBalanced;
  return std::nullopt;
}

int LmOptions::BroadOuter() const {
  return broad_outer >= 0 ? broad_outer : int(std::lround(kBroadShare * max_outer));
}

int EstimateOptions::UncertaintySpp() const {
  return evaluation.uncertainty_spp > 0 ? evaluation.uncertainty_spp : lm.deriv_spp;
}

}  // namespace hairceres
