#include "solve/lm.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "cost/fur_problem.h"
#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "cost/pixel_residual.h"
#include "solve/interrupt.h"
#include "solve/stopwatch.h"

namespace hairceres {
namespace {

class StopOnInterrupt : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return Interrupted() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

ceres::Solver::Options SubsetSolverOptions(const LmOptions& o, int threads) {
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = o.inner;
  options.initial_trust_region_radius = o.initial_radius;
  // 0 trials: the projected step is taken as it is, and the trust-region
  // ratio alone accepts or rejects it.
  if (!o.line_search) options.max_num_line_search_step_size_iterations = 0;
  options.num_threads = threads;
  options.logging_type = ceres::SILENT;
  return options;
}

// The subset's residual blocks on y, from the value and variation paths
// traced at x; returns the subset's relative error at x. (t - I_V)^2 would
// estimate (t - I)^2 + Var I_V; (t - I_V)(t - I_A), of independent sets, is
// unbiased for (t - I)^2.
double AddSubsetResiduals(const Experiment& e, const std::vector<SampledPixel>& drawn,
                          const std::vector<PixelRef>& pixels, const PathRecords& value_paths,
                          const PathRecords& variation_paths, const FurParams<double>& x, const std::string& iteration,
                          NonFiniteLog* non_finite, ceres::Problem* problem, double* y,
                          std::vector<std::string>* notes) {
  double loss = 0.0;
  for (size_t j = 0; j < pixels.size(); ++j) {
    const double value = ReplayPath(*value_paths[j], x, e.setup.config);
    const double variation_at_x = ReplayPath(*variation_paths[j], x, e.setup.config);
    const double t = pixels[j].target;
    // The metric's weight at the target's level (PixelRef::level).
    const double weight = drawn[j].weight * RelativeWeight(pixels[j].level) / double(pixels.size());
    const double term = weight * (t - value) * (t - variation_at_x);
    if (!std::isfinite(term)) {
      AddNote(notes, iteration + e.DescribePixel(pixels[j]) +
                         " has a non-finite estimate or error at the current parameters (value " +
                         std::to_string(value) + ", " + std::to_string(variation_at_x) +
                         "); left out of this subset");
      continue;
    }
    loss += term;
    problem->AddResidualBlock(new PixelResidual(variation_paths[j], t + variation_at_x - value, std::sqrt(weight),
                                                e.setup.config, pixels[j], non_finite),
                              nullptr, y);
  }
  return loss;
}

}  // namespace

LmOuterStep LmOuterIteration(const Experiment& e, const LmOptions& o, const PixelSampler& sampler, Rng& rng,
                             uint64_t seed, int k, const FurParams<double>& x, std::vector<std::string>* notes) {
  LmOuterStep out;
  const std::vector<SampledPixel> drawn = sampler.Draw(o.pixels, rng);
  std::vector<PixelRef> pixels;
  for (const SampledPixel& s : drawn) pixels.push_back(sampler.pixel(s.index));
  const Stopwatch trace_clock;
  const PathRecords value_paths = TracePixels(e, pixels, x, o.spp, HashSeed(seed, {0x12, uint64_t(k)}));
  const PathRecords variation_paths = TracePixels(e, pixels, x, o.deriv_spp, HashSeed(seed, {0x13, uint64_t(k)}));
  out.trace_seconds = trace_clock.Seconds();

  ceres::Problem problem;
  FurParams<double> y = x;
  NonFiniteLog non_finite;
  const std::string iteration = "outer iteration " + std::to_string(k) + ": ";
  out.loss = AddSubsetResiduals(e, drawn, pixels, value_paths, variation_paths, x, iteration, &non_finite, &problem,
                                y.v.data(), notes);
  // The box: replayed paths stay good estimators only near the parameters
  // they were traced at.
  ConfigureFurParameterBlock(&problem, y.v.data(), e.fixed, o.step_limit);
  ceres::Solver::Options options = SubsetSolverOptions(o, e.setup.threads);
  StopOnInterrupt stop;
  options.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  if (problem.NumResidualBlocks() > 0) ceres::Solve(options, &problem, &summary);
  out.solve_seconds = summary.total_time_in_seconds;
  // Ceres rejects every trial step with a non-finite residual or Jacobian.
  if (non_finite.count() > 0) {
    AddNote(notes, iteration + "no step taken where residuals or Jacobians were non-finite: " +
                       non_finite.Summary(e.ViewNames()));
  }
  VLOG(1) << "trace " << out.trace_seconds << " s, solve " << summary.total_time_in_seconds
          << " s (of which the projected line search " << summary.line_search_total_time_in_seconds << " s, "
          << summary.num_line_search_steps << " trials), " << summary.iterations.size() - 1 << " LM iterations ("
          << summary.num_successful_steps << " successful), cost " << summary.initial_cost << " -> "
          << summary.final_cost;
  if (summary.termination_type == ceres::USER_FAILURE) AddNote(notes, iteration + summary.message);
  for (double v : y.v) out.finite = out.finite && std::isfinite(v);
  if (!out.finite) AddNote(notes, iteration + "non-finite step rejected");
  out.step = out.finite ? y : x;
  return out;
}

bool TailHasSettled(const std::vector<FurParams<double>>& iterates, const std::vector<int>& fixed, int window,
                    double tolerance) {
  const int n = int(iterates.size());
  if (window <= 0 || n < 2 * window) return false;
  for (int i : FreeParameters(fixed)) {
    double recent = 0.0, before = 0.0;
    for (int j = 0; j < window; ++j) {
      recent += iterates[n - 1 - j][i];
      before += iterates[n - 1 - window - j][i];
    }
    if (std::abs(recent - before) / window > tolerance * kFurParamBounds[i].range()) return false;
  }
  return true;
}

FurParams<double> TailAverage(const std::vector<FurParams<double>>& iterates, const FurParams<double>& init,
                              const std::vector<int>& fixed) {
  const int n = int(iterates.size());
  const int tail = std::max(1, n / 3);
  FurParams<double> mean = init;
  if (n == 0) return mean;
  for (int i : FreeParameters(fixed)) {
    double sum = 0.0;
    for (int j = n - tail; j < n; ++j) sum += iterates[j][i];
    mean[i] = std::clamp(sum / tail, kFurParamBounds[i].lower, kFurParamBounds[i].upper);
  }
  return mean;
}

SolveResult SolveLm(const Experiment& e, const LmOptions& o, uint64_t seed, double time_budget) {
  SolveResult result;
  const Stopwatch clock;
  const PixelSampler sampler(e.pool, o.sampling);
  Rng rng(HashSeed(seed, {0x11}));
  FurParams<double> x = e.init;
  std::vector<FurParams<double>> iterates;
  for (int k = 0; k < o.max_outer; ++k) {
    if (Interrupted()) break;
    if (time_budget > 0.0 && clock.Seconds() > time_budget) break;
    const LmOuterStep step = LmOuterIteration(e, o, sampler, rng, seed, k, x, &result.notes);
    result.history.push_back({clock.Seconds(), step.loss, x});
    PrintProgress("lm", k, step.loss, clock.Seconds());
    if (!step.finite) continue;
    x = step.step;
    iterates.push_back(x);
    ++result.iterations;
    if (TailHasSettled(iterates, e.fixed, o.settle_window, o.settle_tolerance)) {
      AddNote(&result.notes, "settled after " + std::to_string(k + 1) + " outer iterations");
      break;
    }
  }
  result.interrupted = Interrupted();
  result.params = TailAverage(iterates, e.init, e.fixed);
  result.wall_seconds = clock.Seconds();
  return result;
}

}  // namespace hairceres
