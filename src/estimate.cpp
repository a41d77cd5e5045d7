#include "estimate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>

#include <CLI/CLI.hpp>
#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <glog/logging.h>
#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "commands.h"
#include "interrupt.h"
#include "cost/fur_problem.h"
#include "cost/jacobian_noise.h"
#include "cost/medulla_range.h"
#include "cost/parameter_block.h"
#include "cost/pixel_residual.h"
#include "render/image_io.h"
#include "render/render_image.h"
#include "render/scene_setup.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Jet10 = ceres::Jet<double, kNumFurParams>;

// The floor of the relative error metric, image_rel_mse's 0.01.
constexpr double kRelativeFloor = 0.01;
// Seeds of the target and final-evaluation renders (distinct streams).
constexpr uint64_t kTargetSeed = 0x7a79e7;
constexpr uint64_t kEvalSeed = 0xe7a1;

// A render with a non-finite pixel: reported with its coordinates, never
// written or averaged over.
class NonFiniteRender : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Notes go into result.json and, as they happen, to the log.
void AddNote(std::vector<std::string>* notes, std::string note) {
  LOG(WARNING) << note;
  notes->push_back(std::move(note));
}

double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Everything an estimate works on: the scene, one tracer per view, the target
// images and the pool of pixels the groom covers.
struct Experiment {
  SceneSetup setup;
  std::vector<std::unique_ptr<PathTracer>> tracers;
  std::vector<Image> targets;
  std::vector<PixelRef> pool;
  std::optional<FurParams<double>> truth;
  FurParams<double> init;
  std::vector<int> fixed;   // --fix and frozen_by_effects, sorted
  std::vector<int> frozen_by_effects;  // shown by no active effect
  bool is_default = false;
  std::string target_cache_note;
};

std::string DefaultScenePath() {
  return (fs::path(HAIRCERES_SOURCE_DIR) / "data" / "scenes" / "default.json").string();
}

// Pixels whose camera rays can reach a fibre (16 stratified rays); the others
// see only the background, whatever the parameters.
std::vector<PixelRef> CoveredPixels(const Experiment& e) {
  std::vector<PixelRef> pool;
  for (size_t v = 0; v < e.setup.scene.views.size(); ++v) {
    const Camera& cam = e.setup.scene.views[v].camera;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        bool covered = false;
        for (int k = 0; k < 16 && !covered; ++k) {
          const Ray r = cam.GenerateRay(x + (k % 4 + 0.5) / 4.0, y + (k / 4 + 0.5) / 4.0);
          covered = e.setup.fibers
                        ->Intersect(r.origin.cast<float>(), r.dir.cast<float>())
                        .has_value();
        }
        if (covered) {
          const Image& t = e.targets[v];
          double sum = 0.0;
          int n = 0;
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
              const int xx = x + dx, yy = y + dy;
              if (xx < 0 || yy < 0 || xx >= cam.width || yy >= cam.height) continue;
              sum += t.at(xx, yy, 0);
              ++n;
            }
          }
          pool.push_back({int(v), x, y, double(t.at(x, y, 0)), sum / n});
        }
      }
    }
  }
  return pool;
}

