// Which pixels an iteration looks at. The objective is the mean over all
// covered pixels of every view of w_p (target - I_p)^2; a subset estimates it
// without bias when each drawn pixel carries the weight 1 / (M q_p), q_p its
// probability of being drawn.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/rng.h"

namespace hairceres {

struct PixelRef {
  int view = 0;
  int x = 0;
  int y = 0;
  double target = 0.0;
  // The target's mean over the 3x3 pixels around: a level with a ninth of
  // the target's noise, for weights and highlight classes. Weighting by the
  // pixel's own noisy target would favour pixels whose noise is low.
  double level = 0.0;
};

struct SampledPixel {
  int index = 0;        // into the pool
  // 1 / (M q_p) times the pool size, times a block's share (below): mean 1
  // over draws.
  double weight = 1.0;
};

// Pixels held elsewhere, in a range: a block's.
struct PixelRange {
  const PixelRef* first = nullptr;
  size_t size = 0;
  const PixelRef* begin() const { return first; }
  const PixelRef* end() const { return first + size; }
};

enum class PixelSampling {
  kUniform,   // every covered pixel alike
  kBalanced,  // half from the highlights (level above the pool's 90th percentile), half from the rest
};

// With block_side > 1 the sampler draws blocks: the covered pixels of each
// view grouped into block_side x block_side tiles, a coarse level of the
// image. A block is one residual of the mean of its pixels: its target and
// level are its pixels' means, and its weight carries its share, members /
// (mean members), so that the subset estimates the image's block-averaged
// objective (1/N) sum_b n_b w_b (t_b - I_b)^2 without bias. The average of a
// block's pixels' paths has a fraction of a pixel's noise, in its residual
// and in its Jacobian, at the same paths per pixel.
class PixelSampler {
 public:
  PixelSampler(std::vector<PixelRef> pool, PixelSampling strategy, int block_side = 1);

  // Draws `count` pixels with replacement.
  std::vector<SampledPixel> Draw(int count, Rng& rng) const;
  // A solver's subset: Draw(count), or, when `count` is more than the pool's
  // size, every pixel once (weight 1, in pool order, no draw from `rng`)
  // rather than as many draws with duplicates.
  std::vector<SampledPixel> DrawSubset(int count, Rng& rng) const;

  // The drawn items: pixels, or each block as its first pixel's view and
  // position with its pixels' mean target and level.
  const std::vector<PixelRef>& pool() const { return pool_; }
  const PixelRef& pixel(int i) const { return pool_[i]; }
  // The pixels of item i: itself when block_side is 1.
  PixelRange members(int i) const;

 private:
  double Share(int i) const { return share_.empty() ? 1.0 : share_[i]; }

  std::vector<PixelRef> pool_;
  // Blocks only: their pixels, block after block, block i's from
  // member_begin_[i] to member_begin_[i + 1]; and members / mean members.
  std::vector<PixelRef> member_pixels_;
  std::vector<size_t> member_begin_;
  std::vector<double> share_;
  PixelSampling strategy_;
  std::vector<int> highlights_, rest_;
};

}  // namespace hairceres
