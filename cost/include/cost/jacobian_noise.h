// The noise in replayed Jacobians, and what it does to the information they
// seem to carry.
//
// A pixel's Jacobian is the mean of its N paths' derivatives, so it carries
// noise of covariance C_j = Cov(one path's derivative) / N. The normal matrix
// sum_j w_j J_j J_j^T of a set of pixels then overstates the information of
// their noise-free derivatives, sum_j w_j E[J_j] E[J_j]^T, by C = sum_j w_j C_j
// (errors in variables). On the default experiment C is a large share of
// J^T J along its weak directions, so Ceres' covariance alone was far too
// confident for kappa and the medulla
// (docs/experiments/2026-12-14-uncertainty.md). The paths' own spread
// estimates C without bias.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <ceres/jet.h>

#include "render/fur_params.h"

namespace hairceres {

using FurMatrix = Eigen::Matrix<double, kNumFurParams, kNumFurParams>;

struct PixelInformation {
  FurMatrix normal = FurMatrix::Zero();  // sum_j w_j J_j J_j^T
  FurMatrix noise = FurMatrix::Zero();   // sum_j w_j C_j, from the paths' spread
  int pixels = 0;

  // One pixel of weight `weight` (its residual's scale squared), from its
  // paths' contributions in Jets (ReplayPath's path_values); one with fewer
  // than two paths adds no noise estimate.
  void AddPixel(const std::vector<ceres::Jet<double, kNumFurParams>>& path_values, double weight);
  void Add(const PixelInformation& other);
};

// Per free parameter, the factor by which the Jacobians' noise understates
// its standard deviation: sqrt([(normal - noise)^+]_ii / [normal^+]_ii), the
// pseudo-inverses taken in units of each parameter's bound range over the
// eigen-directions above 1e-10 of the largest. Null for a fixed parameter and
// for one that lies mostly (weight above 1/4) in a direction the noise-free
// information does not determine; the factor is at least 1 where the noise
// estimate is positive semi-definite.
std::array<std::optional<double>, kNumFurParams> JacobianNoiseFactors(
    const PixelInformation& information, const std::vector<int>& fixed);

}  // namespace hairceres
