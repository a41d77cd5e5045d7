#include "cost/jacobian_noise.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>
#include <glog/logging.h>

#include "cost/parameter_block.h"

namespace hairceres {

void PixelInformation::AddPixel(
    const std::vector<ceres::Jet<double, kNumFurParams>>& path_values, double weight) {
  const int n = int(path_values.size());
  if (n == 0) return;
  Eigen::Matrix<double, kNumFurParams, 1> mean = Eigen::Matrix<double, kNumFurParams, 1>::Zero();
  for (const auto& p : path_values) mean += p.v;
  mean /= n;
  normal += weight * mean * mean.transpose();
  ++pixels;
  if (n < 2) return;
  FurMatrix spread = FurMatrix::Zero();
  for (const auto& p : path_values) {
    const Eigen::Matrix<double, kNumFurParams, 1> d = p.v - mean;
    spread += d * d.transpose();
  }
  // The sample covariance of one path's derivative, over n: that of the mean.
  noise += weight * spread / (double(n) * double(n - 1));
}

void PixelInformation::Add(const PixelInformation& other) {
  normal += other.normal;
  noise += other.noise;
  pixels += other.pixels;
}

namespace {

// The pseudo-inverse of a symmetric matrix over its eigenvalues above
// `relative` of the largest, and which rows lie mostly (weight above 1/4) in
// the directions it drops or in negative ones.
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& m, double relative, std::vector<bool>* dropped) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(0.5 * (m + m.transpose()));
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double largest = std::max(values.maxCoeff(), 0.0);
  Eigen::MatrixXd inverse = Eigen::MatrixXd::Zero(m.rows(), m.cols());
  dropped->assign(m.rows(), false);
  for (int k = 0; k < values.size(); ++k) {
    const Eigen::VectorXd v = eigen.eigenvectors().col(k);
    if (largest > 0.0 && values(k) > relative * largest) {
      inverse += v * v.transpose() / values(k);
      continue;
    }
    for (int r = 0; r < m.rows(); ++r) {
      if (v(r) * v(r) > 0.25) (*dropped)[r] = true;
    }
  }
  return inverse;
}

}  // namespace

std::array<std::optional<double>, kNumFurParams> JacobianNoiseFactors(
    const PixelInformation& information, const std::vector<int>& fixed) {
  std::array<std::optional<double>, kNumFurParams> factors;
  const std::vector<int> free = FreeParameters(fixed);
  const int m = int(free.size());
  if (m == 0) return factors;
  Eigen::MatrixXd normal(m, m), corrected(m, m);
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      const double scale = kFurParamBounds[free[a]].range() * kFurParamBounds[free[b]].range();
      normal(a, b) = information.normal(free[a], free[b]) * scale;
      corrected(a, b) = (information.normal(free[a], free[b]) - information.noise(free[a], free[b])) * scale;
    }
  }
  if (!normal.allFinite() || !corrected.allFinite()) return factors;
  constexpr double kRelative = 1e-10;
  std::vector<bool> dropped_normal, dropped_corrected;
  const Eigen::MatrixXd normal_inverse = PseudoInverse(normal, kRelative, &dropped_normal);
  const Eigen::MatrixXd corrected_inverse = PseudoInverse(corrected, kRelative, &dropped_corrected);
  for (int a = 0; a < m; ++a) {
    if (dropped_normal[a] || dropped_corrected[a]) continue;
    if (!(normal_inverse(a, a) > 0.0) || !(corrected_inverse(a, a) > 0.0)) continue;
    factors[free[a]] = std::sqrt(corrected_inverse(a, a) / normal_inverse(a, a));
  }
  return factors;
}

}  // namespace hairceres