std::string HexHash(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Image RenderImageAt(const Experiment& e, int view, const FurParams<double>& p, int spp,
                    uint64_t seed, const char* what, EffectEnergy* energy = nullptr) {
  ImageRenderOptions options;
  options.spp = spp;
  options.seed = seed;
  options.threads = e.setup.threads;
  int last = -1;
  const std::string name = e.setup.scene.views[view].name;
  options.progress = [&](double f) {
    const int percent = int(100.0 * f);
    if (percent / 10 == last / 10) return;
    last = percent;
    std::fprintf(stderr, "\r%s %s (%d spp): %3d%%", what, name.c_str(), spp, percent);
  };
  std::fprintf(stderr, "\r%s %s (%d spp):   0%%", what, name.c_str(), spp);
  options.cancelled = Interrupted;
  ImageRenderResult r = RenderViewImage(*e.tracers[view], p, e.setup.config, options);
  if (r.cancelled) {
    std::fprintf(stderr, "\r%s %s (%d spp): interrupted\n", what, name.c_str(), spp);
    throw Interruption(std::string(what) + " render interrupted");
  }
  std::fprintf(stderr, "\r%s %s (%d spp): done in %.1f s\n", what, name.c_str(), spp,
               r.trace_seconds);
  if (r.num_non_finite > 0) {
    throw NonFiniteRender(std::string(what) + " render, " + r.NonFiniteMessage(name));
  }
  if (energy) energy->Add(r.energy);
  return std::move(r.radiance);
}

// The target of each view: the given image, or a render at the truth with
// many samples, cached by (scene file, truth, samples, seed).
void LoadTargets(const EstimateOptions& o, Experiment* e) {
  const auto& views = e->setup.scene.views;
  if (!o.target_path.empty() && views.size() != 1) {
    throw InputError("--target: the scene has " + std::to_string(views.size()) +
                     " views; give each view's target in the scene file");
  }
  const std::string scene_text = ReadText(e->setup.scene.path);
  for (size_t v = 0; v < views.size(); ++v) {
    const View& view = views[v];
    const std::string path = !o.target_path.empty() ? o.target_path : view.target_path;
    if (!path.empty()) {
      try {
        e->targets.push_back(ReadLuminanceImage(path, view.camera.width, view.camera.height));
      } catch (const ImageError& err) {
        throw InputError(err.what());
      }
      continue;
    }
    if (!e->truth) {
      throw InputError(e->setup.scene.path + ": view '" + view.name +
                       "' has no target: give --target, a \"target\" in the scene, or --truth");
    }
    std::ostringstream key;
    // The target depends on what is simulated (v3: effects), not only the
    // scene file, and its noise on how paths sample (v4: the defensive share),
    // so that a run on a fresh machine reproduces one on a machine with a cache.
    key << "target-v4|" << scene_text << "|" << v << "|" << o.target_spp << "|" << kTargetSeed
        << "|" << e->setup.effects.Summary() << "|defensive " << std::setprecision(17)
        << e->setup.config.defensive();
    for (int i = 0; i < kNumFurParams; ++i) key << "|" << std::setprecision(17) << (*e->truth)[i];
    const fs::path cache_dir = fs::path(MedullaProfiles::DefaultCacheDir()) / "targets";
    const fs::path cached = cache_dir / ("target_" + HexHash(key.str()) + ".exr");
    if (fs::exists(cached)) {
      try {
        e->targets.push_back(ReadLuminanceImage(cached.string(), view.camera.width,
                                                view.camera.height));
        e->target_cache_note = "target loaded from " + cached.string();
        continue;
      } catch (const ImageError&) {
        LOG(WARNING) << "Re-rendering the unreadable cached target " << cached;
      }
    }
    Image target = [&] {
      try {
        return RenderImageAt(*e, int(v), *e->truth, o.target_spp, kTargetSeed, "target");
      } catch (const NonFiniteRender& err) {
        throw InputError(e->setup.scene.path + ": " + err.what() + " at the truth");
      }
    }();
    std::error_code ec;
    fs::create_directories(cache_dir, ec);
    try {
      WriteImage(cached.string(), target);
      e->target_cache_note = "target rendered and cached in " + cached.string();
    } catch (const ImageError& err) {
      LOG(WARNING) << "Cannot cache the target: " << err.what();
    }
    e->targets.push_back(std::move(target));
  }
}

Experiment SetUpExperiment(const EstimateOptions& o) {
  Experiment e;
  e.is_default = o.scene_path.empty();
  const std::string scene_path = e.is_default ? DefaultScenePath() : o.scene_path;
  if (!o.truth_path.empty()) e.truth = LoadFurParams(o.truth_path);
  else if (e.is_default) e.truth = SeedTruth();
  e.init = !o.init_path.empty() ? LoadFurParams(o.init_path) : SeedInitial();
  e.fixed = ParseFixedParameters(o.fix);
  // The effects follow from what cannot change: the fixed parameters, and a
  // kappa of 0 in the start or the truth (fibres without medulla); the pilot
  // runs at the start.
  KnownParams known;
  known.values = e.init;
  for (int i : e.fixed) known.known[i] = true;
  if (e.init.kappa() == 0.0 || (e.truth && e.truth->kappa() == 0.0)) {
    known.known[kKappa] = true;
    known.values[kKappa] = 0.0;
  }
  // Built over the range the bounds and the fixed parameters can reach.
  e.setup = SetUpScene(scene_path, o.threads, ReachableMedullaRange(e.init, e.fixed), known);
  e.setup.config.defensive_fraction = o.defensive_fraction;
  // Parameters that no simulated effect shows are frozen at their start
  // (kappa at 0 without the medulla).
  if (!e.setup.effects.medulla) e.init[kKappa] = 0.0;
  const std::array<bool, kNumFurParams> shown =
      ParametersShown(e.setup.effects.lobes, e.setup.effects.medulla);
  for (int i = 0; i < kNumFurParams; ++i) {
    if (shown[i] || std::binary_search(e.fixed.begin(), e.fixed.end(), i)) continue;
    e.frozen_by_effects.push_back(i);
  }
  e.fixed.insert(e.fixed.end(), e.frozen_by_effects.begin(), e.frozen_by_effects.end());
  std::sort(e.fixed.begin(), e.fixed.end());

  for (size_t v = 0; v < e.setup.scene.views.size(); ++v) {
    e.tracers.push_back(std::make_unique<PathTracer>(*e.setup.fibers, e.setup.scene.views[v],
                                                     int(v), e.setup.scene.background,
                                                     e.setup.config, e.setup.render_settings));
  }
  LoadTargets(o, &e);
  e.pool = CoveredPixels(e);
  if (e.pool.empty()) throw InputError(scene_path + ": the groom covers no pixel of any view");
  return e;
}

// Traces the paths of the sampled pixels at p, in parallel; deterministic.
std::vector<std::shared_ptr<const PathRecord>> TracePixels(const Experiment& e,
                                                           const std::vector<PixelRef>& pixels,
                                                           const FurParams<double>& p, int spp,
                                                           uint64_t seed) {
  std::vector<std::shared_ptr<const PathRecord>> records(pixels.size());
  tbb::task_arena arena(e.setup.threads);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), pixels.size(), [&](size_t k) {
      auto record = std::make_shared<PathRecord>();
      RenderCounters counters;
      const PixelRef& px = pixels[k];
      // Each draw gets its own stream, so a pixel drawn twice is traced twice.
      e.tracers[px.view]->TracePixel(px.x, px.y, p, spp, HashSeed(seed, {k}), record.get(),
                                     &counters);
      records[k] = std::move(record);
    });
  });
  return records;
}

double RelativeWeight(double target) { return 1.0 / (target * target + kRelativeFloor); }

std::vector<std::string> ViewNames(const Experiment& e) {
  std::vector<std::string> names;
  for (const View& view : e.setup.scene.views) names.push_back(view.name);
  return names;
}

