#include "cost/pixel_sampling.h"

#include <algorithm>

#include <glog/logging.h>

namespace hairceres {

PixelSampler::PixelSampler(std::vector<PixelRef> pool, PixelSampling strategy)
    : pool_(std::move(pool)), strategy_(strategy) {
  CHECK(!pool_.empty());
  if (strategy_ == PixelSampling::kBalanced) {
    std::vector<double> values;
    values.reserve(pool_.size());
    for (const PixelRef& p : pool_) values.push_back(p.level);
    const size_t k = values.size() * 9 / 10;
    std::nth_element(values.begin(), values.begin() + k, values.end());
    const double threshold = values[k];
    for (int i = 0; i < int(pool_.size()); ++i) {
      (pool_[i].level > threshold ? highlights_ : rest_).push_back(i);
    }
    // A flat image has no highlights to balance: fall back to uniform.
    if (highlights_.empty() || rest_.empty()) strategy_ = PixelSampling::kUniform;
  }
}

std::vector<SampledPixel> PixelSampler::Draw(int count, Rng& rng) const {
  CHECK_GT(count, 0);
  std::vector<SampledPixel> out(count);
  const double n = double(pool_.size());
  if (strategy_ == PixelSampling::kUniform) {
    for (SampledPixel& s : out) {
      s.index = std::min(int(rng.Uniform() * n), int(pool_.size()) - 1);
      s.weight = 1.0;
    }
    return out;
  }
  // Each stratum gets half the draws; a pixel of stratum S with c_S of the M
  // draws is drawn with probability q = c_S / (M |S|) per draw, so its weight
  // is 1 / (n q) = M |S| / (n c_S).
  const int count_h = (count + 1) / 2;
  const int count_r = count - count_h;
  for (int k = 0; k < count; ++k) {
    const bool highlight = k < count_h;
    const std::vector<int>& stratum = highlight ? highlights_ : rest_;
    const int j = std::min(int(rng.Uniform() * stratum.size()), int(stratum.size()) - 1);
    out[k].index = stratum[j];
    out[k].weight = double(count) * double(stratum.size()) / (n * (highlight ? count_h : count_r));
  }
  return out;
}

std::vector<SampledPixel> PixelSampler::DrawSubset(int count, Rng& rng) const {
  if (size_t(count) <= pool_.size()) return Draw(count, rng);
  std::vector<SampledPixel> every(pool_.size());
  for (size_t i = 0; i < every.size(); ++i) every[i] = {int(i), 1.0};
  return every;
}

}  // namespace hairceres
