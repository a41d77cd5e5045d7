#include "solve/lm.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include <ceres/ceres.h>
#include <glog/logging.h>

#include "cost/fur_problem.h"
#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "cost/pixel_residual.h"
#include "solve/interrupt.h"
#include "solve/probe.h"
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

// The subset's pixels with their two path sets' values at x.
struct Subset {
  std::vector<SampledPixel> drawn;
  std::vector<PixelRef> pixels;
  PathRecords value_paths, variation_paths;
  std::vector<double> value, variation_at_x;  // I_V(x), I_A(x)
};

// Each fitted group's exposure at x, from the subset: the minimiser over s of
// the unbiased loss sum w (t - s I_V)(t - s I_A) of two independent path sets,
// s = sum w t (I_V + I_A) / (2 sum w I_V I_A). A least-squares fit of t to
// one noisy I would shrink s by I^2 / (I^2 + Var I) (errors in variables:
// 0.23 for a true 0.3 at 256 paths per pixel on the tiny scene), one of t / s
// to I would inflate it by the photo's own noise (0.37). The exposure is
// fitted so at every outer iteration and held while Ceres solves for the ten
// parameters: at the fixed point both are stationary points of the unbiased
// loss.
void FitExposures(const Experiment& e, const Subset& s, Exposures* exposure) {
  for (size_t group = 0; group < e.exposure_groups.size(); ++group) {
    const ExposureGroup& g = e.exposure_groups[group];
    if (!g.fitted) continue;
    double tv = 0.0, vv = 0.0;
    for (size_t j = 0; j < s.pixels.size(); ++j) {
      if (e.view_group[s.pixels[j].view] != int(group)) continue;
      const double w = s.drawn[j].weight * RelativeWeight(s.pixels[j].level);
      const double t = s.pixels[j].target, v = s.value[j], a = s.variation_at_x[j];
      if (!std::isfinite(v) || !std::isfinite(a)) continue;
      tv += w * t * (v + a);
      vv += 2.0 * w * v * a;
    }
    if (!(vv > 0.0) || !(tv > 0.0)) continue;
    const double scale = std::clamp(tv / vv, kMinExposure, kMaxExposure);
    for (int v : g.views) (*exposure)[v] = scale;
  }
}

// The subset's residual blocks on y, from the value and variation paths
// traced at x; returns the subset's relative error at x. (t - s I_V)^2 would
// estimate (t - s I)^2 + s^2 Var I_V; (t - s I_V)(t - s I_A), of independent
// sets, is unbiased for (t - s I)^2.
double AddSubsetResiduals(const Experiment& e, const Subset& s, const Exposures& exposure,
                          const std::string& iteration, NonFiniteLog* non_finite, ceres::Problem* problem, double* y,
                          std::vector<const PixelResidual*>* blocks, std::vector<std::string>* notes) {
  double loss = 0.0;
  for (size_t j = 0; j < s.pixels.size(); ++j) {
    const PixelRef& px = s.pixels[j];
    const double value = s.value[j], variation_at_x = s.variation_at_x[j];
    const double t = px.target, scale = exposure[px.view];
    // The metric's weight at the target's level (PixelRef::level).
    const double weight = s.drawn[j].weight * RelativeWeight(px.level) / double(s.pixels.size());
    const double term = weight * (t - scale * value) * (t - scale * variation_at_x);
    if (!std::isfinite(term)) {
      AddNote(notes, iteration + e.DescribePixel(px) +
                         " has a non-finite estimate or error at the current parameters (value " +
                         std::to_string(value) + ", " + std::to_string(variation_at_x) + "); left out of this subset");
      continue;
    }
    loss += term;
    // r(x) = t - s (I_V(x_k) + I_A(x) - I_A(x_k)). Once interrupted, every
    // evaluation fails: Ceres rejects the step and the callback aborts.
    auto* block = new PixelResidual(s.variation_paths[j], t / scale + variation_at_x - value,
                                    std::sqrt(weight) * scale, e.setup.config, px, non_finite, Interrupted);
    problem->AddResidualBlock(block, nullptr, y);
    blocks->push_back(block);
  }
  return loss;
}