// "view 'front' pixel (12, 30)".
std::string DescribePixel(const Experiment& e, const PixelRef& px) {
  return "view '" + e.setup.scene.views[px.view].name + "' pixel (" + std::to_string(px.x) + ", " +
         std::to_string(px.y) + ")";
}

struct HistoryRow {
  double seconds;
  double loss;
  FurParams<double> params;
};

struct SolveResult {
  FurParams<double> params;
  std::vector<HistoryRow> history;
  int iterations = 0;
  double wall_seconds = 0.0;
  bool interrupted = false;
  std::vector<std::string> notes;
};

class StopOnInterrupt : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return Interrupted() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

void PrintProgress(const char* solver, int iteration, double loss, double seconds) {
  std::fprintf(stderr, "%s iteration %4d  loss %.4e  %7.1f s\n", solver, iteration, loss, seconds);
}

// The stopping rule: the iterates scatter around the solution with the
// subsets' noise, so LM stops when the means of the last two windows of
// `window` iterates agree to `tolerance` of every free parameter's range.
bool TailHasSettled(const std::vector<FurParams<double>>& iterates, const std::vector<int>& fixed,
                    int window, double tolerance) {
  const int n = int(iterates.size());
  if (window <= 0 || n < 2 * window) return false;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (std::binary_search(fixed.begin(), fixed.end(), i)) continue;
    double recent = 0.0, before = 0.0;
    for (int j = 0; j < window; ++j) {
      recent += iterates[n - 1 - j][i];
      before += iterates[n - 1 - window - j][i];
    }
    if (std::abs(recent - before) / window > tolerance * kFurParamBounds[i].range()) return false;
  }
  return true;
}

// Levenberg-Marquardt on stochastic pixel subsets: each outer iteration draws
// a subset, traces its paths once at the current estimate and lets Ceres' LM
// (with the bounds) minimise the replayed residuals; the estimate is the mean
// of the last third of the outer iterates, which averages out the subsets'
// noise.
//
// Decorrelation. Fitting replayed paths to the target also fits their noise:
// E[(t - I_A(x))^2] = (t - I(x))^2 + Var I_A(x), and Var depends on x, so the
// minimiser drifts toward parameters that render with less noise. Each pixel
// therefore gets two independent path sets traced at the current estimate
// x_k: `lm_spp` value paths V, which only give the pixel's value I_V(x_k), and
// `lm_deriv_spp` variation paths A, which are replayed by LM:
//
//   r(x) = t - I_V(x_k) - (I_A(x) - I_A(x_k)),
//
// that is PixelResidual on A with the target shifted by I_A(x_k) - I_V(x_k).
// Its gradient at x_k, -(t - I_V) dI_A, is unbiased, so the truth is a fixed
// point of the outer iteration; the noise Var(I_A(x) - I_A(x_k)) that remains
// vanishes at x_k and only acts as a trust region. Value paths are never
// replayed, so they are cheap: many of them make the residual precise, few
// variation paths keep LM's replays fast.
SolveResult SolveLm(const EstimateOptions& o, const Experiment& e) {
  SolveResult result;
  const auto start = Clock::now();
  const PixelSampler sampler(e.pool, o.sampling == "uniform" ? PixelSampling::kUniform
                                                             : PixelSampling::kBalanced);
  Rng rng(HashSeed(o.seed, {0x11}));
  FurParams<double> x = e.init;
  std::vector<FurParams<double>> iterates;
  StopOnInterrupt stop;
  for (int k = 0; k < o.lm_max_outer; ++k) {
    if (Interrupted()) break;
    if (o.time_budget > 0.0 && SecondsSince(start) > o.time_budget) break;
    const std::vector<SampledPixel> drawn = sampler.Draw(o.lm_pixels, rng);
    std::vector<PixelRef> pixels;
    for (const SampledPixel& s : drawn) pixels.push_back(sampler.pixel(s.index));
    const auto trace_start = Clock::now();
    const auto value_paths = TracePixels(e, pixels, x, o.lm_spp, HashSeed(o.seed, {0x12, uint64_t(k)}));
    const auto variation_paths =
        TracePixels(e, pixels, x, o.lm_deriv_spp, HashSeed(o.seed, {0x13, uint64_t(k)}));
    const double trace_seconds = SecondsSince(trace_start);

    ceres::Problem::Options problem_options;
    ceres::Problem problem(problem_options);
    FurParams<double> y = x;
    // The subset's relative error at x, from the value paths: (t - I_V)^2
    // estimates (t - I)^2 + Var I_V; the variance is subtracted with the
    // variation paths' independent estimate, (t - I_V)(t - I_A) being unbiased.
    double loss = 0.0;
    NonFiniteLog non_finite;
    const std::string iteration = "outer iteration " + std::to_string(k) + ": ";
    for (size_t j = 0; j < pixels.size(); ++j) {
      const double value = ReplayPath(*value_paths[j], x, e.setup.config);
      const double variation_at_x = ReplayPath(*variation_paths[j], x, e.setup.config);
      const double t = pixels[j].target;
      // The metric's weight 1 / (level^2 + 0.01) (see PixelRef::level).
      const double weight =
          drawn[j].weight * RelativeWeight(pixels[j].level) / double(pixels.size());
      const double term = weight * (t - value) * (t - variation_at_x);
      if (!std::isfinite(term)) {
        AddNote(&result.notes, iteration + DescribePixel(e, pixels[j]) +
                                   " has a non-finite estimate or error at the current parameters"
                                   " (value " + std::to_string(value) + ", " +
                                   std::to_string(variation_at_x) + "); left out of this subset");
        continue;
      }
      loss += term;
      problem.AddResidualBlock(new PixelResidual(variation_paths[j], t + variation_at_x - value,
                                                 std::sqrt(weight), e.setup.config, pixels[j],
                                                 &non_finite),
                               nullptr, y.v.data());
    }
    // The box trust region: replayed paths stay good estimators only near
    // the parameters they were traced at (their importance weights grow
    // heavy-tailed toward sharper lobes), so a subset may move each parameter
    // by at most lm_step_limit of its range.
    ConfigureFurParameterBlock(&problem, y.v.data(), e.fixed, o.lm_step_limit);
    ceres::Solver::Options options;
    options.minimizer_type = ceres::TRUST_REGION;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = o.lm_inner;
    options.initial_trust_region_radius = o.lm_initial_radius;
    // 0 trials: the projected step is taken as it is, and the trust-region
    // ratio alone accepts or rejects it.
    if (!o.lm_line_search) options.max_num_line_search_step_size_iterations = 0;
    options.num_threads = e.setup.threads;
    options.logging_type = ceres::SILENT;
    options.callbacks.push_back(&stop);
    ceres::Solver::Summary summary;
    if (problem.NumResidualBlocks() > 0) ceres::Solve(options, &problem, &summary);
    // Ceres rejects every trial step with a non-finite residual or Jacobian.
    if (non_finite.count() > 0) {
      AddNote(&result.notes, iteration + "no step taken where residuals or Jacobians were "
                                         "non-finite: " + non_finite.Summary(ViewNames(e)));
    }
    result.history.push_back({SecondsSince(start), loss, x});
    PrintProgress("lm", k, loss, SecondsSince(start));
    VLOG(1) << "trace " << trace_seconds << " s, solve " << summary.total_time_in_seconds
            << " s (of which the projected line search " << summary.line_search_total_time_in_seconds
            << " s, " << summary.num_line_search_steps << " trials), " << summary.iterations.size() - 1
            << " LM iterations ("
            << summary.num_successful_steps << " successful), cost " << summary.initial_cost
            << " -> " << summary.final_cost;
    if (summary.termination_type == ceres::USER_FAILURE) {
      AddNote(&result.notes, iteration + summary.message);
    }
    bool finite = true;
    for (double v : y.v) finite = finite && std::isfinite(v);
    if (!finite) {
      AddNote(&result.notes, iteration + "non-finite step rejected");
      continue;
    }
    x = y;
    iterates.push_back(x);
    ++result.iterations;
    if (TailHasSettled(iterates, e.fixed, o.lm_settle_window, o.lm_settle_tolerance)) {
      AddNote(&result.notes, "settled after " + std::to_string(k + 1) + " outer iterations");
      break;
    }
  }
  result.interrupted = Interrupted();
  // Tail average of the outer iterates (fixed parameters stay bit-identical).
  const int n = int(iterates.size());
  const int tail = std::max(1, n / 3);
  FurParams<double> mean = e.init;
  if (n > 0) {
    for (int i = 0; i < kNumFurParams; ++i) {
      if (std::binary_search(e.fixed.begin(), e.fixed.end(), i)) continue;
      double sum = 0.0;
      for (int j = n - tail; j < n; ++j) sum += iterates[j][i];
      mean[i] = std::clamp(sum / tail, kFurParamBounds[i].lower, kFurParamBounds[i].upper);
    }
  }
  result.params = mean;
  result.wall_seconds = SecondsSince(start);
  return result;
}

