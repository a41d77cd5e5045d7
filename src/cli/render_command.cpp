// `hairceres render`: renders a scene's views at given parameters, with the
// derivative images and statistics on request.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "estimate_flags.h"
#include "solve/input_error.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"
#include "solve/progress.h"
#include "cost/parameter_block.h"
#include "render/render_image.h"
#include "render/scene_setup.h"

namespace hairceres {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// IMG for a single view; IMG's stem + "_" + view name otherwise.
std::string PathForView(const std::string& path, const std::string& view_name, bool several) {
  if (!several) return path;
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "_" + view_name + p.extension().string()))
      .string();
}

void CheckWritableImagePath(const std::string& path, const char* what) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".exr" && ext != ".png") {
    throw InputError(path + ": " + what + " must end in .exr or .png");
  }
  CheckOutputPath(path);
}

nlohmann::json CountersToJson(const RenderCounters& c) {
  nlohmann::json lobes = nlohmann::json::object();
  for (int k = 0; k < kNumLobes; ++k) lobes[std::string(kLobeNames[k])] = c.lobe_samples[k];
  lobes["defensive"] = c.lobe_samples[BcsdfSample::kDefensive];
  return {{"paths", c.paths},
          {"rays", c.rays()},
          {"camera_rays", c.camera_rays},
          {"continuation_rays", c.continuation_rays},
          {"shadow_rays", c.shadow_rays},
          {"fiber_vertices", c.fiber_vertices},
          {"light_connections", c.light_connections},
          {"emission_hits", c.emission_hits},
          {"occluded_shadow_rays", c.occluded_shadow_rays},
          {"lobe_samples", lobes}};
}

nlohmann::json ImageStatsToJson(const Image& image) {
  double sum = 0.0, max = 0.0;
  size_t nonzero = 0;
  for (float v : image.pixels) {
    sum += v;
    max = std::max(max, double(v));
    nonzero += v > 0.0f;
  }
  const double n = std::max<size_t>(1, image.pixels.size());
  return {{"mean", sum / n}, {"max", max}, {"nonzero_fraction", nonzero / n}};
}

// Renders and writes one view; its statistics, or nothing when interrupted.
std::optional<nlohmann::json> RenderView(const RenderCommandOptions& o, const SceneSetup& setup, int v,
                                         const FurParams<double>& p, EffectEnergy* energy) {
  const View& view = setup.scene.views[v];
  const bool several = setup.scene.views.size() > 1;
  const PathTracer tracer(*setup.fibers, view, v, setup.scene.background, setup.config, setup.render_settings);
  ImageRenderOptions options;
  options.spp = o.spp;
  options.seed = o.seed;
  options.threads = setup.threads;
  options.derivatives = !o.derivatives_path.empty();
  options.progress = PercentProgress("render " + view.name, 5);
  options.cancelled = Interrupted;
  const ImageRenderResult result = RenderViewImage(tracer, p, setup.config, options);
  if (result.cancelled) {
    std::fprintf(stderr, "\rrender %s: interrupted; %d of %zu view(s) written\n", view.name.c_str(), v,
                 setup.scene.views.size());
    return std::nullopt;
  }
  std::fprintf(stderr, "\rrender %s: done in %.2f s\n", view.name.c_str(), result.trace_seconds);
  if (result.num_non_finite > 0) {
    // Never hand back a NaN: the image is not written.
    throw InputError(o.scene_path + ": " + result.NonFiniteMessage(view.name) + " with " + o.params_path +
                     "; nothing written for this view");
  }
  const auto write_start = std::chrono::steady_clock::now();
  ImageWriteOptions write_options;
  write_options.exposure = o.exposure;
  WriteImage(PathForView(o.output_path, view.name, several), result.radiance, write_options);
  if (options.derivatives) WriteImage(PathForView(o.derivatives_path, view.name, several), result.derivatives);
  energy->Add(result.energy);
  nlohmann::json vj = CountersToJson(result.counters);
  vj["image"] = ImageStatsToJson(result.radiance);
  vj["name"] = view.name;
  vj["width"] = view.camera.width;
  vj["height"] = view.camera.height;
  vj["seconds"] = {{"render", result.trace_seconds}, {"write", Seconds(write_start)}};
  vj["paths_per_second"] = result.counters.paths / std::max(result.trace_seconds, 1e-9);
  vj["rays_per_second"] = result.counters.rays() / std::max(result.trace_seconds, 1e-9);
  return vj;
}

