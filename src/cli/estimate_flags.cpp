#include "estimate_flags.h"

#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "solve/input_error.h"
#include "solve/memory_budget.h"

namespace hairceres {
const std::map<std::string, Solver>& SolverNames() {
  static const std::map<std::string, Solver> names = {{"lm", Solver::kLm}, {"adam", Solver::kAdam}};
  return names;
}

const std::map<std::string, PixelSampling>& SamplingNames() {
  static const std::map<std::string, PixelSampling> names = {{"uniform", PixelSampling::kUniform},
                                                             {"balanced", PixelSampling::kBalanced}};
  return names;
}

void AddExperimentFlags(CLI::App& app, ExperimentOptions* o) {
  app.add_option("--scene", o->scene_path, "Scene file (default: the built-in experiment)");
  app.add_option("--target", o->target_path, "Target image of a single-view scene");
  app.add_option("--init", o->init_path, "Initial parameters (default: the seed's)");
  app.add_option("--truth", o->truth_path, "True parameters, if known (renders the target)");
  app.add_option("--fix", o->fix, "Parameters held fixed, e.g. kappa,g");
  app.add_option("--threads", o->threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.add_option("--target-spp", o->target_spp, "Paths per pixel of rendered targets")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--defensive-sampling", o->defensive_fraction,
                 "Fraction of sampled path directions drawn uniformly where the medulla scatters")
      ->check(CLI::Range(0.0, 0.9));
  AddMemoryLimitFlag(app, &o->memory_limit);
}

CLI::Option* AddMemoryLimitFlag(CLI::App& app, uint64_t* bytes) {
  const CLI::Validator size(
      [](std::string& text) {
        return ParseMemorySize(text) > 0 ? std::string() : "not a memory size (e.g. 500M, 4G): " + text;
      },
      "");
  return app
      .add_option_function<std::string>(
          "--memory-limit", [bytes](const std::string& text) { *bytes = ParseMemorySize(text); },
          "Memory the command may use, e.g. 4G (K, M, G, T: powers of 1024); default and at most: the cgroup's "
          "limit or physical memory. Settings estimated to need more are refused before any work")
      ->check(size)
      ->type_name("SIZE");
}

namespace {

// Former names of flags, and what they are now.
constexpr std::pair<const char*, const char*> kRenamedFlags[] = {
    {"--batch", "--adam-batch"}, {"--spp", "--adam-spp"},
    {"--deriv-spp", "--adam-deriv-spp"}, {"--lr", "--adam-lr"},
    {"--lr-decay-steps", "--adam-lr-decay-steps"}, {"--sampling", "--lm-sampling"}};

void AddLmFlags(CLI::App& app, LmOptions* o) {
  app.add_option("--lm-pixels", o->pixels, "LM: pixels per outer iteration")->check(CLI::Range(1, 1 << 22));
  app.add_option("--lm-start-pixels", o->start_pixels,
                 "LM: pixels of the first outer iteration; later ones grow by the norm test up to --lm-pixels (0: "
                 "--lm-pixels from the start)")
      ->check(CLI::Range(0, 1 << 22));
  app.add_option("--lm-spp", o->spp, "LM: value paths per pixel")->check(CLI::Range(1, 1 << 20));
  app.add_option("--lm-deriv-spp", o->deriv_spp, "LM: variation (Jacobian) paths per pixel")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--lm-inner", o->inner, "LM: iterations per subset")->check(CLI::Range(1, 1000));
  app.add_option("--lm-outer", o->max_outer, "LM: outer iterations at most")->check(CLI::Range(1, 100000));
  app.add_option("--lm-step-limit", o->step_limit,
                 "LM: largest move per outer iteration, as a fraction of each range (0: none)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--lm-line-search", o->line_search, "LM: Ceres' projected line search after each step (on or off)");
  app.add_option("--lm-initial-radius", o->initial_radius, "LM: initial trust-region radius of each subset's solve")
      ->check(CLI::PositiveNumber & FiniteNumber());
  app.add_option("--lm-settle-window", o->settle_window,
                 "LM: stop when the means of the last two windows of this many iterates agree (0: never)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--lm-settle-tolerance", o->settle_tolerance,
                 "LM: that agreement, as a fraction of each parameter's range")
      ->check(CLI::PositiveNumber);
  app.add_option("--lm-broad-outer", o->broad_outer,
                 "LM: outer iterations that hold beta_m and beta_n above a falling floor (broad lobes first; default "
                 "30% of --lm-outer; 0: none)")
      ->check(CLI::Range(0, 100000));
  app.add_option("--lm-broad-floor", o->broad_floor,
                 "LM: that floor at the first outer iteration, as a fraction of each roughness's range")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--lm-starts", o->starts,
                 "LM: starts of the global phase (the given start, the box's centre, random points); 1: none")
      ->check(CLI::Range(1, 64));
  app.add_option("--lm-explore-outer", o->explore_outer, "LM: outer iterations from each start of the global phase")
      ->check(CLI::Range(1, 1000));
  AddEnumOption(app, "--lm-sampling", &o->sampling, SamplingNames(), "LM pixel sampling: uniform (default) or balanced");
  app.add_option("--lm-refine-pixels", o->refine_pixels,
                 "LM: pixels of a last refinement from the tail average (more than the covered pixels: each once; 0: "
                 "none)")
      ->check(CLI::Range(0, 4194304));
  app.add_option("--lm-refine-outer", o->refine_outer, "LM: outer iterations of the refinement")
      ->check(CLI::Range(1, 1000));
  app.add_option("--lm-refine-spp", o->refine_spp, "LM: value paths per pixel of the refinement")
      ->check(CLI::Range(1, 1048576));
  app.add_option("--lm-refine-deriv-spp", o->refine_deriv_spp, "LM: variation paths per pixel of the refinement")
      ->check(CLI::Range(1, 1048576));
  app.add_option("--lm-refine-inner", o->refine_inner, "LM: Ceres iterations per refinement subset")
      ->check(CLI::Range(1, 1000));
}

void AddAdamFlags(CLI::App& app, AdamOptions* o) {
  app.add_option("--adam-batch", o->batch, "Adam: pixels per step")->check(CLI::Range(1, 1 << 20));
  app.add_option("--adam-spp", o->spp, "Adam: radiance paths per pixel")->check(CLI::Range(1, 1 << 24));
  app.add_option("--adam-deriv-spp", o->deriv_spp, "Adam: derivative paths per pixel")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--adam-lr", o->lr, "Adam: step, as a fraction of each bound range")
      ->check(CLI::PositiveNumber & FiniteNumber());
  app.add_option("--adam-lr-decay-steps", o->lr_decay_steps,
                 "Adam: the step decays as lr / (1 + step / this); 0 keeps it constant")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  app.add_option("--adam-steps", o->steps, "Adam: steps at most (0: time budget)")->check(CLI::NonNegativeNumber);
}

void AddEvaluationFlags(CLI::App& app, EvaluationOptions* o) {
  app.add_option("--eval-spp", o->eval_spp, "Paths per pixel of the final evaluation render")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--initial-spp", o->initial_spp, "Paths per pixel of the initial values' render, at most --eval-spp")
      ->check(CLI::Range(1, 1 << 24));
  app.add_option("--uncertainty-spp", o->uncertainty_spp,
                 "Paths per pixel of the uncertainty's 2048 pixels (0: --lm-deriv-spp)")
      ->check(CLI::Range(0, 1 << 20));
}

// Hidden flags under the former names, so that they fail with the new name
// (CheckRenamedFlags) rather than as unknown.
void AddRenamedFlags(CLI::App& app) {
  for (const auto& [old_name, new_name] : kRenamedFlags) {
    app.add_option(old_name, CLI::callback_t{}, std::string("renamed ") + new_name)->group("");
  }
}

}  // namespace

