#include "cost/pixel_sampling.h"

#include <algorithm>
#include <map>
#include <tuple>

#include <glog/logging.h>

namespace hairceres {
namespace {

// The pool's pixels grouped by tile of each view, tiles in order of their
// first pixel in the pool.
std::vector<std::vector<PixelRef>> GroupIntoBlocks(const std::vector<PixelRef>& pool, int side) {
  std::vector<std::vector<PixelRef>> blocks;
  std::map<std::tuple<int, int, int>, size_t> index;
  for (const PixelRef& p : pool) {
    const auto key = std::make_tuple(p.view, p.x / side, p.y / side);
    auto [it, inserted] = index.try_emplace(key, blocks.size());
    if (inserted) blocks.emplace_back();
    blocks[it->second].push_back(p);
  }
  return blocks;
}

PixelRef BlockMean(const std::vector<PixelRef>& members) {
  PixelRef mean = members.front();
  mean.target = mean.level = 0.0;
  for (const PixelRef& p : members) {
    mean.target += p.target;
    mean.level += p.level;
  }
  mean.target /= double(members.size());
  mean.level /= double(members.size());
  return mean;
}

}  // namespace

PixelSampler::PixelSampler(std::vector<PixelRef> pool, PixelSampling strategy, int block_side)
    : strategy_(strategy) {
  CHECK(!pool.empty());
  CHECK_GE(block_side, 1);
  if (block_side == 1) {
    pool_ = std::move(pool);
  } else {
    const std::vector<std::vector<PixelRef>> blocks = GroupIntoBlocks(pool, block_side);
    const double mean_members = double(pool.size()) / double(blocks.size());
    for (const std::vector<PixelRef>& m : blocks) {
      pool_.push_back(BlockMean(m));
      share_.push_back(double(m.size()) / mean_members);
      member_begin_.push_back(member_pixels_.size());
      member_pixels_.insert(member_pixels_.end(), m.begin(), m.end());
    }
    member_begin_.push_back(member_pixels_.size());
  }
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
      s.weight = Share(s.index);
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
    out[k].weight =
        Share(out[k].index) * double(count) * double(stratum.size()) / (n * (highlight ? count_h : count_r));
  }
  return out;
}

PixelRange PixelSampler::members(int i) const {
  if (member_begin_.empty()) return {&pool_[i], 1};
  return {member_pixels_.data() + member_begin_[i], member_begin_[i + 1] - member_begin_[i]};
}

std::vector<SampledPixel> PixelSampler::DrawSubset(int count, Rng& rng) const {
  if (size_t(count) <= pool_.size()) return Draw(count, rng);
  std::vector<SampledPixel> every(pool_.size());
  for (size_t i = 0; i < every.size(); ++i) every[i] = {int(i), Share(int(i))};
  return every;
}

}  // namespace hairceres
