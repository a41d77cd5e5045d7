#include "solve/estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "render/effects.h"
#include "solve/adam.h"
#include "solve/evaluation.h"
#include "solve/interrupt.h"
#include "solve/lm.h"
#include "solve/solve_result.h"

namespace hairceres {
namespace {

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::vector<std::string> NamesOf(const std::vector<int>& indices) {
  std::vector<std::string> names;
  for (int i : indices) names.push_back(std::string(kFurParamNames[i]));
  return names;
}

// The user's --fix: the fixed parameters that no effect froze.
std::vector<int> UserFixed(const Experiment& e) {
  std::vector<int> fixed;
  for (int i : e.fixed) {
    if (std::find(e.frozen_by_effects.begin(), e.frozen_by_effects.end(), i) == e.frozen_by_effects.end()) {
      fixed.push_back(i);
    }
  }
  return fixed;
}

RunRecord Record(const Experiment& e, const EstimateOptions& o, const SolveResult& result, const Evaluation& ev) {
  RunRecord r;
  r.solver = o.solver;
  r.params = result.params;
  r.init = e.init;
  r.truth = e.truth;
  r.scatter = result.scatter;
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::optional<double>& sd = ev.uncertainty.sd[i];
    r.uncertainty[i] = sd && result.scatter[i] ? std::hypot(*sd, *result.scatter[i]) : sd;
  }
  r.image_rel_mse = ev.image_rel_mse;
  r.init_image_rel_mse = ev.init_image_rel_mse;
  r.error_map_max = ev.error_map_max;
  r.views = e.ViewNames();
  r.exposure = result.exposure;
  for (int g : e.view_group) r.exposure_fitted.push_back(e.exposure_groups[g].fitted);
  r.exposure_uncertainty = ev.uncertainty.exposure_sd;
  r.exposure_uncertainty.resize(r.views.size());
  r.wall_seconds = result.wall_seconds;
  r.iterations = result.iterations;
  r.interrupted = result.interrupted || ev.interrupted || Interrupted();
  r.settings = SettingsJson(o, e);
  r.fixed = NamesOf(UserFixed(e));
  // What was simulated and why, with each effect's share of the estimate's
  // image energy (null if the final render did not run).
  r.effects = EffectsToJson(e.setup.effects, ev.energy ? &*ev.energy : nullptr);
  r.frozen_by_effects = NamesOf(e.frozen_by_effects);
  r.undetermined = ev.uncertainty.undetermined;
  r.verdict = ev.uncertainty.verdict;
  r.verdict_resolved = ev.uncertainty.verdict_resolved;
  r.notes = result.notes;
  r.history = result.history;
  return r;
}

}  // namespace

nlohmann::json SettingsJson(const EstimateOptions& o, const Experiment& e) {
  return {{"scene", e.setup.scene.path},
          {"seed", o.seed},
          {"threads", e.setup.threads},
          {"lm_pixels", o.lm.pixels},
          {"lm_start_pixels", o.lm.start_pixels},
          {"lm_spp", o.lm.spp},
          {"lm_deriv_spp", o.lm.deriv_spp},
          {"uncertainty_spp", o.UncertaintySpp()},
          {"lm_inner", o.lm.inner},
          {"lm_step_limit", o.lm.step_limit},
          {"lm_line_search", o.lm.line_search},
          {"lm_initial_radius", o.lm.initial_radius},
          {"lm_settle_window", o.lm.settle_window},
          {"lm_settle_tolerance", o.lm.settle_tolerance},
          {"lm_max_outer", o.lm.max_outer},
          {"lm_sampling", std::string(PixelSamplingName(o.lm.sampling))},
          {"lm_broad_outer", o.lm.BroadOuter()},
          {"lm_broad_floor", o.lm.broad_floor},
          {"lm_starts", o.lm.starts},
          {"lm_explore_outer", o.lm.explore_outer},
          {"lm_refine_pixels", o.lm.refine_pixels},
          {"lm_refine_outer", o.lm.refine_outer},
          {"lm_refine_spp", o.lm.refine_spp},
          {"lm_refine_deriv_spp", o.lm.refine_deriv_spp},
          {"lm_refine_inner", o.lm.refine_inner},
          {"defensive_sampling", o.experiment.defensive_fraction},
          {"adam_batch", o.adam.batch},
          {"adam_spp", o.adam.spp},
          {"adam_deriv_spp", o.adam.deriv_spp},
          {"adam_lr", o.adam.lr},
          {"adam_lr_decay_steps", o.adam.lr_decay_steps},
          {"adam_steps", o.adam.steps},
          {"target_spp", o.experiment.target_spp},
          {"eval_spp", o.evaluation.eval_spp},
          {"initial_spp", std::min(o.evaluation.eval_spp, o.evaluation.initial_spp)},
          {"time_budget", o.time_budget}};
}