// Adam as the paper ran it: each step draws `batch` random pixels, estimates
// their radiance with `spp` paths and their derivatives with `deriv_spp`
// independent paths, forms the gradient of the squared-error loss, takes an
// Adam step (per parameter, scaled by its bound range) and projects it onto
// the bounds.
SolveResult SolveAdam(const EstimateOptions& o, const Experiment& e) {
  SolveResult result;
  const auto start = Clock::now();
  const double budget = o.time_budget > 0.0 ? o.time_budget : 600.0;
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(o.seed, {0x21}));
  FurParams<double> x = e.init;
  constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEpsilon = 1e-8;
  std::array<double, kNumFurParams> m{}, v{};
  BcsdfConfig config = e.setup.config;
  for (int step = 0; o.adam_steps <= 0 || step < o.adam_steps; ++step) {
    if (Interrupted() || SecondsSince(start) > budget) break;
    const std::vector<SampledPixel> drawn = sampler.Draw(o.batch, rng);
    std::vector<PixelRef> pixels;
    for (const SampledPixel& s : drawn) pixels.push_back(sampler.pixel(s.index));
    const auto radiance = TracePixels(e, pixels, x, o.spp, HashSeed(o.seed, {0x22, uint64_t(step)}));
    const auto derivative =
        TracePixels(e, pixels, x, o.deriv_spp, HashSeed(o.seed, {0x23, uint64_t(step)}));
    FurParams<Jet10> xj;
    for (int i = 0; i < kNumFurParams; ++i) xj[i] = Jet10(x[i], i);
    std::array<double, kNumFurParams> grad{};
    double loss = 0.0;
    for (size_t j = 0; j < pixels.size(); ++j) {
      const double value = ReplayPath(*radiance[j], x, config);
      const Jet10 d = ReplayPath(*derivative[j], xj, config);
      const double r = pixels[j].target - value;
      const double term = r * r * RelativeWeight(pixels[j].level) / double(pixels.size());
      bool finite = std::isfinite(term) && std::isfinite(d.a);
      for (int i = 0; i < kNumFurParams; ++i) finite = finite && std::isfinite(r * d.v[i]);
      if (!finite) {
        AddNote(&result.notes, "step " + std::to_string(step) + ": " + DescribePixel(e, pixels[j]) +
                                   " has a non-finite estimate or derivative; left out of this step");
        continue;
      }
      loss += term;
      for (int i = 0; i < kNumFurParams; ++i) grad[i] += -2.0 * r * d.v[i] / double(pixels.size());
    }
    result.history.push_back({SecondsSince(start), loss, x});
    if (step % 10 == 0) PrintProgress("adam", step, loss, SecondsSince(start));
    bool finite = true;
    for (double g : grad) finite = finite && std::isfinite(g);
    if (!finite) {
      AddNote(&result.notes, "step " + std::to_string(step) + ": non-finite gradient rejected");
      continue;
    }
    const double t = step + 1.0;
    // A step that decays as 1/(1 + step/lr_decay_steps): Robbins-Monro, so
    // that the noise of 16-pixel gradients averages out instead of moving
    // the estimate on (with a constant step it never settled; README).
    const double lr = o.lr_decay_steps > 0 ? o.lr / (1.0 + step / o.lr_decay_steps) : o.lr;
    for (int i = 0; i < kNumFurParams; ++i) {
      if (std::binary_search(e.fixed.begin(), e.fixed.end(), i)) continue;
      m[i] = kBeta1 * m[i] + (1.0 - kBeta1) * grad[i];
      v[i] = kBeta2 * v[i] + (1.0 - kBeta2) * grad[i] * grad[i];
      const double m_hat = m[i] / (1.0 - std::pow(kBeta1, t));
      const double v_hat = v[i] / (1.0 - std::pow(kBeta2, t));
      x[i] -= lr * kFurParamBounds[i].range() * m_hat / (std::sqrt(v_hat) + kEpsilon);
    }
    ProjectOntoBounds(x.v.data());
    for (int i : e.fixed) x[i] = e.init[i];
    ++result.iterations;
  }
  result.interrupted = Interrupted();
  result.params = x;
  result.wall_seconds = SecondsSince(start);
  return result;
}

