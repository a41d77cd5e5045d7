// One sampled pixel as a Ceres residual block. The residual is the target
// minus the pixel's replayed luminance, scaled by the pixel's weight; its
// Jacobian comes from the same replay evaluated in Jets (forward mode through
// the BCSDF along every recorded path): no numeric differentiation.
#pragma once

#include <memory>

#include <ceres/sized_cost_function.h>

#include "render/path_record.h"

namespace hairceres {

class PixelResidual final : public ceres::SizedCostFunction<1, kNumFurParams> {
 public:
  // `scale` multiplies the residual: the square root of the pixel's weight in
  // the objective (the metric's 1 / (target^2 + 0.01) times the sampling
  // weight that keeps a subset's sum unbiased).
  PixelResidual(std::shared_ptr<const PathRecord> record, double target, double scale,
                const BcsdfConfig& config);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // The pixel's replayed luminance at p (no Jacobian).
  double Luminance(const FurParams<double>& p) const;

 private:
  std::shared_ptr<const PathRecord> record_;
  double target_;
  double scale_;
  BcsdfConfig config_;
};

}  // namespace hairceres