// Var(g) / |g|^2 of the subset's gradient at x, over the free parameters in
// units of their ranges. Pixel j's block carries sqrt(w_j / n), so n r_j J_j
// estimates the image's gradient and the subset's gradient is their mean. The
// Jet replays are those Ceres' first evaluation then takes from each block's
// memo. Infinite when fewer than two pixels or a zero gradient.
double GradientNoise(const Experiment& e, const std::vector<const PixelResidual*>& blocks,
                     const FurParams<double>& x) {
  const size_t n = blocks.size();
  std::vector<std::array<double, kNumFurParams>> z(n);
  std::vector<char> finite(n, 0);
  ParallelForInterruptible(e, n, [&](size_t j) {
    const double* parameters[] = {x.v.data()};
    double r = 0.0, row[kNumFurParams];
    double* jacobians[] = {row};
    if (!blocks[j]->Evaluate(parameters, &r, jacobians)) return true;  // Ceres rejects the subset's steps
    for (int i = 0; i < kNumFurParams; ++i) z[j][i] = double(n) * r * row[i] * kFurParamBounds[i].range();
    finite[j] = 1;
    return true;
  }, "gradient noise interrupted");
  double variance = 0.0, squared_norm = 0.0;
  const double m = double(std::count(finite.begin(), finite.end(), 1));
  if (m < 2.0) return std::numeric_limits<double>::infinity();
  for (int i : FreeParameters(e.fixed)) {
    double sum = 0.0, sum_sq = 0.0;
    for (size_t j = 0; j < n; ++j) {
      if (!finite[j]) continue;
      sum += z[j][i];
      sum_sq += z[j][i] * z[j][i];
    }
    const double mean = sum / m;
    variance += std::max(0.0, (sum_sq - m * mean * mean) / (m - 1.0)) / m;  // of the mean
    squared_norm += mean * mean;
  }
  return squared_norm > 0.0 ? variance / squared_norm : std::numeric_limits<double>::infinity();
}

Subset DrawAndTrace(const Experiment& e, const LmOptions& o, int pixels, const PixelSampler& sampler, Rng& rng,
                    uint64_t seed, int k, const FurParams<double>& x) {
  Subset s;
  s.drawn = sampler.DrawSubset(pixels, rng);
  for (const SampledPixel& d : s.drawn) s.pixels.push_back(sampler.pixel(d.index));
  s.value_paths = TracePixels(e, s.pixels, x, o.spp, HashSeed(seed, {0x12, uint64_t(k)}));
  s.variation_paths = TracePixels(e, s.pixels, x, o.deriv_spp, HashSeed(seed, {0x13, uint64_t(k)}));
  s.value = ReplayPixels(e, s.value_paths, x);
  s.variation_at_x = ReplayPixels(e, s.variation_paths, x);
  return s;
}

}  // namespace

LmOuterStep LmOuterIteration(const Experiment& e, const LmOptions& o, int pixels, const PixelSampler& sampler,
                             Rng& rng, uint64_t seed, int k, const FurParams<double>& x, const Exposures& exposure,
                             std::vector<std::string>* notes, const FurParams<double>* floor) {
  LmOuterStep out;
  const Stopwatch trace_clock;
  const Subset subset = DrawAndTrace(e, o, pixels, sampler, rng, seed, k, x);
  out.pixels = int(subset.pixels.size());
  out.trace_seconds = trace_clock.Seconds();
  Exposures at_x = exposure;
  FitExposures(e, subset, &at_x);

  ceres::Problem problem;
  FurParams<double> y = x;
  NonFiniteLog non_finite;
  const std::string iteration = "outer iteration " + std::to_string(k) + ": ";
  std::vector<const PixelResidual*> blocks;
  out.loss = AddSubsetResiduals(e, subset, at_x, iteration, &non_finite, &problem, y.v.data(), &blocks, notes);
  out.gradient_noise = GradientNoise(e, blocks, x);
  // The box: replayed paths stay good estimators only near the parameters
  // they were traced at.
  ConfigureFurParameterBlock(&problem, y.v.data(), e.fixed, o.step_limit, floor ? floor->v.data() : nullptr);
  ceres::Solver::Options options = SubsetSolverOptions(o, e.setup.threads);
  StopOnInterrupt stop;
  options.callbacks.push_back(&stop);
  ceres::Solver::Summary summary;
  VLOG(1) << iteration << "traced in " << out.trace_seconds << " s; solving " << problem.NumResidualBlocks()
          << " residual blocks; gradient noise Var(g) / |g|^2 " << out.gradient_noise;
  if (problem.NumResidualBlocks() > 0) ceres::Solve(options, &problem, &summary);
  // Interrupted, the residuals fail and the callback aborts: no step.
  if (Interrupted()) throw Interruption("outer iteration interrupted");
  out.solve_seconds = summary.total_time_in_seconds;
  // Ceres rejects every trial step with a non-finite residual or Jacobian.
  if (non_finite.count() > 0) {
    AddNote(notes, iteration + "no step taken where residuals or Jacobians were non-finite: " +
                       non_finite.Summary(e.ViewNames()));
  }
  VLOG(1) << "trace " << out.trace_seconds << " s, solve " << summary.total_time_in_seconds
          << " s (of which the projected line search " << summary.line_search_total_time_in_seconds << " s, "
          << summary.num_line_search_steps << " trials), " << summary.iterations.size() - 1 << " LM iterations ("
          << summary.num_successful_steps << " successful), " << summary.num_jacobian_evaluations
          << " Jacobian evaluations (" << summary.jacobian_evaluation_time_in_seconds << " s), "
          << summary.num_residual_evaluations << " residual evaluations (" << summary.residual_evaluation_time_in_seconds
          << " s), cost " << summary.initial_cost << " -> " << summary.final_cost;
  if (summary.termination_type == ceres::USER_FAILURE) AddNote(notes, iteration + summary.message);
  for (double v : y.v) out.finite = out.finite && std::isfinite(v);
  if (!out.finite) AddNote(notes, iteration + "non-finite step rejected");
  out.step = out.finite ? y : x;
  out.exposure = at_x;
  return out;
}

