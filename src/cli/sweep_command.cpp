#include <map>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "estimate_flags.h"

namespace hairceres {

CLI::App* AddSweepCommand(CLI::App& app, SweepOptions* o) {
  CLI::App* sub = app.add_subcommand("sweep", "Accuracy against time over solver settings: report.html and sweep.json");
  AddEstimateFlags(*sub, &o->estimate);
  for (const char* name : {"--solver", "--out", "--time-budget", "--lm-pixels", "--lm-spp", "--lm-deriv-spp",
                           "--adam-batch", "--adam-spp", "--adam-deriv-spp"}) {
    sub->remove_option(sub->get_option(name));
  }
  sub->add_option("--out", o->out_dir, "Output folder (runs in <out>/runs/<id>)");
  sub->add_flag("--quick", o->quick, "A smaller grid and 10 s runs: about 2 minutes");
  sub->add_option("--run-budget", o->run_budget, "Seconds of estimation per run at most (0: 60, --quick 10)")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  AddEnumListOption(*sub, "--solvers", &o->solvers, SolverNames(), "Solvers to sweep");
  AddProbeFlags(*sub, &o->probe);
  const auto counts = CLI::Range(1, 1 << 24);
  sub->add_option("--lm-pixels", o->lm_pixels, "LM pixels per outer iteration, e.g. 32,128")->delimiter(',')->check(counts);
  sub->add_option("--lm-spp", o->lm_spp, "LM value paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--lm-deriv-spp", o->lm_deriv_spp, "LM variation paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--adam-batch", o->adam_batch, "Adam pixels per step")->delimiter(',')->check(counts);
  sub->add_option("--adam-spp", o->adam_spp, "Adam radiance paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--adam-deriv-spp", o->adam_deriv_spp, "Adam derivative paths per pixel")->delimiter(',')->check(counts);
  return sub;
}

int RunSweepCommand(SweepOptions o, const CLI::App& command) {
  o.eval_spp_given = command.get_option("--eval-spp")->count() > 0;
  const ReportCommandLines lines = ReportCommands(
      command, {"--out", "--quick", "--run-budget", "--solvers", "--lm-pixels", "--lm-spp", "--lm-deriv-spp",
                "--adam-batch", "--adam-spp", "--adam-deriv-spp", "--probe-pixels", "--probe-spp", "--probe-seed"});
  o.command_words = lines.command_words;
  o.run_arguments = lines.run_arguments;
  return RunSweep(o);
}

}  // namespace hairceres