// Standard deviations from ceres::Covariance at the solution, on a fresh
// subset, widened by the factor by which the noise of its Jacobians
// overstates their information (cost/jacobian_noise.h); null for fixed
// parameters and for those the images cannot determine (their direction lies
// in the near-null space of J, or of J^T J without its noise).
std::array<std::optional<double>, kNumFurParams> Uncertainty(const EstimateOptions& o,
                                                             const Experiment& e,
                                                             const FurParams<double>& p,
                                                             std::vector<std::string>* undetermined,
                                                             std::vector<std::string>* notes) {
  std::array<std::optional<double>, kNumFurParams> sd;
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(o.seed, {0x31}));
  const int count = std::min<int>(2048, int(e.pool.size()) * 4);
  const std::vector<SampledPixel> drawn = sampler.Draw(count, rng);
  std::vector<PixelRef> pixels;
  for (const SampledPixel& s : drawn) pixels.push_back(sampler.pixel(s.index));
  const auto records = TracePixels(e, pixels, p, o.lm_deriv_spp, HashSeed(o.seed, {0x32}));
  FurParams<double> y = p;
  ceres::Problem problem;
  NonFiniteLog non_finite;
  for (size_t j = 0; j < pixels.size(); ++j) {
    const double scale = std::sqrt(RelativeWeight(pixels[j].level) / double(pixels.size()));
    problem.AddResidualBlock(new PixelResidual(records[j], pixels[j].target, scale, e.setup.config,
                                               pixels[j], &non_finite),
                             nullptr, y.v.data());
  }
  // A non-finite pixel makes the covariance fail: say which one.
  const auto report_non_finite = [&] {
    if (non_finite.count() > 0) {
      AddNote(notes, "uncertainty not computed: " + non_finite.Summary(ViewNames(e)));
    }
  };
  ConfigureFurParameterBlock(&problem, y.v.data(), e.fixed);
  if (int(e.fixed.size()) == kNumFurParams) return sd;

  // With the Jacobian: ceres::Covariance does not survive a non-finite one.
  double cost = 0.0;
  std::vector<double> residuals;
  ceres::CRSMatrix jacobian;
  if (!problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals, nullptr, &jacobian)) {
    report_non_finite();
    return sd;
  }
  std::vector<int> free;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (!std::binary_search(e.fixed.begin(), e.fixed.end(), i)) free.push_back(i);
  }

  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::DENSE_SVD;
  cov_options.null_space_rank = -1;
  cov_options.min_reciprocal_condition_number = 1e-14;
  cov_options.num_threads = e.setup.threads;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{y.v.data(), y.v.data()}};
  if (!covariance.Compute(blocks, &problem)) {
    report_non_finite();
    return sd;
  }
  double c[kNumFurParams * kNumFurParams];
  covariance.GetCovarianceBlock(y.v.data(), y.v.data(), c);
  // Ceres assumes unit residual variance; scale by the residuals' own.
  const double dof = std::max(1.0, double(residuals.size()) - double(free.size()));
  double rss = 0.0;
  for (double r : residuals) rss += r * r;
  const double sigma2 = rss / dof;
  // The Jacobians and their noise, from each pixel's paths replayed one by
  // one: JacobianNoiseFactors leaves out the near-null space of J^T J (where
  // the images cannot determine a parameter) and that of J^T J without its
  // noise.
  std::vector<PixelInformation> per_pixel(pixels.size());
  {
    FurParams<Jet10> pj;
    for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
    const BcsdfParams<Jet10> prepared = PrepareBcsdfParams(pj, e.setup.config);
    tbb::task_arena arena(e.setup.threads);
    arena.execute([&] {
      tbb::parallel_for(size_t(0), pixels.size(), [&](size_t j) {
        std::vector<Jet10> path_values;
        ReplayPath(*records[j], prepared, nullptr, &path_values);
        per_pixel[j].AddPixel(path_values, RelativeWeight(pixels[j].level) / double(pixels.size()));
      });
    });
  }
  PixelInformation information;
  for (const PixelInformation& one : per_pixel) information.Add(one);
  const std::array<std::optional<double>, kNumFurParams> widen =
      JacobianNoiseFactors(information, e.fixed);
  for (int i : free) {
    const double var = c[i * kNumFurParams + i] * sigma2;
    if (!(var >= 0.0) || !std::isfinite(var) || !widen[i]) {
      undetermined->push_back(std::string(kFurParamNames[i]));
      continue;
    }
    sd[i] = std::sqrt(var) * *widen[i];
  }
  return sd;
}