FurParams<double> LobeWidthFloor(const LmOptions& o, int iteration) {
  CHECK_GE(iteration, 0);
  FurParams<double> floor;
  for (int i = 0; i < kNumFurParams; ++i) floor[i] = kFurParamBounds[i].lower;
  const int broad_outer = o.BroadOuter();
  if (iteration >= broad_outer) return floor;
  const double left = 1.0 - double(iteration) / double(broad_outer);
  for (int i : {kBetaM, kBetaN}) floor[i] += o.broad_floor * kFurParamBounds[i].range() * left;
  return floor;
}

int SubsetGrowth(int pixels, double gradient_noise, int max_pixels) {
  CHECK_GE(pixels, 1);
  CHECK_GE(max_pixels, pixels);
  const double wanted = std::ceil(pixels * gradient_noise / (kNormTestTheta * kNormTestTheta));
  if (!(wanted < double(max_pixels))) return max_pixels;  // NaN and infinity too
  return std::max(pixels, int(wanted));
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

namespace {
// The iterates the estimate averages: the last third, at least one.
int TailLength(size_t iterates) { return std::max(1, int(iterates) / 3); }
}  // namespace

FurParams<double> TailAverage(const std::vector<FurParams<double>>& iterates, const FurParams<double>& init,
                              const std::vector<int>& fixed) {
  const int n = int(iterates.size());
  const int tail = TailLength(iterates.size());
  FurParams<double> mean = init;
  if (n == 0) return mean;
  for (int i : FreeParameters(fixed)) {
    double sum = 0.0;
    for (int j = n - tail; j < n; ++j) sum += iterates[j][i];
    mean[i] = std::clamp(sum / tail, kFurParamBounds[i].lower, kFurParamBounds[i].upper);
  }
  return mean;
}

Exposures TailAverageExposures(const std::vector<Exposures>& iterates, const Exposures& start) {
  const int n = int(iterates.size());
  if (n == 0) return start;
  const int tail = TailLength(iterates.size());
  Exposures mean(start.size());
  for (size_t v = 0; v < start.size(); ++v) {
    double sum = 0.0;  // in log space, where LM steps
    for (int j = n - tail; j < n; ++j) sum += std::log(iterates[j][v]);
    mean[v] = std::exp(sum / tail);
  }
  return mean;
}

std::array<std::optional<double>, kNumFurParams> TailScatter(const std::vector<FurParams<double>>& iterates,
                                                             const std::vector<int>& fixed) {
  std::array<std::optional<double>, kNumFurParams> sd;
  const int n = int(iterates.size());
  const int tail = TailLength(iterates.size());
  if (tail < 2) return sd;
  for (int i : FreeParameters(fixed)) {
    double sum = 0.0, squares = 0.0;
    for (int j = n - tail; j < n; ++j) sum += iterates[j][i];
    const double mean = sum / tail;
    for (int j = n - tail; j < n; ++j) squares += (iterates[j][i] - mean) * (iterates[j][i] - mean);
    sd[i] = std::sqrt(squares / (tail - 1));
  }
  return sd;
}

namespace {

// One chain of outer iterations from a start.
struct LmTrack {
  FurParams<double> x;
  Exposures exposure;
  int pixels = 0;
  std::vector<FurParams<double>> iterates;
  std::vector<Exposures> exposure_iterates;
  std::vector<HistoryRow> history;
  bool settled = false;
};

LmTrack StartTrack(const Experiment& e, const LmOptions& o, const FurParams<double>& start) {
  LmTrack t;
  t.x = start;
  t.exposure = e.StartExposures();
  t.pixels = o.start_pixels > 0 ? std::min(o.start_pixels, o.pixels) : o.pixels;
  return t;
}

// Whether the solve must stop before another outer iteration.
bool MustStop(const Stopwatch& clock, double time_budget) {
  return Interrupted() || (time_budget > 0.0 && clock.Seconds() > time_budget);
}

// Runs up to `count` outer iterations of the track; *k numbers every outer
// iteration of the solve (its seeds). False once interrupted or out of time.
bool AdvanceTrack(const Experiment& e, const LmOptions& o, const PixelSampler& sampler, Rng& rng, uint64_t seed,
                  int count, const char* label, const Stopwatch& clock, double time_budget, int* k, LmTrack* t,
                  std::vector<std::string>* notes) {
  for (int n = 0; n < count && !t->settled; ++n) {
    if (MustStop(clock, time_budget)) return false;
    const int j = int(t->iterates.size());
    const bool broad = j < o.BroadOuter();
    const FurParams<double> floor = LobeWidthFloor(o, j);
    if (broad) {
      for (int i : FreeParameters(e.fixed)) t->x[i] = std::max(t->x[i], floor[i]);
    }
    LmOuterStep step;
    try {
      step = LmOuterIteration(e, o, t->pixels, sampler, rng, seed, *k, t->x, t->exposure, notes,
                              broad ? &floor : nullptr);
    } catch (const Interruption&) {
      return false;  // the iteration is incomplete: the estimate is that of the finished ones
    }
    t->history.push_back({clock.Seconds(), step.loss, t->x, step.exposure});
    PrintProgress(label, (*k)++, step.loss, clock.Seconds());
    if (!step.finite) continue;
    if (t->pixels < o.pixels) {
      t->pixels = SubsetGrowth(t->pixels, step.gradient_noise, o.pixels);
      VLOG(1) << "next subset: " << t->pixels << " pixels";
    }
    t->x = step.step;
    t->exposure = step.exposure;
    t->iterates.push_back(t->x);
    t->exposure_iterates.push_back(t->exposure);
    if (TailHasSettled(t->iterates, e.fixed, o.settle_window, o.settle_tolerance)) {
      AddNote(notes, "settled after " + std::to_string(*k) + " outer iterations");
      t->settled = true;
    }
  }
  return true;
}

// The global phase: `explore_outer` outer iterations from each of LmStarts,
// then the track whose end has the lowest probe loss (common pixels and path
// seeds for every end, so their differences carry little noise) is the one
// LM goes on with. Its rows before the choice are stamped with the time of
// the choice: only then is it the solver's estimate.
LmTrack ExploreStarts(const Experiment& e, const LmOptions& o, const PixelSampler& sampler, Rng& rng, uint64_t seed,
                      const Stopwatch& clock, double time_budget, int* k, SolveResult* result) {
  const std::vector<FurParams<double>> starts = LmStarts(e.init, e.fixed, o.starts, seed);
  std::vector<LmTrack> tracks;  // tracks[i] from starts[i]
  for (size_t i = 0; i < starts.size(); ++i) {
    tracks.push_back(StartTrack(e, o, starts[i]));
    const std::string label = "lm start " + std::to_string(i + 1);
    if (!AdvanceTrack(e, o, sampler, rng, seed, o.explore_outer, label.c_str(), clock, time_budget, k, &tracks[i],
                      &result->notes)) {
      break;
    }
  }
  // Only tracks with a finished step are judged.
  std::vector<size_t> judged;
  std::vector<Solution> ends;
  for (size_t i = 0; i < tracks.size(); ++i) {
    if (tracks[i].iterates.empty()) continue;
    judged.push_back(i);
    ends.push_back({tracks[i].x, tracks[i].exposure});
  }
  if (judged.empty()) return StartTrack(e, o, e.init);
  std::vector<double> losses(tracks.size(), std::numeric_limits<double>::quiet_NaN());
  bool probed = false;
  if (judged.size() > 1 && !Interrupted()) {
    try {
      const std::vector<double> l =
          ProbeLosses(e, ends, {o.explore_probe_pixels, o.explore_probe_spp, HashSeed(seed, {0x14})});
      for (size_t j = 0; j < judged.size(); ++j) losses[judged[j]] = l[j];
      probed = true;
    } catch (const Interruption&) {
    }
  }
  size_t best = judged.front();
  std::string summary = "starts' probe losses after " + std::to_string(o.explore_outer) + " outer iterations:";
  for (size_t i = 0; i < tracks.size(); ++i) {
    summary += " " + std::to_string(i + 1) + ": " + std::to_string(losses[i]);
    if (std::isfinite(losses[i]) && !(losses[i] >= losses[best])) best = i;
  }
  if (!probed) summary = "the starts were not judged (interrupted, out of time or a single finished track)";
  AddNote(&result->notes, summary + "; going on from start " + std::to_string(best + 1) + " " +
                              FurParamsToJson(starts[best]).dump());
  for (HistoryRow& row : tracks[best].history) row.seconds = clock.Seconds();
  return std::move(tracks[best]);
}

// The refinement: from the tail average, outer iterations on a large subset
// of pixels with their own paths; the estimate is where the last finished one
// ends. Skipped, and the tail average kept, once interrupted or out of time.
void Refine(const Experiment& e, const LmOptions& o, const PixelSampler& sampler, Rng& rng, uint64_t seed,
            const Stopwatch& clock, double time_budget, int* k, LmTrack* track, SolveResult* result) {
  if (MustStop(clock, time_budget)) return;  // nothing to announce
  LmOptions r = o;
  r.pixels = o.refine_pixels;
  r.start_pixels = 0;
  r.spp = o.refine_spp;
  r.deriv_spp = o.refine_deriv_spp;
  r.inner = o.refine_inner;
  r.settle_window = 0;
  r.broad_outer = 0;
  // On light1's whole image the projected line search took 32-54 s of a
  // 35-59 s solve; without it the solve took 12-15 s, and no estimate moved
  // by more than 0.6% of a range.
  r.line_search = false;
  LmTrack refined;
  refined.x = result->params;
  refined.exposure = result->exposure;
  refined.pixels = o.refine_pixels;
  // On the whole image one iteration traces as much as some 40 outer ones: say so first.
  const int pixels = std::min(o.refine_pixels, int(e.pool.size()));
  std::fprintf(stderr, "lm refine: %d pixels x (%d + %d) paths, %d Ceres iterations, %d outer iterations...\n",
               pixels, r.spp, r.deriv_spp, r.inner, o.refine_outer);
  AdvanceTrack(e, r, sampler, rng, seed, o.refine_outer, "lm refine", clock, time_budget, k, &refined,
               &result->notes);
  track->history.insert(track->history.end(), refined.history.begin(), refined.history.end());
  if (refined.iterates.empty()) return;
  result->params = refined.x;
  result->exposure = refined.exposure;
  result->scatter = {};  // one whole-image solve: no iterates to measure it by
  result->iterations += int(refined.iterates.size());
  AddNote(&result->notes, "refined on " + std::to_string(pixels) + " pixels (" +
                              std::to_string(refined.iterates.size()) + " outer iterations)");
}

}  // namespace

std::vector<FurParams<double>> LmStarts(const FurParams<double>& init, const std::vector<int>& fixed, int count,
                                        uint64_t seed) {
  CHECK_GE(count, 1);
  std::vector<FurParams<double>> starts = {init};
  Rng rng(HashSeed(seed, {0x15}));
  for (int i = 1; i < count; ++i) {
    FurParams<double> p = i == 1 ? BoundsCentre() : UniformInBounds(rng);
    for (int f : fixed) p[f] = init[f];
    starts.push_back(p);
  }
  return starts;
}

SolveResult SolveLm(const Experiment& e, const LmOptions& o, uint64_t seed, double time_budget) {
  SolveResult result;
  const Stopwatch clock;
  const PixelSampler sampler(e.pool, o.sampling);
  Rng rng(HashSeed(seed, {0x11}));
  int k = 0;
  LmTrack track = o.starts > 1 ? ExploreStarts(e, o, sampler, rng, seed, clock, time_budget, &k, &result)
                               : StartTrack(e, o, e.init);
  AdvanceTrack(e, o, sampler, rng, seed, o.max_outer - int(track.iterates.size()), "lm", clock, time_budget, &k,
               &track, &result.notes);
  result.params = TailAverage(track.iterates, e.init, e.fixed);
  result.exposure = TailAverageExposures(track.exposure_iterates, e.StartExposures());
  result.scatter = TailScatter(track.iterates, e.fixed);
  result.iterations = int(track.iterates.size());
  if (o.refine_pixels > 0) Refine(e, o, sampler, rng, seed, clock, time_budget, &k, &track, &result);
  result.history = std::move(track.history);
  result.interrupted = Interrupted();
  result.wall_seconds = clock.Seconds();
  return result;
}

}  // namespace hairceres