void AddEstimateFlags(CLI::App& app, EstimateOptions* o) {
  AddEnumOption(app, "--solver", &o->solver, SolverNames(), "lm (default) or adam");
  app.add_option("--out", o->out_dir, "Output folder");
  app.add_option("--seed", o->seed, "Random seed");
  app.add_option("--time-budget", o->time_budget, "Seconds of estimation at most")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  AddExperimentFlags(app, &o->experiment);
  AddLmFlags(app, &o->lm);
  AddAdamFlags(app, &o->adam);
  AddEvaluationFlags(app, &o->evaluation);
  AddRenamedFlags(app);
}

void AddProbeFlags(CLI::App& app, ProbeOptions* probe) {
  app.add_option("--probe-pixels", probe->pixels, "Pixels of the common loss measure")->check(CLI::Range(1, 1 << 20));
  app.add_option("--probe-spp", probe->spp, "Paths per pixel of each of its two path sets")
      ->check(CLI::Range(1, 1 << 20));
  app.add_option("--probe-seed", probe->seed, "Seed of the probe's pixels and paths");
}

void CheckRenamedFlags(const CLI::App& app) {
  for (const auto& [old_name, new_name] : kRenamedFlags) {
    const CLI::Option* option = app.get_option_no_throw(old_name);
    // Only the hidden ones: `render` has a --spp of its own.
    const bool hidden_rename = option && option->get_description().rfind("renamed ", 0) == 0;
    if (hidden_rename && option->count() > 0) {
      throw InputError(std::string(old_name) + " is now " + new_name + " (Adam's flags start with --adam-, LM's with --lm-)");
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) CheckRenamedFlags(*sub);
}

}  // namespace hairceres
