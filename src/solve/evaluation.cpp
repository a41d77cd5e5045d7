#include "solve/evaluation.h"

#include "cost/image_metric.h"
#include "render/colour_map.h"
#include "solve/interrupt.h"
#include "solve/solve_result.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

// Seed of the final evaluation renders (a stream of its own).
constexpr uint64_t kEvalSeed = 0xe7a1;

void WriteViewImage(const Experiment& e, const fs::path& out, const std::string& stem, int view, const Image& image) {
  WriteImage((out / ViewFile(e, stem, view, ".exr")).string(), image);
  WriteImage((out / ViewFile(e, stem, view, ".png")).string(), image);
}

// Renders every view at p, scales it by its exposure and writes it; returns
// the scaled renders.
std::vector<Image> RenderAndWrite(const Experiment& e, const FurParams<double>& p, const Exposures& exposure, int spp,
                                  const fs::path& out, const std::string& stem, EffectEnergy* energy) {
  std::vector<Image> images;
  for (size_t v = 0; v < e.targets.size(); ++v) {
    images.push_back(RenderViewAt(e, int(v), p, spp, kEvalSeed, stem.c_str(), energy));
    if (exposure[v] != 1.0) {
      for (float& value : images.back().pixels) value = float(exposure[v] * value);
    }
    WriteViewImage(e, out, stem, int(v), images.back());
  }
  return images;
}

double RelMse(const Experiment& e, const std::vector<Image>& images) {
  RelativeErrorSum sum;
  for (size_t v = 0; v < images.size(); ++v) sum.Add(images[v], e.targets[v], e.masks[v]);
  return sum.Mean();
}

// error.png per view, on one scale (masked pixels 0); returns the scale's top.
double WriteErrorMaps(const Experiment& e, const std::vector<Image>& images, const fs::path& out) {
  std::vector<std::vector<double>> maps;
  for (size_t v = 0; v < images.size(); ++v) {
    maps.push_back(RelativeErrorMap(images[v], e.targets[v]));
    for (size_t k = 0; k < e.masks[v].size(); ++k) {
      if (!e.masks[v][k]) maps.back()[k] = 0.0;
    }
  }
  const double max = ErrorMapScale(maps);
  for (size_t v = 0; v < maps.size(); ++v) {
    const Image& t = e.targets[v];
    WriteColourMapPng((out / ViewFile(e, "error", int(v), ".png")).string(), maps[v], t.width, t.height, max);
  }
  return max;
}

// image_rel_mse at p, with the renders written; null (and a note) when a
// render has a non-finite pixel.
std::optional<std::vector<Image>> Evaluate(const Experiment& e, const FurParams<double>& p, const Exposures& exposure,
                                           int spp, const fs::path& out, const std::string& stem, EffectEnergy* energy,
                                           std::vector<std::string>* notes) {
  try {
    return RenderAndWrite(e, p, exposure, spp, out, stem, energy);
  } catch (const NonFiniteRender& err) {
    AddNote(notes, std::string(err.what()) + "; not written");
    return std::nullopt;
  }
}

}  // namespace

std::string ViewFile(const Experiment& e, const std::string& stem, int view, const char* ext) {
  const bool several = e.setup.scene.views.size() > 1;
  return stem + (several ? "_" + e.setup.scene.views[view].name : std::string()) + ext;
}

void WriteTargets(const Experiment& e, const fs::path& out) {
  for (size_t v = 0; v < e.targets.size(); ++v) WriteViewImage(e, out, "target", int(v), e.targets[v]);
}

Evaluation EvaluateEstimate(const Experiment& e, const FurParams<double>& estimate, const Exposures& exposure,
                            const EvaluationOptions& o, int deriv_spp, uint64_t seed, const fs::path& out,
                            std::vector<std::string>* notes) {
  Evaluation ev;
  ev.uncertainty.exposure_sd.resize(exposure.size());
  try {
    if (o.render_initial) {
      const int initial_spp = std::min(o.eval_spp, o.initial_spp);
      if (auto images = Evaluate(e, e.init, e.StartExposures(), initial_spp, out, "initial", nullptr, notes)) {
        ev.init_image_rel_mse = RelMse(e, *images);
      }
    }
    EffectEnergy energy;
    if (auto images = Evaluate(e, estimate, exposure, o.eval_spp, out, "estimate", &energy, notes)) {
      ev.image_rel_mse = RelMse(e, *images);
      ev.energy = energy;
      ev.error_map_max = WriteErrorMaps(e, *images, out);
    }
    if (o.uncertainty) ev.uncertainty = EstimateUncertainty(e, estimate, exposure, deriv_spp, seed, notes);
  } catch (const Interruption&) {
    ev.interrupted = true;
  }
  return ev;
}

}  // namespace hairceres
