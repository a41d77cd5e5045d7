// The estimator's settings, typed: the experiment, each solver's, and the
// final evaluation's. The command line binds them (src/cli/); the defaults
// and the measurements that chose them are in docs/estimator.md.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "cost/pixel_sampling.h"
#include "render/bcsdf.h"

namespace hairceres {

enum class Solver { kLm, kAdam };

std::string_view SolverName(Solver solver);  // "lm", "adam"
std::optional<Solver> SolverFromName(std::string_view name);
std::string_view PixelSamplingName(PixelSampling sampling);  // "uniform", "balanced"
std::optional<PixelSampling> PixelSamplingFromName(std::string_view name);

// What is fitted: the scene (empty: the built-in default experiment), its
// targets (given, or rendered at the truth), the start and the fixed set.
struct ExperimentOptions {
  std::string scene_path;
  std::string target_path;  // a single view's target image
  std::string init_path, truth_path;
  std::string fix;          // "kappa,g"
  int threads = 0;          // 0: all cores
  int target_spp = 8192;    // paths per pixel of rendered targets
  // Share of path directions drawn uniformly where the medulla scatters
  // (BcsdfConfig::defensive_fraction).
  double defensive_fraction = kDefaultDefensiveFraction;
  // False: no target is loaded or rendered (every view's target is zero),
  // for commands that only trace at given parameters (`hairceres fisher`).
  bool load_targets = true;
  // Bytes the process may use (--memory-limit); 0: the cgroup's limit, else
  // physical memory (solve/memory_budget.h).
  uint64_t memory_limit = 0;
};

// The share of the outer iterations that broad lobes first takes by default.
inline constexpr double kBroadShare = 0.3;

// Levenberg-Marquardt on stochastic pixel subsets (src/solve/lm.h).
struct LmOptions {
  int pixels = 128;            // pixels per outer iteration (with start_pixels: at most)
  // > 0: the first outer iteration draws this many pixels, and each subset
  // grows as the norm test asks (SubsetGrowth in solve/lm.h), up to `pixels`.
  int start_pixels = 0;
  int spp = 1024;              // value paths per pixel, traced once per outer iteration
  int deriv_spp = 256;         // variation paths per pixel, replayed by LM
  int inner = 3;               // Ceres LM iterations on one subset
  double step_limit = 0.1;     // box per outer iteration, fraction of each range (0: none)
  bool line_search = true;     // Ceres' projected line search after each step
  double initial_radius = 1e4;  // each subset's initial trust-region radius (Ceres' default)
  int max_outer = 50;
  int settle_window = 6;       // stopping rule (TailHasSettled); 0: never
  double settle_tolerance = 0.005;
  PixelSampling sampling = PixelSampling::kUniform;
  // Broad lobes first. For the first BroadOuter() outer iterations of a track
  // beta_m and beta_n are held above a floor that falls linearly from
  // `broad_floor` of their ranges above their lower bounds to those bounds
  // (LobeWidthFloor in solve/lm.h): a continuation from the smooth loss of
  // broad lobes, which does not depend on the start. -1: kBroadShare of
  // max_outer (15 of 50, as measured on the suites); 0: none.
  int broad_outer = -1;
  double broad_floor = 0.3;
  // > 1: a global phase first. `explore_outer` outer iterations from each of
  // `starts` starts (LmStarts in solve/lm.h), judged by a probe of
  // `explore_probe_pixels` pixels x 2 x `explore_probe_spp` paths; LM goes on
  // from the best.
  int starts = 1;
  int explore_outer = 4;
  int explore_probe_pixels = 2048;  // the probe's (solve/probe.h): 512 x 128 misjudged the seed truth
  int explore_probe_spp = 256;
  // > 0: a refinement last. `refine_outer` outer iterations on a subset of
  // `refine_pixels` pixels (more than the pool: every covered pixel once),
  // with their own paths and inner iterations and no line search, from the
  // tail average; the estimate is where they end. The tail average of
  // 128-pixel subsets sits 3-14 image bounds from a truth LM starts at; one
  // solve on the whole image 0.4-2.9 (docs/experiments/2026-12-18-estimator-budget.md).
  int refine_pixels = 0;
  int refine_outer = 1;
  int refine_spp = 1024;
  int refine_deriv_spp = 128;
  int refine_inner = 10;

  int BroadOuter() const;  // broad_outer, or its share of max_outer when -1
};

// Adam as the paper ran it (src/solve/adam.h).
struct AdamOptions {
  int batch = 16;              // pixels per step
  int spp = 8192;              // radiance paths per pixel
  int deriv_spp = 128;         // independent derivative paths per pixel
  double lr = 0.01;            // step, as a fraction of each parameter's range
  double lr_decay_steps = 25;  // the step decays as lr / (1 + step / this); 0: constant
  int steps = 0;               // 0: until the time budget
  double default_budget = 600.0;  // seconds, when the estimate gives none
};

// The final evaluation: renders at the estimate (and at the start) and the
// uncertainty. image_rel_mse's own noise falls as 1/target_spp + 1/eval_spp.
struct EvaluationOptions {
  int eval_spp = 8192;
  int initial_spp = 1024;      // at most eval_spp: the start's render is a reference only
  bool render_initial = true;  // initial.exr/png and init_image_rel_mse
  bool uncertainty = true;     // standard deviations from ceres::Covariance
  int uncertainty_spp = 0;     // paths per pixel of the uncertainty's pass; 0: --lm-deriv-spp
};

struct EstimateOptions {
  Solver solver = Solver::kLm;
  ExperimentOptions experiment;
  LmOptions lm;
  AdamOptions adam;
  EvaluationOptions evaluation;
  std::string out_dir = "out";
  uint64_t seed = 1;
  double time_budget = 0.0;    // seconds; 0: the solver's own stopping rule

  int UncertaintySpp() const;  // evaluation.uncertainty_spp, or lm.deriv_spp when 0
};

}  // namespace hairceres
