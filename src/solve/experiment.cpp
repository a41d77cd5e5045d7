#include "solve/experiment.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <glog/logging.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "cost/fur_problem.h"
#include "cost/medulla_range.h"
#include "cost/parameter_block.h"
#include "render/effects.h"
#include "render/render_image.h"
#include "solve/input_error.h"
#include "solve/interrupt.h"
#include "solve/progress.h"
#include "solve/target_cache.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

// Seed of the target renders (a stream of its own).
constexpr uint64_t kTargetSeed = 0x7a79e7;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The target's mean over the 3x3 pixels around (x, y) that count
// (PixelRef::level).
double Level(const Experiment& e, int view, int x, int y) {
  const Image& t = e.targets[view];
  double sum = 0.0;
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= t.width || yy >= t.height || !e.Counts(view, xx, yy)) continue;
      sum += t.at(xx, yy, 0);
      ++n;
    }
  }
  return sum / n;
}

// Pixels that count and whose camera rays can reach a fibre (16 stratified
// rays); the others see only the background, whatever the parameters. Their
// targets are set once the targets are there (SetTargetValues).
std::vector<PixelRef> CoveredPixels(const Experiment& e) {
  std::vector<PixelRef> pool;
  for (size_t v = 0; v < e.setup.scene.views.size(); ++v) {
    const Camera& cam = e.setup.scene.views[v].camera;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        if (!e.Counts(int(v), x, y)) continue;
        bool covered = false;
        for (int k = 0; k < 16 && !covered; ++k) {
          const Ray r = cam.GenerateRay(x + (k % 4 + 0.5) / 4.0, y + (k / 4 + 0.5) / 4.0);
          covered = e.setup.fibers->Intersect(r.origin.cast<float>(), r.dir.cast<float>()).has_value();
        }
        if (covered) pool.push_back({int(v), x, y});
      }
    }
  }
  return pool;
}

void SetTargetValues(Experiment* e) {
  for (PixelRef& px : e->pool) {
    px.target = e->targets[px.view].at(px.x, px.y, 0);
    px.level = Level(*e, px.view, px.x, px.y);
  }
}

// A view's target rendered at the truth, through the cache.
Image RenderedTarget(const ExperimentOptions& o, const std::string& scene_text, int v, Experiment* e) {
  const View& view = e->setup.scene.views[v];
  TargetKey key;
  key.scene_text = scene_text;
  key.view = v;
  key.spp = o.target_spp;
  key.seed = kTargetSeed;
  key.effects = e->setup.effects.Summary();
  key.defensive = e->setup.config.defensive();
  key.truth = *e->truth;
  const TargetCache cache = TargetCache::Default();
  if (std::optional<Image> cached = cache.Load(key, view.camera.width, view.camera.height)) {
    e->target_cache_note = "target loaded from " + cache.PathOf(key).string();
    return std::move(*cached);
  }
  Image target = [&] {
    try {
      return RenderViewAt(*e, v, *e->truth, o.target_spp, kTargetSeed, "target");
    } catch (const NonFiniteRender& err) {
      throw InputError(e->setup.scene.path + ": " + err.what() + " at the truth");
    }
  }();
  const std::string problem = cache.Store(key, target);
  if (problem.empty()) {
    e->target_cache_note = "target rendered and cached in " + cache.PathOf(key).string();
  } else {
    LOG(WARNING) << "Cannot cache the target: " << problem;
  }
  return target;
}

// The target of each view: the given image, or a render at the truth.
void LoadTargets(const ExperimentOptions& o, Experiment* e) {
  const auto& views = e->setup.scene.views;
  if (!o.target_path.empty() && views.size() != 1) {
    throw InputError("--target: the scene has " + std::to_string(views.size()) +
                     " views; give each view's target in the scene file");
  }
  const std::string scene_text = ReadText(e->setup.scene.path);
  for (size_t v = 0; v < views.size(); ++v) {
    const View& view = views[v];
    e->target_spp.push_back(0);
    if (!o.load_targets) {
      e->targets.emplace_back(view.camera.width, view.camera.height, std::vector<std::string>{"Y"});
      continue;
    }
    const std::string path = !o.target_path.empty() ? o.target_path : view.target_path;
    if (!path.empty()) {
      try {
        e->targets.push_back(ReadTargetImage(path, view.camera.width, view.camera.height, view.color_space));
      } catch (const ImageError& err) {
        const std::string key = !o.target_path.empty() ? std::string("--target")
                                                        : e->setup.scene.path + ": views[" + std::to_string(v) + "].target";
        throw InputError(key + ": " + err.what());
      }
      continue;
    }
    if (!e->truth) {
      throw InputError(e->setup.scene.path + ": view '" + view.name +
                       "' has no target: give --target, a \"target\" in the scene, or --truth");
    }
    e->targets.push_back(RenderedTarget(o, scene_text, int(v), e));
    e->target_spp.back() = o.target_spp;
  }
}