Experiment SetUpExperimentIn(const ExperimentOptions& options, const std::string& folder, bool folder_existed,
                             const ExperimentCheck& before_targets) {
  try {
    return SetUpExperiment(options, before_targets);
  } catch (...) {
    std::error_code ec;
    if (!folder_existed) std::filesystem::remove_all(folder, ec);
    throw;
  }
}

void PrintExperiment(const Experiment& e) {
  std::fprintf(stderr, "%s; %zu covered pixels in %zu view(s)\n",
               e.is_default ? "default experiment" : e.setup.scene.path.c_str(), e.pool.size(),
               e.setup.scene.views.size());
  std::fprintf(stderr, "effects: %s\n", e.setup.effects.Summary().c_str());
  if (!e.target_cache_note.empty()) std::fprintf(stderr, "%s\n", e.target_cache_note.c_str());
  if (!e.frozen_by_effects.empty()) {
    std::fprintf(stderr, "effects: not estimated (no simulated effect shows them): %s\n",
                 JoinNames(NamesOf(e.frozen_by_effects)).c_str());
  }
}

std::vector<std::string> CapNotes(const Experiment& e, const EstimateOptions& o) {
  std::vector<std::string> notes;
  const size_t covered = e.pool.size();
  const auto note = [&](int pixels, const char* flag, const char* what) {
    if (size_t(pixels) <= covered) return;
    AddNote(&notes, std::string(flag) + " " + std::to_string(pixels) + " is more than the " + std::to_string(covered) +
                        " covered pixels: " + what + " uses each covered pixel once");
  };
  if (o.solver == Solver::kLm) note(o.lm.pixels, "--lm-pixels", "each outer iteration");
  if (o.solver == Solver::kAdam) note(o.adam.batch, "--adam-batch", "each step");
  return notes;
}

RunRecord Estimate(const Experiment& e, const EstimateOptions& o) {
  const std::vector<std::string> capped = CapNotes(e, o);
  SolveResult result = o.solver == Solver::kAdam ? SolveAdam(e, o.adam, o.seed, o.time_budget)
                                                 : SolveLm(e, o.lm, o.seed, o.time_budget);
  result.notes.insert(result.notes.begin(), capped.begin(), capped.end());
  const std::filesystem::path out(o.out_dir);
  Evaluation ev;
  if (!result.interrupted) {
    ev = EvaluateEstimate(e, result.params, result.exposure, o.evaluation, o.UncertaintySpp(), o.seed, out,
                          &result.notes);
  }
  if (!ev.uncertainty.undetermined.empty()) {
    std::fprintf(stderr,
                 "warning: the images cannot determine %s (uncertainty null: J is near-singular along them, or "
                 "their sampling noise outweighs their signal there)\n",
                 JoinNames(ev.uncertainty.undetermined).c_str());
  }
  WriteTargets(e, out);
  const RunRecord record = Record(e, o, result, ev);
  WriteRunRecord(out, record);
  const std::string rel_mse = record.image_rel_mse ? nlohmann::json(*record.image_rel_mse).dump() : "not evaluated";
  for (size_t v = 0; v < record.views.size() && e.FitsExposure(); ++v) {
    if (!record.exposure_fitted[v]) continue;
    const auto& sd = record.exposure_uncertainty[v];
    std::fprintf(stderr, "exposure of view '%s': %.6g%s\n", record.views[v].c_str(), record.exposure[v],
                 sd ? (" +- " + std::to_string(*sd)).c_str() : " (uncertainty not computed)");
  }
  std::fprintf(stderr, "%s: %d iterations in %.1f s%s; image_rel_mse %s; wrote %s\n",
               std::string(SolverName(o.solver)).c_str(), record.iterations, record.wall_seconds,
               record.interrupted ? " (interrupted)" : "", rel_mse.c_str(), (out / "result.json").string().c_str());
  return record;
}

}  // namespace hairceres
