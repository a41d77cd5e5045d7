#include "cost/pixel_residual.h"

#include <cmath>

#include <ceres/jet.h>
#include <glog/logging.h>

namespace hairceres {

PixelResidual::PixelResidual(std::shared_ptr<const PathRecord> record, double target,
                             double scale, const BcsdfConfig& config)
    : record_(std::move(record)), target_(target), scale_(scale), config_(config) {
  CHECK(record_ != nullptr);
  CHECK(std::isfinite(target_));
  CHECK(std::isfinite(scale_) && scale_ >= 0.0);
}

double PixelResidual::Luminance(const FurParams<double>& p) const {
  return ReplayPath(*record_, p, config_);
}

bool PixelResidual::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  const double* x = parameters[0];
  if (jacobians == nullptr || jacobians[0] == nullptr) {
    const double value = Luminance(FurParams<double>::FromArray(x));
    residuals[0] = scale_ * (target_ - value);
    // A non-finite residual makes Ceres reject the step instead of taking it.
    return std::isfinite(residuals[0]);
  }
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  FurParams<Jet10> p;
  for (int i = 0; i < kNumFurParams; ++i) p[i] = Jet10(x[i], i);
  const Jet10 value = ReplayPath(*record_, p, config_);
  residuals[0] = scale_ * (target_ - value.a);
  bool finite = std::isfinite(residuals[0]);
  for (int i = 0; i < kNumFurParams; ++i) {
    jacobians[0][i] = -scale_ * value.v[i];
    finite = finite && std::isfinite(jacobians[0][i]);
  }
  return finite;
}

}  // namespace hairceres