// What cannot change decides the effects: the fixed parameters, and a kappa
// of 0 in the start or the truth (fibres without medulla). The pilot render
// runs at the start.
KnownParams KnownAtStart(const Experiment& e) {
  KnownParams known;
  known.values = e.init;
  for (int i : e.fixed) known.known[i] = true;
  if (e.init.kappa() == 0.0 || (e.truth && e.truth->kappa() == 0.0)) {
    known.known[kKappa] = true;
    known.values[kKappa] = 0.0;
  }
  return known;
}

// Parameters that no simulated effect shows are frozen at their start (kappa
// at 0 without the medulla).
void FreezeUnshown(Experiment* e) {
  if (!e->setup.effects.medulla) e->init[kKappa] = 0.0;
  const std::array<bool, kNumFurParams> shown =
      ParametersShown(e->setup.effects.lobes, e->setup.effects.medulla);
  for (int i = 0; i < kNumFurParams; ++i) {
    if (shown[i] || IsFixed(e->fixed, i)) continue;
    e->frozen_by_effects.push_back(i);
  }
  e->fixed.insert(e->fixed.end(), e->frozen_by_effects.begin(), e->frozen_by_effects.end());
  std::sort(e->fixed.begin(), e->fixed.end());
}

// Each view's mask; a bad one is named by its key.
void LoadMasks(Experiment* e) {
  for (size_t v = 0; v < e->setup.scene.views.size(); ++v) {
    const View& view = e->setup.scene.views[v];
    if (view.mask_path.empty()) {
      e->masks.emplace_back();
      continue;
    }
    try {
      e->masks.push_back(ReadMask(view.mask_path, view.camera.width, view.camera.height));
    } catch (const ImageError& err) {
      throw InputError(e->setup.scene.path + ": views[" + std::to_string(v) + "].mask: " + err.what());
    }
  }
}

// One group per fitted exposure_group, and one per view of fixed exposure.
void GroupExposures(Experiment* e) {
  for (size_t v = 0; v < e->setup.scene.views.size(); ++v) {
    const View& view = e->setup.scene.views[v];
    int g = -1;
    for (size_t k = 0; k < e->exposure_groups.size() && view.fit_exposure; ++k) {
      if (e->exposure_groups[k].fitted && e->exposure_groups[k].name == view.exposure_group) g = int(k);
    }
    if (g < 0) {
      e->exposure_groups.push_back({view.fit_exposure ? view.exposure_group : view.name, view.fit_exposure,
                                    view.exposure, {}});
      g = int(e->exposure_groups.size()) - 1;
    }
    e->exposure_groups[g].views.push_back(int(v));
    e->view_group.push_back(g);
  }
}

}  // namespace

bool Experiment::Counts(int view, int x, int y) const {
  const std::vector<bool>& mask = masks[view];
  return mask.empty() || mask[size_t(y) * setup.scene.views[view].camera.width + x];
}

bool Experiment::FitsExposure() const {
  return std::any_of(exposure_groups.begin(), exposure_groups.end(), [](const ExposureGroup& g) { return g.fitted; });
}

Exposures Experiment::StartExposures() const {
  Exposures x;
  for (int g : view_group) x.push_back(exposure_groups[g].start);
  return x;
}

std::vector<std::string> Experiment::ViewNames() const {
  std::vector<std::string> names;
  for (const View& view : setup.scene.views) names.push_back(view.name);
  return names;
}

std::string Experiment::DescribePixel(const PixelRef& px) const {
  return "view '" + setup.scene.views[px.view].name + "' pixel (" + std::to_string(px.x) + ", " +
         std::to_string(px.y) + ")";
}

size_t Experiment::NumPixels() const {
  size_t n = 0;
  for (size_t v = 0; v < targets.size(); ++v) {
    n += masks[v].empty() ? targets[v].pixels.size() : size_t(std::count(masks[v].begin(), masks[v].end(), true));
  }
  return n;
}

ExposureBlocks::ExposureBlocks(const Experiment& e, const Exposures& exposure) {
  for (const ExposureGroup& g : e.exposure_groups) {
    block_of_group.push_back(g.fitted ? int(log_value.size()) : -1);
    if (g.fitted) log_value.push_back(std::log(exposure[g.views.front()]));
  }
}

