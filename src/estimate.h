// The estimator: recovers the ten fur parameters from target images of a
// known groom under known lights, with the paper's Adam baseline or
// Levenberg-Marquardt on stochastic pixel subsets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cost/pixel_sampling.h"
#include "render/bcsdf.h"
#include "render/fur_params.h"

namespace CLI {
class App;
}

namespace hairceres {

struct EstimateOptions {
  std::string solver = "lm";  // "lm" or "adam"
  std::string scene_path;     // empty: the default experiment
  std::string target_path;    // a single view's target image
  std::string init_path, truth_path;
  std::string fix;            // "kappa,g"
  std::string out_dir = "out";
  uint64_t seed = 1;
  int threads = 0;
  double time_budget = 0.0;   // seconds; 0: the solver's own stopping rule

  // Levenberg-Marquardt on stochastic subsets.
  // Few pixels, many variation paths: noisy variation paths shrink LM's steps
  // (their noise acts as a trust region), which slowed convergence more than
  // fewer pixels did; measurements in the README.
  int lm_pixels = 128;        // pixels per outer iteration
  // Many value paths: fitting their glint noise drove the lobes sharp (from
  // the truth, beta_m 2.05 -> 0.5, its bound, within 30 s at 128; README).
  int lm_spp = 1024;          // value paths per pixel, traced once per outer iteration
  int lm_deriv_spp = 256;     // variation paths per pixel, replayed by LM
  int lm_inner = 3;           // LM iterations on one subset's replayed residuals
  // Box trust region per outer iteration (fraction of range): on the default
  // experiment 0.05 halved image_rel_mse (0.065 -> 0.032) against none, and
  // 0.1 reached Adam's final loss 2-3x sooner than 0.05, with lower parameter
  // RMS errors on seeds 1-3 (README, "The box").
  double lm_step_limit = 0.1;
  // With bounds, Ceres follows every trust-region step with a projected
  // Armijo line search whose cubic interpolation evaluates the Jacobians at
  // each trial, the first included; it took most of each solve. Quadratic
  // interpolation, which needs only the cost (a scratch flag, not kept), was
  // no faster on seeds 1-3 (80-91 s against 84-87 s) and left kappa 24-53%
  // off. Without the search
  // (with a smaller initial radius for damping) LM reached Adam's final loss
  // 3-4x sooner, but ended with kappa further off on two of three seeds
  // (README, "Where LM's time goes").
  bool lm_line_search = true;
  double lm_initial_radius = 1e4;  // Ceres' default
  // 50 rather than 40: on the default experiment (seeds 1-3, 105-117 s on 2
  // cores) kappa 10.0 / 17.8 / 7.1% of its range off against 9.5 / 21.7 / 7.8%,
  // and 3 / 5 / 1 parameters not closer than the paper's estimate against
  // 5 / 6 / 2: the medulla's valley is still being descended at 40 (README).
  int lm_max_outer = 50;
  int lm_settle_window = 6;   // stopping rule (TailHasSettled)
  double lm_settle_tolerance = 0.005;
  // Uniform: the metric's weight 1 / (t^2 + 0.01) favours the dim pixels,
  // which balanced sampling draws at 0.56 times the uniform rate (README).
  std::string sampling = "uniform";  // or "balanced"

  // Adam, as the paper ran it.
  int batch = 16;
  int spp = 8192;             // radiance samples per pixel
  int deriv_spp = 128;        // independent derivative samples per pixel
  double lr = 0.01;           // fraction of each parameter's bound range per unit step
  double lr_decay_steps = 25; // the step decays as lr / (1 + step / this); 0: constant
  int adam_steps = 0;         // 0: until the time budget (default 600 s)

  // Paths' fraction of defensive (uniform) directions where the medulla
  // scatters (BcsdfConfig::defensive_fraction).
  double defensive_fraction = kDefaultDefensiveFraction;

  // Target and final evaluation renders. image_rel_mse's noise is about
  // 13.8 (1/target_spp + 1/eval_spp) on the default experiment (the pixels'
  // relative variance per path; README, "The noise floor"): 0.0034 at these,
  // against 0.027 at 1024 each, so that the metric measures the estimate and
  // not the renders. The initial values' render is only a reference: it
  // uses at most initial_spp.
  int target_spp = 8192;
  int eval_spp = 8192;
  int initial_spp = 1024;
  // Parts of the final evaluation that the reports skip where a run would
  // repeat them (the initial values' render) or not use them.
  bool render_initial = true;  // initial.exr/png and init_image_rel_mse
  bool uncertainty = true;     // standard deviations from ceres::Covariance
};

void AddEstimateOptions(CLI::App& app, EstimateOptions* options);

// Runs one estimate and writes result.json, history.csv and the images into
// options.out_dir. Returns the exit status (130 when interrupted).
int RunEstimate(const EstimateOptions& options);

// A fixed yardstick for parameters, common to both solvers (whose own losses
// use different pixels and samples): `pixels` pixels drawn once, uniformly
// from the covered pool, each with two independent sets of `spp` paths. The
// loss is
//   pool/all pixels * mean_j (t_j - I1_j)(t_j - I2_j) / (t_j^2 + 0.01),
// an unbiased estimate of image_rel_mse without the evaluation render's own
// noise (the product of independent errors has the squared error's mean).
// Each point gets its own paths, traced there with the same seeds: unbiased
// everywhere. Replaying paths traced once at the truth instead, as this
// probe first did, is smoother from point to point but wrong by several
// 0.001 already at LM's late iterates and negative at Adam's distant ones,
// where the importance weights spread (README, "The common loss"). Its
// noise is about sqrt(2 b^2 s / spp + s^2 / spp^2) / sqrt(pixels) for a
// relative bias b and a relative variance per path s (13.8 on the default
// experiment): 0.0015 at 2048 pixels and 256 paths, measured between two
// probe seeds.
struct ProbeOptions {
  int pixels = 2048;
  int spp = 256;
  uint64_t seed = 0x9be;
};

// Adds --probe-pixels, --probe-spp and --probe-seed (compare, sweep, probe).
void AddProbeOptions(CLI::App& app, ProbeOptions* probe);

// The probe loss of each of `points` on the experiment `options` describes
// (scene, target, truth, threads). Throws Interruption on Ctrl-C.
std::vector<double> ProbeLosses(const EstimateOptions& options,
                                const std::vector<FurParams<double>>& points,
                                const ProbeOptions& probe);

}  // namespace hairceres