nlohmann::json ParamsJson(const FurParams<double>& p) { return FurParamsToJson(p); }

std::string ViewFile(const Experiment& e, const std::string& stem, int view, const char* ext) {
  const bool several = e.setup.scene.views.size() > 1;
  return stem + (several ? "_" + e.setup.scene.views[view].name : std::string()) + ext;
}

// Renders every view at p with the evaluation seed, writes <stem>.exr/.png per
// view into out and returns image_rel_mse: the mean over all pixels of all
// views of (I - I_target)^2 / (I_target^2 + 0.01).
double EvaluateAndWrite(const Experiment& e, const FurParams<double>& p, int spp,
                        const fs::path& out, const std::string& stem,
                        EffectEnergy* energy = nullptr) {
  double sum = 0.0;
  size_t count = 0;
  for (size_t v = 0; v < e.targets.size(); ++v) {
    const Image image = RenderImageAt(e, int(v), p, spp, kEvalSeed, stem.c_str(), energy);
    const Image& target = e.targets[v];
    for (size_t k = 0; k < target.pixels.size(); ++k) {
      const double d = double(image.pixels[k]) - double(target.pixels[k]);
      sum += d * d * RelativeWeight(target.pixels[k]);
      ++count;
    }
    WriteImage((out / ViewFile(e, stem, int(v), ".exr")).string(), image);
    WriteImage((out / ViewFile(e, stem, int(v), ".png")).string(), image);
  }
  return sum / double(std::max<size_t>(1, count));
}

}  // namespace

void AddEstimateOptions(CLI::App& app, EstimateOptions* o) {
  app.add_option("--solver", o->solver, "lm (default) or adam")
      ->check(CLI::IsMember({"lm", "adam"}));
  app.add_option("--scene", o->scene_path, "Scene file (default: the built-in experiment)");
  app.add_option("--target", o->target_path, "Target image of a single-view scene");
  app.add_option("--init", o->init_path, "Initial parameters (default: the seed's)");
  app.add_option("--truth", o->truth_path, "True parameters, if known (renders the target)");
  app.add_option("--fix", o->fix, "Parameters held fixed, e.g. kappa,g");
  app.add_option("--out", o->out_dir, "Output folder");
  app.add_option("--seed", o->seed, "Random seed");
  app.add_option("--threads", o->threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--time-budget", o->time_budget, "Seconds of estimation at most")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  app.add_option("--lm-pixels", o->lm_pixels, "LM: pixels per outer iteration")
      ->check(CLI::Range(1, 1 << 22));
  app.add_option("--lm-spp", o->lm_spp, "LM: value paths per pixel")->check(CLI::Range(1, 1 << 20));
  app.add_option("--lm-deriv-spp", o->lm_deriv_spp, "LM: variation (Jacobian) paths per pixel")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--lm-inner", o->lm_inner, "LM: iterations per subset")->check(CLI::Range(1, 1000));
  app.add_option("--lm-outer", o->lm_max_outer, "LM: outer iterations at most")
      ->check(CLI::Range(1, 100000));
  app.add_option("--defensive-sampling", o->defensive_fraction,
                 "Fraction of sampled path directions drawn uniformly where the medulla scatters")
      ->check(CLI::Range(0.0, 0.9));
  app.add_option("--lm-step-limit", o->lm_step_limit,
                 "LM: largest move per outer iteration, as a fraction of each range (0: none)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--lm-line-search", o->lm_line_search,
                 "LM: Ceres' projected line search after each step (on or off)");
  app.add_option("--lm-initial-radius", o->lm_initial_radius,
                 "LM: initial trust-region radius of each subset's solve")
      ->check(CLI::PositiveNumber & FiniteNumber());
  app.add_option("--lm-settle-window", o->lm_settle_window,
                 "LM: stop when the means of the last two windows of this many iterates agree (0: never)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--lm-settle-tolerance", o->lm_settle_tolerance,
                 "LM: that agreement, as a fraction of each parameter's range")
      ->check(CLI::PositiveNumber);
  app.add_option("--sampling", o->sampling, "LM pixel sampling: uniform (default) or balanced")
      ->check(CLI::IsMember({"balanced", "uniform"}));
  app.add_option("--batch", o->batch, "Adam: pixels per step")->check(CLI::Range(1, 1 << 20));
  app.add_option("--spp", o->spp, "Adam: radiance paths per pixel")->check(CLI::Range(1, 1 << 24));
  app.add_option("--deriv-spp", o->deriv_spp, "Adam: derivative paths per pixel")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--lr", o->lr, "Adam: step, as a fraction of each bound range")
      ->check(CLI::PositiveNumber & FiniteNumber());
  app.add_option("--lr-decay-steps", o->lr_decay_steps,
                 "Adam: the step decays as lr / (1 + step / this); 0 keeps it constant")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  app.add_option("--adam-steps", o->adam_steps, "Adam: steps at most (0: time budget)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--target-spp", o->target_spp, "Paths per pixel of rendered targets")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--eval-spp", o->eval_spp, "Paths per pixel of the final evaluation render")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--initial-spp", o->initial_spp,
                 "Paths per pixel of the initial values' render, at most --eval-spp")
      ->check(CLI::Range(1, 1 << 24));
}

