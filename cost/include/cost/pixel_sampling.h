// Which pixels an iteration looks at. The objective is the mean over all
// covered pixels of every view of w_p (target - I_p)^2; a subset estimates it
// without bias when each drawn pixel carries the weight 1 / (M q_p), q_p its
// probability of being drawn.
#pragma once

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
  double weight = 1.0;  // 1 / (M q_p) times the pool size: mean 1 over draws
};

enum class PixelSampling {
  kUniform,   // every covered pixel alike
  kBalanced,  // half from the highlights (level above the pool's 90th percentile), half from the rest
};

class PixelSampler {
 public:
  PixelSampler(std::vector<PixelRef> pool, PixelSampling strategy);

  // Draws `count` pixels with replacement.
  std::vector<SampledPixel> Draw(int count, Rng& rng) const;
  // A solver's subset: Draw(count), or, when `count` is more than the pool's
  // size, every pixel once (weight 1, in pool order, no draw from `rng`)
  // rather than as many draws with duplicates.
  std::vector<SampledPixel> DrawSubset(int count, Rng& rng) const;

  const std::vector<PixelRef>& pool() const { return pool_; }
  const PixelRef& pixel(int i) const { return pool_[i]; }

 private:
  std::vector<PixelRef> pool_;
  PixelSampling strategy_;
  std::vector<int> highlights_, rest_;
};

}  // namespace hairceres