void CheckRenderOutputs(const RenderCommandOptions& o) {
  CheckWritableImagePath(o.output_path, "the image");
  if (!o.derivatives_path.empty()) {
    CheckWritableImagePath(o.derivatives_path, "--derivatives");
    if (std::filesystem::path(o.derivatives_path).extension() != ".exr") {
      throw InputError(o.derivatives_path + ": --derivatives must be an .exr file");
    }
  }
  if (!o.stats_path.empty()) CheckOutputPath(o.stats_path);
}

// The render's records (one pixel per thread) and images against the memory
// the process may use; the paths' size from a pilot on a grid of each view.
void CheckRenderMemory(const RenderCommandOptions& o, const SceneSetup& setup, const FurParams<double>& p) {
  MemoryModel m;
  m.resident = ResidentBytes();
  m.threads = std::max(1, std::min<int>(setup.threads, int(std::max(1u, std::thread::hardware_concurrency()))));
  std::vector<std::unique_ptr<PathTracer>> tracers;
  std::vector<const PathTracer*> pointers;
  std::vector<PixelRef> grid;
  for (size_t v = 0; v < setup.scene.views.size(); ++v) {
    const View& view = setup.scene.views[v];
    tracers.push_back(std::make_unique<PathTracer>(*setup.fibers, view, int(v), setup.scene.background, setup.config,
                                                   setup.render_settings));
    pointers.push_back(tracers.back().get());
    m.view_pixels.push_back(size_t(view.camera.width) * size_t(view.camera.height));
    const int nx = std::min(16, view.camera.width), ny = std::min(16, view.camera.height);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        grid.push_back({int(v), (2 * i + 1) * view.camera.width / (2 * nx), (2 * j + 1) * view.camera.height / (2 * ny)});
      }
    }
  }
  m.paths = MeasurePathFootprint(pointers, grid, {p}, setup.threads, int(grid.size()), 16);
  MemoryEstimate estimate;
  estimate.base = m.resident;
  estimate.phases.push_back(RenderMemory(m, "render", "--spp", o.spp, !o.derivatives_path.empty()));
  CheckMemory(estimate, AvailableMemory(o.memory_limit));
}

}  // namespace

void AddRenderCommand(CLI::App& app, RenderCommandOptions* o) {
  CLI::App* cmd = app.add_subcommand("render", "Render a scene at given parameters");
  cmd->add_option("--scene", o->scene_path, "Scene file (JSON)")->required();
  cmd->add_option("--params", o->params_path, "Parameter file (JSON, the ten names)")->required();
  cmd->add_option("--spp", o->spp, "Paths per pixel")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("-o,--output", o->output_path, "Image (.exr float, .png tone-mapped)")->required();
  cmd->add_option("--derivatives", o->derivatives_path, "EXR with the ten derivative images");
  cmd->add_option("--stats", o->stats_path, "JSON with rays, paths, seconds and counters");
  cmd->add_option("--threads", o->threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--seed", o->seed, "Random seed");
  cmd->add_option("--exposure", o->exposure, "PNG only: linear scale before the sRGB curve")
      ->check(CLI::PositiveNumber & FiniteNumber());
  AddMemoryLimitFlag(*cmd, &o->memory_limit);
}

int RunRenderCommand(const RenderCommandOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  CheckRenderOutputs(o);
  const FurParams<double> p = LoadFurParams(o.params_path);
  // Ctrl-C from here on: the views already written stay, the one in progress
  // is dropped; during the set-up (the medulla profiles, the pilot) nothing
  // is written.
  const InterruptHandler interrupt_handler;
  // Every parameter is known: a kappa of 0 switches the medulla off.
  const SceneSetup setup =
      SetUpScene(o.scene_path, o.threads, DefaultMedullaRange(), KnownParams::All(p), Interrupted);
  CheckRenderMemory(o, setup, p);
  std::fprintf(stderr, "effects: %s\n", setup.effects.Summary().c_str());
  nlohmann::json stats = {{"scene", o.scene_path}, {"spp", o.spp}, {"seed", o.seed}, {"threads", setup.threads},
                          {"seconds", setup.seconds}};
  nlohmann::json views = nlohmann::json::array();
  EffectEnergy energy;
  for (size_t v = 0; v < setup.scene.views.size(); ++v) {
    std::optional<nlohmann::json> view = RenderView(o, setup, int(v), p, &energy);
    if (!view) return kInterruptedExitStatus;
    views.push_back(std::move(*view));
  }
  stats["views"] = views;
  // What was simulated and why, each effect's share of the rendered energy.
  stats["effects"] = EffectsToJson(setup.effects, &energy);
  stats["seconds"]["total"] = Seconds(start);
  if (!o.stats_path.empty()) WriteFileAtomically(o.stats_path, stats.dump(2) + "\n");
  return 0;
}

}  // namespace hairceres
