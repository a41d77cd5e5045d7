// Levenberg-Marquardt on stochastic pixel subsets. Each outer iteration draws
// a subset, traces its paths once at the current estimate x_k and lets Ceres'
// LM, within the bounds and a box around x_k, minimise the replayed
// residuals; the estimate is the mean of the last third of the outer iterates,
// which averages out the subsets' noise.
//
// Fitting replayed paths to the target would also fit their noise (E[(t -
// I_A(x))^2] = (t - I(x))^2 + Var I_A(x), and Var depends on x), so each pixel
// gets two independent path sets traced at x_k: value paths V, which give only
// I_V(x_k), and variation paths A, which LM replays:
//   r(x) = t - I_V(x_k) - (I_A(x) - I_A(x_k)).
// Its gradient at x_k is unbiased, so the truth is a fixed point of the outer
// iteration; the noise of I_A(x) - I_A(x_k) vanishes at x_k and acts only as a
// trust region. A fitted exposure s scales the render, r = t - s (...), and
// is a second parameter block in log space (solve/exposure.h).
// docs/estimator.md has the measurements behind each setting.
#pragma once

#include <cstdint>
#include <vector>

#include "cost/pixel_sampling.h"
#include "render/rng.h"
#include "solve/experiment.h"
#include "solve/options.h"
#include "solve/solve_result.h"

namespace hairceres {

SolveResult SolveLm(const Experiment& e, const LmOptions& options, uint64_t seed, double time_budget);

// The `count` starts of the global phase (LmOptions::starts): `init`, the
// centre of the box, then points drawn uniformly inside the bounds from
// `seed`; the `fixed` parameters keep init's values.
std::vector<FurParams<double>> LmStarts(const FurParams<double>& init, const std::vector<int>& fixed, int count,
                                        uint64_t seed);

// One outer iteration k from x (and the views' exposures): draws a subset of
// `pixels` from `sampler` with `rng`, traces, solves. `step` is x when no step was
// taken. The first iteration (k = 0) starts each fitted exposure from the
// least-squares scale of the subset's renders onto the target. Throws
// Interruption on Ctrl-C (polled in the traces, per pixel and inside Ceres'
// evaluations, the exposure blocks' too).
struct LmOuterStep {
  FurParams<double> step;
  Exposures exposure;            // per view, after the step
  bool finite = true;            // false: the step was non-finite and is rejected
  double loss = 0.0;             // the subset's variance-corrected relative error at x
  // The squared relative error of the subset's gradient at x, Var(g) / |g|^2
  // in units of each free parameter's range (the norm test's statistic).
  double gradient_noise = 0.0;
  int pixels = 0;                // the subset's pixels
  double trace_seconds = 0.0;
  double solve_seconds = 0.0;
};
// `floor`, if given, raises the subset's lower bounds (LobeWidthFloor).
LmOuterStep LmOuterIteration(const Experiment& e, const LmOptions& options, int pixels, const PixelSampler& sampler,
                             Rng& rng, uint64_t seed, int k, const FurParams<double>& x, const Exposures& exposure,
                             std::vector<std::string>* notes, const FurParams<double>* floor = nullptr);

// The lower bounds of a track's outer iteration `iteration` (0-based) with
// B = BroadOuter() > 0: the spec's lower bounds, but beta_m and beta_n at
// least lower + broad_floor * range * (1 - iteration / B). From B on, the
// spec's lower bounds.
FurParams<double> LobeWidthFloor(const LmOptions& options, int iteration);

// The pixels of the next subset, from this one's `pixels` and its gradient
// noise: the norm test of Byrd, Chin, Nocedal and Wu (2012) asks a subset
// gradient's relative error to stay below theta, Var(g) / |g|^2 <= theta^2,
// and Var(g) falls as 1 / pixels. Far from the solution pixels agree on the
// way down and a small subset finds it; near it |g| shrinks and the subset
// grows to `max_pixels`. Never shrinks.
int SubsetGrowth(int pixels, double gradient_noise, int max_pixels);
constexpr double kNormTestTheta = 0.9;

// The stopping rule: the iterates scatter around the solution with the
// subsets' noise, so LM stops when the means of the last two windows of
// `window` iterates agree to `tolerance` of every free parameter's range.
bool TailHasSettled(const std::vector<FurParams<double>>& iterates, const std::vector<int>& fixed, int window,
                    double tolerance);

// The mean of the last third of the iterates (at least one), clamped to the
// bounds; fixed parameters keep init's values bit for bit; init if none.
FurParams<double> TailAverage(const std::vector<FurParams<double>>& iterates, const FurParams<double>& init,
                              const std::vector<int>& fixed);
// The same for the exposures, in log space (where LM steps); `start` if none.
Exposures TailAverageExposures(const std::vector<Exposures>& iterates, const Exposures& start);
// The sample sd of the free parameters over the iterates TailAverage
// averages; null for fixed ones and with fewer than two such iterates. The
// iterates wander over many outer iterations, so the sd of their mean is
// close to their own sd, not a sqrt(n) smaller
// (docs/experiments/2026-12-18-calibration.md).
std::array<std::optional<double>, kNumFurParams> TailScatter(const std::vector<FurParams<double>>& iterates,
                                                             const std::vector<int>& fixed);

}  // namespace hairceres
