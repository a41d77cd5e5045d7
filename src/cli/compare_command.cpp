#include <algorithm>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "estimate_flags.h"
#include "solve/input_error.h"

namespace hairceres {

CLI::App* AddCompareCommand(CLI::App& app, CompareOptions* o) {
  CLI::App* sub = app.add_subcommand("compare", "Adam against LM on one experiment: report.html and compare.json");
  AddEstimateFlags(*sub, &o->estimate);
  for (const char* name : {"--solver", "--out", "--time-budget"}) sub->remove_option(sub->get_option(name));
  sub->add_option("--out", o->out_dir, "Output folder (runs in <out>/lm and <out>/adam)");
  sub->add_option("--time-budget", o->time_budget, "Seconds of Adam; LM stops by its own rule, at the latest then")
      ->check(CLI::PositiveNumber & FiniteNumber());
  sub->add_flag("--report-only", o->report_only,
                "Reuse the runs in <out>/lm and <out>/adam: measure and report again without running");
  sub->add_option("--seeds", o->seeds, "Seeds, each solver once per seed, e.g. 1,2,3 (default: --seed)")
      ->delimiter(',');
  AddProbeFlags(*sub, &o->probe);
  sub->add_option("--probe-points", o->probe_points, "Estimates of a long history that are measured")
      ->check(CLI::Range(2, 100000));
  return sub;
}

int RunCompareCommand(CompareOptions o, const CLI::App& command) {
  o.eval_spp_given = command.get_option("--eval-spp")->count() > 0;
  if (o.seeds.empty()) o.seeds = {o.estimate.seed};
  for (size_t i = 0; i < o.seeds.size(); ++i) {
    if (std::count(o.seeds.begin(), o.seeds.end(), o.seeds[i]) > 1) {
      throw InputError("--seeds: seed " + std::to_string(o.seeds[i]) + " is given twice");
    }
  }
  const ReportCommandLines lines = ReportCommands(
      command, {"--out", "--time-budget", "--seed", "--seeds", "--probe-pixels", "--probe-spp", "--probe-seed",
                "--probe-points", "--report-only"});
  o.command_words = lines.command_words;
  o.run_arguments = lines.run_arguments;
  return RunCompare(o);
}

}  // namespace hairceres
