#include "cost/image_metric.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

namespace hairceres {

void RelativeErrorSum::Add(const Image& image, const Image& target, const std::vector<bool>& mask) {
  CHECK_EQ(image.pixels.size(), target.pixels.size());
  CHECK(mask.empty() || mask.size() == target.pixels.size());
  for (size_t k = 0; k < target.pixels.size(); ++k) {
    if (!mask.empty() && !mask[k]) continue;
    sum += RelativeSquaredError(double(image.pixels[k]), double(target.pixels[k]));
    ++count;
  }
}

double RelativeErrorSum::Mean() const { return sum / double(std::max<size_t>(1, count)); }

double ImageRelMse(const Image& image, const Image& target) {
  RelativeErrorSum s;
  s.Add(image, target);
  return s.Mean();
}

std::vector<double> RelativeErrorMap(const Image& image, const Image& target) {
  CHECK_EQ(image.pixels.size(), target.pixels.size());
  std::vector<double> map(target.pixels.size());
  for (size_t k = 0; k < map.size(); ++k) {
    map[k] = std::sqrt(RelativeSquaredError(double(image.pixels[k]), double(target.pixels[k])));
  }
  return map;
}

double ErrorMapScale(const std::vector<std::vector<double>>& maps) {
  std::vector<double> all;
  for (const std::vector<double>& m : maps) all.insert(all.end(), m.begin(), m.end());
  if (all.empty()) return 1e-6;
  const size_t at = size_t(0.99 * double(all.size() - 1));
  std::nth_element(all.begin(), all.begin() + at, all.end());
  return std::max(1e-6, all[at]);
}

}  // namespace hairceres