void AddProbeOptions(CLI::App& app, ProbeOptions* probe) {
  app.add_option("--probe-pixels", probe->pixels, "Pixels of the common loss measure")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--probe-spp", probe->spp, "Paths per pixel of each of its two path sets")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--probe-seed", probe->seed, "Seed of the probe's pixels and paths");
}

int RunEstimate(const EstimateOptions& o) {
  std::error_code ec;
  const bool out_dir_existed = fs::exists(o.out_dir, ec);
  fs::create_directories(o.out_dir, ec);
  if (ec || !fs::is_directory(o.out_dir)) {
    throw InputError(o.out_dir + ": cannot create the output folder");
  }
  // Ctrl-C from here on keeps the best estimate so far (or, during the
  // target render, leaves nothing).
  const InterruptHandler interrupt_handler;
  Experiment e = [&] {
    try {
      // Fail now, not after the estimate, if the folder is not writable.
      CheckOutputPath((fs::path(o.out_dir) / "result.json").string());
      return SetUpExperiment(o);
    } catch (...) {
      if (!out_dir_existed) fs::remove(o.out_dir, ec);  // only if still empty
      throw;
    }
  }();
  std::fprintf(stderr, "%s; %zu covered pixels in %zu view(s)\n",
               e.is_default ? "default experiment" : e.setup.scene.path.c_str(), e.pool.size(),
               e.setup.scene.views.size());
  std::fprintf(stderr, "effects: %s\n", e.setup.effects.Summary().c_str());
  if (!e.target_cache_note.empty()) std::fprintf(stderr, "%s\n", e.target_cache_note.c_str());
  if (!e.frozen_by_effects.empty()) {
    std::string names;
    for (int i : e.frozen_by_effects) names += (names.empty() ? "" : ", ") + std::string(kFurParamNames[i]);
    std::fprintf(stderr, "effects: not estimated (no simulated effect shows them): %s\n",
                 names.c_str());
  }

  SolveResult result = o.solver == "adam" ? SolveAdam(o, e) : SolveLm(o, e);

  // Final evaluation: render at the estimate (and at the initial values, for
  // comparison) with their own seed; the relative error against the target
  // over every pixel of every view.
  const fs::path out(o.out_dir);
  std::optional<double> rel_mse, init_rel_mse;
  const int initial_spp = std::min(o.eval_spp, o.initial_spp);
  std::array<std::optional<double>, kNumFurParams> sd;
  std::vector<std::string> undetermined;
  // A render with a non-finite pixel is not written; a note names the pixel.
  const auto evaluate = [&](const FurParams<double>& p, const char* stem, int spp,
                            std::optional<double>* rel, EffectEnergy* energy = nullptr) {
    try {
      rel->emplace(EvaluateAndWrite(e, p, spp, out, stem, energy));
    } catch (const NonFiniteRender& err) {
      AddNote(&result.notes, std::string(err.what()) + "; not written");
    }
  };
  std::optional<EffectEnergy> estimate_energy;
  if (!result.interrupted) try {
    if (o.render_initial) evaluate(e.init, "initial", initial_spp, &init_rel_mse);
    EffectEnergy energy;
    evaluate(result.params, "estimate", o.eval_spp, &rel_mse, &energy);
    if (rel_mse) estimate_energy = energy;
    if (o.uncertainty) sd = Uncertainty(o, e, result.params, &undetermined, &result.notes);
    if (!undetermined.empty()) {
      std::string names;
      for (const std::string& n : undetermined) names += (names.empty() ? "" : ", ") + n;
      std::fprintf(stderr,
                   "warning: the images cannot determine %s (uncertainty null: J is near-singular "
                   "along them, or their sampling noise outweighs their signal there)\n",
                   names.c_str());
    }
  } catch (const Interruption&) {
    rel_mse.reset();  // Ctrl-C during the final evaluation: the estimate itself is kept
  }
  result.interrupted = result.interrupted || Interrupted();
  for (size_t v = 0; v < e.targets.size(); ++v) {
    WriteImage((out / ViewFile(e, "target", int(v), ".exr")).string(), e.targets[v]);
    WriteImage((out / ViewFile(e, "target", int(v), ".png")).string(), e.targets[v]);
  }

  std::ostringstream csv;
  // Full precision, so that frozen parameters read back bit-identical.
  csv << std::setprecision(17) << "seconds,loss";
  for (auto name : kFurParamNames) csv << "," << name;
  csv << "\n";
  for (const HistoryRow& row : result.history) {
    csv << row.seconds << "," << row.loss;
    for (double v : row.params.v) csv << "," << v;
    csv << "\n";
  }
  WriteFileAtomically((out / "history.csv").string(), csv.str());

  nlohmann::json uncertainty = nlohmann::json::object();
  for (int i = 0; i < kNumFurParams; ++i) {
    uncertainty[std::string(kFurParamNames[i])] =
        sd[i] ? nlohmann::json(*sd[i]) : nlohmann::json(nullptr);
  }
  nlohmann::json j = {
      {"solver", o.solver},
      {"params", ParamsJson(result.params)},
      {"init", ParamsJson(e.init)},
      {"truth", e.truth ? ParamsJson(*e.truth) : nlohmann::json(nullptr)},
      {"uncertainty", uncertainty},
      {"image_rel_mse", rel_mse ? nlohmann::json(*rel_mse) : nlohmann::json(nullptr)},
      {"init_image_rel_mse", init_rel_mse ? nlohmann::json(*init_rel_mse) : nlohmann::json(nullptr)},
      {"wall_seconds", result.wall_seconds},
      {"iterations", result.iterations},
      {"interrupted", result.interrupted},
      {"history", "history.csv"},
  };
  j["settings"] = {{"scene", e.setup.scene.path},  {"seed", o.seed},
                   {"threads", e.setup.threads},   {"fixed", nlohmann::json::array()},
                   {"lm_pixels", o.lm_pixels},     {"lm_spp", o.lm_spp},
                   {"lm_deriv_spp", o.lm_deriv_spp},
                   {"lm_inner", o.lm_inner},
                   {"lm_step_limit", o.lm_step_limit},
                   {"lm_line_search", o.lm_line_search},
                   {"lm_initial_radius", o.lm_initial_radius},
                   {"lm_settle_window", o.lm_settle_window},
                   {"lm_settle_tolerance", o.lm_settle_tolerance},       {"lm_max_outer", o.lm_max_outer},
                   {"sampling", o.sampling},       {"defensive_sampling", o.defensive_fraction},
                   {"batch", o.batch},
                   {"spp", o.spp},                 {"deriv_spp", o.deriv_spp},
                   {"lr", o.lr},                   {"lr_decay_steps", o.lr_decay_steps},
                   {"target_spp", o.target_spp},   {"eval_spp", o.eval_spp},
                   {"initial_spp", initial_spp},
                   {"time_budget", o.time_budget}};
  for (int i : e.fixed) {
    if (std::binary_search(e.frozen_by_effects.begin(), e.frozen_by_effects.end(), i)) continue;
    j["settings"]["fixed"].push_back(std::string(kFurParamNames[i]));
  }
  // What was simulated and why, with each effect's share of the estimate's
  // image energy (null if the final render did not run).
  j["effects"] = EffectsToJson(e.setup.effects, estimate_energy ? &*estimate_energy : nullptr);
  j["frozen_by_effects"] = nlohmann::json::array();
  for (int i : e.frozen_by_effects) j["frozen_by_effects"].push_back(std::string(kFurParamNames[i]));
  j["undetermined"] = undetermined;
  if (!result.notes.empty()) j["notes"] = result.notes;
  WriteFileAtomically((out / "result.json").string(), j.dump(2) + "\n");

  const std::string rel_mse_text = j["image_rel_mse"].is_null() ? "not evaluated"
                                                                : j["image_rel_mse"].dump();
  std::fprintf(stderr, "%s: %d iterations in %.1f s%s; image_rel_mse %s; wrote %s\n",
               o.solver.c_str(), result.iterations, result.wall_seconds,
               result.interrupted ? " (interrupted)" : "", rel_mse_text.c_str(),
               (out / "result.json").string().c_str());
  return result.interrupted ? kInterruptedExitStatus : 0;
}