Exposures ExposureBlocks::Values(const Experiment& e, const Exposures& fixed) const {
  Exposures out = fixed;
  for (size_t v = 0; v < out.size(); ++v) {
    const int b = IndexOf(e, int(v));
    if (b >= 0) out[v] = std::exp(log_value[b]);
  }
  return out;
}

std::string DefaultScenePath() {
  return (fs::path(HAIRCERES_SOURCE_DIR) / "data" / "scenes" / "default.json").string();
}

Experiment SetUpExperiment(const ExperimentOptions& o, const ExperimentCheck& before_targets) {
  Experiment e;
  e.is_default = o.scene_path.empty();
  const std::string scene_path = e.is_default ? DefaultScenePath() : o.scene_path;
  if (!o.truth_path.empty()) e.truth = LoadFurParams(o.truth_path);
  else if (e.is_default) e.truth = SeedTruth();
  e.init = !o.init_path.empty() ? LoadFurParams(o.init_path) : SeedInitial();
  e.fixed = ParseFixedParameters(o.fix);
  // The medulla profiles cover the range the bounds and the fixed parameters can reach.
  e.setup = SetUpScene(scene_path, o.threads, ReachableMedullaRange(e.init, e.fixed), KnownAtStart(e), Interrupted);
  e.setup.config.defensive_fraction = o.defensive_fraction;
  FreezeUnshown(&e);
  for (size_t v = 0; v < e.setup.scene.views.size(); ++v) {
    e.tracers.push_back(std::make_unique<PathTracer>(*e.setup.fibers, e.setup.scene.views[v], int(v),
                                                     e.setup.scene.background, e.setup.config,
                                                     e.setup.render_settings));
  }
  // Masks and coverage are checked before the targets, which may take minutes to render.
  LoadMasks(&e);
  GroupExposures(&e);
  e.pool = CoveredPixels(e);
  if (e.pool.empty()) throw InputError(scene_path + ": the groom covers no pixel of any view");
  if (before_targets) before_targets(e);
  LoadTargets(o, &e);
  SetTargetValues(&e);
  return e;
}

void ParallelForInterruptible(const Experiment& e, size_t n, const std::function<bool(size_t)>& body,
                              const char* what) {
  std::atomic<bool> stopped{false};
  tbb::task_arena arena(e.setup.threads);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), n, [&](size_t k) {
      // Once interrupted, the remaining items are skipped.
      if (stopped.load(std::memory_order_relaxed)) return;
      if (Interrupted() || !body(k)) stopped = true;
    });
  });
  if (stopped) throw Interruption(what);
}

PathRecords TracePixels(const Experiment& e, const std::vector<PixelRef>& pixels, const FurParams<double>& p,
                        int spp, uint64_t seed) {
  PathRecords records(pixels.size());
  const CancelCheck cancelled = Interrupted;
  ParallelForInterruptible(e, pixels.size(), [&](size_t k) {
    auto record = std::make_shared<PathRecord>();
    RenderCounters counters;
    const PixelRef& px = pixels[k];
    if (!e.tracers[px.view]->TracePixel(px.x, px.y, p, spp, HashSeed(seed, {k}), record.get(), &counters,
                                        cancelled)) {
      return false;
    }
    record->ops.shrink_to_fit();  // kept for the whole subset: exactly its paths' size (docs/memory.md)
    records[k] = std::move(record);
    return true;
  }, "trace interrupted");
  return records;
}

Image RenderViewAt(const Experiment& e, int view, const FurParams<double>& p, int spp, uint64_t seed,
                   const char* what, EffectEnergy* energy) {
  ImageRenderOptions options;
  options.spp = spp;
  options.seed = seed;
  options.threads = e.setup.threads;
  const std::string name = e.setup.scene.views[view].name;
  options.progress = PercentProgress(std::string(what) + " " + name + " (" + std::to_string(spp) + " spp)", 10);
  options.cancelled = Interrupted;
  ImageRenderResult r = RenderViewImage(*e.tracers[view], p, e.setup.config, options);
  if (r.cancelled) {
    std::fprintf(stderr, "\r%s %s (%d spp): interrupted\n", what, name.c_str(), spp);
    throw Interruption(std::string(what) + " render interrupted");
  }
  std::fprintf(stderr, "\r%s %s (%d spp): done in %.1f s\n", what, name.c_str(), spp, r.trace_seconds);
  if (r.num_non_finite > 0) throw NonFiniteRender(std::string(what) + " render, " + r.NonFiniteMessage(name));
  if (energy) energy->Add(r.energy);
  return std::move(r.radiance);
}

}  // namespace hairceres
