// `hairceres fisher`: the Fisher information of a scene's images at given
// parameters and the bound it puts on each parameter, with a verdict
// (src/solve/fisher.h, docs/fisher.md). It needs no target: it traces its own
// paths at the parameters and bounds what a target of --target-spp paths
// rendered there could tell.

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "estimate_flags.h"
#include "solve/experiment.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"

namespace hairceres {

CLI::App* AddFisherCommand(CLI::App& app, FisherCommandOptions* o) {
  CLI::App* sub = app.add_subcommand(
      "fisher", "The Fisher information of the images at parameters: the bound and verdict per parameter");
  sub->add_option("--scene", o->experiment.scene_path, "Scene file (default: the built-in experiment)");
  sub->add_option("--params", o->params_path, "Parameter file: where the information is measured")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--target-spp", o->fisher.target_spp, "Paths per pixel of the target whose noise is bounded")
      ->check(CLI::Range(1, 1 << 24));
  sub->add_option("--spp", o->fisher.spp, "Paths per pixel in each of the two independent path sets")
      ->check(CLI::Range(2, 1 << 20));
  sub->add_option("--pixels", o->fisher.pixels, "Covered pixels drawn uniformly (0: all of them)")
      ->check(CLI::Range(0, 1 << 24));
  sub->add_option("--fix", o->experiment.fix, "Parameters held fixed (known), e.g. kappa,g");
  sub->add_option("--threads", o->experiment.threads, "Threads (0: all cores)")->check(CLI::Range(0, 1024));
  sub->add_option("--seed", o->fisher.seed, "Seed of the paths (and of the --pixels draw)");
  sub->add_option("--defensive-sampling", o->experiment.defensive_fraction,
                  "Fraction of sampled path directions drawn uniformly where the medulla scatters")
      ->check(CLI::Range(0.0, 0.9));
  sub->add_option("-o,--out", o->out_path, "JSON file written (default fisher.json)");
  AddMemoryLimitFlag(*sub, &o->experiment.memory_limit);
  return sub;
}

int RunFisherCommand(const FisherCommandOptions& command) {
  FisherCommandOptions o = command;
  CheckOutputPath(o.out_path);
  // The parameters are the start: they decide the simulated effects and
  // what is frozen, as in an estimate. No target is needed.
  o.experiment.init_path = o.params_path;
  o.experiment.truth_path.clear();
  o.experiment.load_targets = false;
  const InterruptHandler interrupt_handler;
  const Experiment e = SetUpExperiment(o.experiment, [&](const Experiment& set_up) {
    const MemoryModel m = ModelOf(set_up, o.experiment);
    // No target is rendered or read: the targets are zero images.
    MemoryEstimate estimate;
    estimate.base = m.resident;
    for (size_t pixels : m.view_pixels) estimate.kept.push_back({"a zero target", 4.0 * double(pixels)});
    estimate.phases.push_back(FisherMemory(m, o.fisher, "--spp"));
    CheckMemory(estimate, AvailableMemory(o.experiment.memory_limit));
  });
  std::fprintf(stderr, "%s; %zu covered pixels in %zu view(s)\neffects: %s\n",
               e.is_default ? "default experiment" : e.setup.scene.path.c_str(), e.pool.size(),
               e.setup.scene.views.size(), e.setup.effects.Summary().c_str());
  const FisherResult r = ComputeFisher(e, e.init, e.StartExposures(), o.fisher);
  std::printf("%s", FisherTable(r).c_str());
  WriteFileAtomically(o.out_path, FisherToJson(r, e).dump(2) + "\n");
  std::fprintf(stderr, "fisher: %d pixels x 2 x %d paths in %.1f s; wrote %s\n", r.pixels, o.fisher.spp, r.seconds,
               o.out_path.c_str());
  return 0;
}

}  // namespace hairceres
