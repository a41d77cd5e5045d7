// `hairceres suite`: the estimator against the Fisher bound on random truths
// (src/report/suite.h).

#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "estimate_flags.h"
#include "solve/experiment.h"

namespace hairceres {

CLI::App* AddSuiteCommand(CLI::App& app, SuiteOptions* o) {
  CLI::App* sub = app.add_subcommand(
      "suite", "Accuracy on random truths against the Fisher bound: suite.json and report.html");
  AddEstimateFlags(*sub, &o->estimate);
  for (const char* name : {"--scene", "--out", "--truth", "--init", "--target"}) sub->remove_option(sub->get_option(name));
  sub->add_option("--scene", o->scenes, "Scene file (repeatable; default: the default experiment's)");
  sub->add_option("--truths", o->truths, "Random truths per scene, half uniform and half light fur, plus the seed truth")
      ->check(CLI::Range(0, 1000));
  sub->add_option("--starts", o->starts, "Starts: seed (the seed's initial values), centre (of the box)")
      ->delimiter(',')
      ->check(CLI::IsMember({"seed", "centre"}));
  sub->add_option("--fisher-spp", o->fisher.spp, "Paths per pixel in each of the Fisher bound's two sets")
      ->check(CLI::Range(2, 1 << 20));
  sub->add_option("--out", o->out_dir, "Output folder (estimates in <out>/<scene>/<truth>/<start>)");
  sub->add_flag("--quick", "The tiny scene, two truths and the seed truth, from the seed's start, few paths: CI time");
  return sub;
}

// --quick: the settings not given on the command line.
void ApplyQuick(const CLI::App& command, SuiteOptions* o) {
  const auto given = [&](const char* name) { return command.get_option(name)->count() > 0; };
  // The source tree's tests/scenes/tiny.json, beside data/scenes/default.json.
  const std::filesystem::path source = std::filesystem::path(DefaultScenePath()).parent_path().parent_path().parent_path();
  if (!given("--scene")) o->scenes = {(source / "tests" / "scenes" / "tiny.json").string()};
  if (!given("--truths")) o->truths = 2;
  if (!given("--starts")) o->starts = {"seed"};
  if (!given("--fisher-spp")) o->fisher.spp = 128;
  if (!given("--target-spp")) o->estimate.experiment.target_spp = 256;
  if (!given("--eval-spp")) o->estimate.evaluation.eval_spp = 64;
  if (!given("--lm-outer")) o->estimate.lm.max_outer = 6;
  if (!given("--lm-pixels")) o->estimate.lm.pixels = 64;
  if (!given("--lm-spp")) o->estimate.lm.spp = 64;
  if (!given("--lm-deriv-spp")) o->estimate.lm.deriv_spp = 64;
  if (!given("--adam-steps")) o->estimate.adam.steps = 30;
  if (!given("--adam-spp")) o->estimate.adam.spp = 256;
  o->estimate.evaluation.render_initial = false;
}

int RunSuiteCommand(SuiteOptions o, const CLI::App& command) {
  if (command.get_option("--quick")->count() > 0) ApplyQuick(command, &o);
  o.command_words = ReportCommands(command, {}).command_words;
  return RunSuite(o);
}

}  // namespace hairceres
