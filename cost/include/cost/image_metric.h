// The image metric hairceres minimises and reports: the relative squared
// error (I - t)^2 / (t^2 + 0.01) per pixel, whose floor 0.01 keeps the dark
// pixels from dominating; image_rel_mse is its mean over every pixel of every
// view.
#pragma once

#include <cstddef>
#include <vector>

#include "render/image_io.h"

namespace hairceres {

inline constexpr double kRelativeFloor = 0.01;

// The metric's weight of a pixel whose target (or target level) is t.
inline double RelativeWeight(double t) { return 1.0 / (t * t + kRelativeFloor); }

// One pixel's term.
inline double RelativeSquaredError(double value, double target) {
  const double d = value - target;
  return d * d * RelativeWeight(target);
}

// The sum of the terms over images of equal size, and their mean.
struct RelativeErrorSum {
  double sum = 0.0;
  size_t count = 0;
  // Only the pixels that `mask` keeps (empty: all).
  void Add(const Image& image, const Image& target, const std::vector<bool>& mask = {});
  double Mean() const;
};

double ImageRelMse(const Image& image, const Image& target);

// Per pixel |I - t| / sqrt(t^2 + 0.01), the square root of the term: the
// error maps of the reports.
std::vector<double> RelativeErrorMap(const Image& image, const Image& target);

// The top of the error maps' shared colour scale: the 99th percentile of all
// their values (at least 1e-6), so that a few glints do not flatten the rest.
double ErrorMapScale(const std::vector<std::vector<double>>& maps);

}  // namespace hairceres
