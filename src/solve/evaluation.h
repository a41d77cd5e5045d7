// The final evaluation of an estimate: renders at the estimate (and at the
// start, for reference) with their own seed, image_rel_mse against the
// targets over every pixel of every view, the error maps, and the
// uncertainty. Images go into the output folder as they are finished.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "solve/experiment.h"
#include "solve/options.h"
#include "solve/uncertainty.h"

namespace hairceres {

struct Evaluation {
  std::optional<double> image_rel_mse, init_image_rel_mse;
  std::optional<double> error_map_max;  // top of error.png's colour scale
  std::optional<EffectEnergy> energy;   // the estimate image's energy by effect
  Uncertainty uncertainty;
  bool interrupted = false;             // Ctrl-C: what finished is kept
};

// Writes initial.*, estimate.* and error.png (per view: <stem>_<view>.* when
// the scene has several). Non-finite renders are not written; a note names
// the pixel. The uncertainty uses `deriv_spp` paths per pixel.
// Each view's render is scaled by its exposure (the estimate's, or the
// start's for initial.*); masked pixels do not count in image_rel_mse.
Evaluation EvaluateEstimate(const Experiment& e, const FurParams<double>& estimate, const Exposures& exposure,
                            const EvaluationOptions& options, int deriv_spp, uint64_t seed,
                            const std::filesystem::path& out, std::vector<std::string>* notes);

// target.exr/png per view.
void WriteTargets(const Experiment& e, const std::filesystem::path& out);

// "<stem><ext>", or "<stem>_<view name><ext>" when the scene has several views.
std::string ViewFile(const Experiment& e, const std::string& stem, int view, const char* ext);

}  // namespace hairceres
