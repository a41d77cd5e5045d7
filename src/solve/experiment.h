// Everything an estimate works on: the scene with its simulated effects, one
// path tracer per view, the target images, the pool of pixels the groom
// covers, the start, the truth (if known) and the parameters held fixed.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cost/pixel_sampling.h"
#include "render/image_io.h"
#include "render/path_record.h"
#include "render/path_tracer.h"
#include "render/scene_setup.h"
#include "solve/exposure.h"
#include "solve/options.h"

namespace hairceres {

struct Experiment {
  SceneSetup setup;
  std::vector<std::unique_ptr<PathTracer>> tracers;
  std::vector<Image> targets;
  std::vector<PixelRef> pool;
  std::optional<FurParams<double>> truth;
  FurParams<double> init;
  std::vector<int> fixed;              // --fix and frozen_by_effects, sorted
  std::vector<int> frozen_by_effects;  // shown by no simulated effect
  bool is_default = false;
  std::string target_cache_note;       // where the rendered target came from
  std::vector<std::vector<bool>> masks;  // per view, row-major; empty: every pixel counts
  std::vector<ExposureGroup> exposure_groups;
  std::vector<int> view_group;         // per view: its exposure group
  std::vector<int> target_spp;         // per view: paths of a rendered target; 0: a given image (or none)

  // Whether the pixel counts (its view's mask).
  bool Counts(int view, int x, int y) const;
  bool FitsExposure() const;
  Exposures StartExposures() const;

  std::vector<std::string> ViewNames() const;
  // "view 'front' pixel (12, 30)".
  std::string DescribePixel(const PixelRef& pixel) const;
  // Pixels that count, of all views together.
  size_t NumPixels() const;
};

// The fitted groups' log exposures, one value per fitted group (their
// addresses stay put: the vector is sized once), as LM's Ceres blocks, the
// uncertainty's and the Fisher information's extra rows.
struct ExposureBlocks {
  std::vector<int> block_of_group;  // -1: the group is fixed
  std::vector<double> log_value;

  ExposureBlocks(const Experiment& e, const Exposures& exposure);
  // The block of a view's group (its index into log_value), or -1 when fixed.
  int IndexOf(const Experiment& e, int view) const { return block_of_group[e.view_group[view]]; }
  double* Block(const Experiment& e, int view) {
    const int b = IndexOf(e, view);
    return b < 0 ? nullptr : &log_value[b];
  }
  Exposures Values(const Experiment& e, const Exposures& fixed) const;
};

// The built-in default experiment's scene file (data/scenes/default.json).
std::string DefaultScenePath();

// Called by SetUpExperiment once the scene is loaded and the covered pixels
// are known, before any target is loaded or rendered (e.targets is empty and
// the pool's targets are 0): where a command refuses settings that cannot fit
// in memory (solve/memory_budget.h), before any heavy work.
using ExperimentCheck = std::function<void(const Experiment&)>;

// Loads the scene, resolves its effects at the start, finds the covered
// pixels, calls `before_targets`, and loads or renders the targets. Throws
// InputError (and the scene, groom, parameter and image errors) naming the
// file; Interruption on Ctrl-C during the medulla profiles' build, the pilot
// or a target render.
Experiment SetUpExperiment(const ExperimentOptions& options, const ExperimentCheck& before_targets = {});

// body(k) for every k in [0, n), in parallel on the experiment's threads.
// Polls Interrupted() before each k; once it is set, or once body returns
// false, the remaining items are skipped and it throws Interruption(what).
void ParallelForInterruptible(const Experiment& e, size_t n, const std::function<bool(size_t)>& body,
                              const char* what);

// Traces `spp` paths of each pixel at p, in parallel; deterministic for a
// seed, each draw with its own stream (a pixel drawn twice is traced twice).
// Polls Interrupted() per pixel and every PathTracer::kCancelGrain paths;
// once interrupted it skips the rest and throws Interruption (the records
// would be incomplete).
using PathRecords = std::vector<std::shared_ptr<const PathRecord>>;
PathRecords TracePixels(const Experiment& e, const std::vector<PixelRef>& pixels,
                        const FurParams<double>& p, int spp, uint64_t seed);

// Each record's estimate at p (double, or a Jet for its derivatives), on the
// experiment's threads, the BCSDF's parameters prepared once. Throws
// Interruption.
template <typename T>
std::vector<T> ReplayPixels(const Experiment& e, const PathRecords& records, const FurParams<T>& p) {
  std::vector<T> out(records.size());
  const BcsdfParams<T> prepared = PrepareBcsdfParams(p, e.setup.config);
  ParallelForInterruptible(e, records.size(), [&](size_t j) {
    out[j] = ReplayPath(*records[j], prepared);
    return true;
  }, "replay interrupted");
  return out;
}

// A render with a non-finite pixel: reported with its coordinates, never
// written or averaged over.
class NonFiniteRender : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Renders one view at p with progress on stderr (`what` names the render);
// adds its energy by effect to `energy` if given. Throws Interruption on
// Ctrl-C and NonFiniteRender for a non-finite pixel.
Image RenderViewAt(const Experiment& e, int view, const FurParams<double>& p, int spp, uint64_t seed,
                   const char* what, EffectEnergy* energy = nullptr);

}  // namespace hairceres