std::vector<double> ProbeLosses(const EstimateOptions& o, const std::vector<FurParams<double>>& points,
                                const ProbeOptions& probe) {
  const Experiment e = SetUpExperiment(o);
  const PixelSampler sampler(e.pool, PixelSampling::kUniform);
  Rng rng(HashSeed(probe.seed, {0x41}));
  std::vector<PixelRef> pixels;
  for (const SampledPixel& s : sampler.Draw(probe.pixels, rng)) pixels.push_back(sampler.pixel(s.index));
  size_t all_pixels = 0;
  for (const Image& t : e.targets) all_pixels += t.pixels.size();
  const double covered_fraction = double(e.pool.size()) / double(all_pixels);
  using Records = std::vector<std::shared_ptr<const PathRecord>>;
  std::vector<double> losses;
  std::vector<double> terms(pixels.size());
  tbb::task_arena arena(e.setup.threads);
  for (const FurParams<double>& p : points) {
    if (Interrupted()) throw Interruption("probe interrupted");
    const Records first = TracePixels(e, pixels, p, probe.spp, HashSeed(probe.seed, {0x42}));
    const Records second = TracePixels(e, pixels, p, probe.spp, HashSeed(probe.seed, {0x43}));
    arena.execute([&] {
      tbb::parallel_for(size_t(0), pixels.size(), [&](size_t j) {
        const double t = pixels[j].target;
        terms[j] = (t - ReplayPath(*first[j], p, e.setup.config)) *
                   (t - ReplayPath(*second[j], p, e.setup.config)) * RelativeWeight(t);
      });
    });
    double sum = 0.0;
    int used = 0;  // pixels with a non-finite value are left out, as in the solvers
    for (double term : terms) {
      if (!std::isfinite(term)) continue;
      sum += term;
      ++used;
    }
    losses.push_back(used > 0 ? covered_fraction * sum / used : std::numeric_limits<double>::quiet_NaN());
  }
  return losses;
}

}  // namespace hairceres
