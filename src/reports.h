// The report subcommands: `hairceres compare` (Adam against LM on one
// experiment) and `hairceres sweep` (accuracy against time over solver
// settings). Both compose RunEstimate, one output folder per run, and write
// report.html plus a JSON summary beside them.
#pragma once

#include <string>
#include <vector>

#include "estimate.h"

namespace CLI {
class App;
}

namespace hairceres {

struct CompareOptions {
  EstimateOptions estimate;  // both runs' settings; solver, out_dir and time_budget are set per run
  std::string out_dir = "out/compare";
  double time_budget = 600.0;  // Adam runs this long; LM stops by its own rule, at the latest then
  ProbeOptions probe;
  bool report_only = false;  // reuse <out>/lm and <out>/adam
  int probe_points = 40;  // a long history is thinned to about this many probed estimates
  // Unless --eval-spp is given, the two final renders use 1024 paths (the
  // probe measures the losses; image_rel_mse then has a noise floor of about
  // 0.015 on the default experiment, against 0.0034 at the estimator's 8192).
  int default_eval_spp = 1024;
};

// Adds the `compare` subcommand (the estimator's options, less --solver).
CLI::App* AddCompareCommand(CLI::App& app, CompareOptions* options);
// `command` is the parsed subcommand, for the command lines in the report.
int RunCompareCommand(const CompareOptions& options, const CLI::App& command);

struct SweepOptions {
  EstimateOptions estimate;  // settings common to every run
  std::string out_dir = "out/sweep";
  // Unless --eval-spp is given, the runs' final renders use 64 paths (their
  // image error is the probe's; image_rel_mse is informational here).
  int default_eval_spp = 64;
  bool quick = false;
  double run_budget = 0.0;  // seconds per run; 0: 60 (--quick: 10)
  std::vector<std::string> solvers = {"lm", "adam"};
  // The grid, per solver a full factorial of its lists (empty: the mode's
  // defaults); Adam always includes the paper's 16/8192/128.
  std::vector<int> lm_pixels, lm_spp, lm_deriv_spp;
  std::vector<int> batch, spp, deriv_spp;
  // The final image error of each run: compare's probe at its estimate.
  ProbeOptions probe;
};

CLI::App* AddSweepCommand(CLI::App& app, SweepOptions* options);
int RunSweepCommand(const SweepOptions& options, const CLI::App& command);

// `hairceres probe`: the common loss at parameter files, and with --segment
// at evenly spaced points between two of them (a barrier between two
// estimates means two basins). Writes a JSON file and prints a table.
struct ProbeCommandOptions {
  EstimateOptions estimate;  // the experiment: scene, target, truth, start (effects), threads
  std::vector<std::string> params_paths;
  int segment = 0;
  std::string out_path = "probe.json";
  ProbeOptions probe;
};

CLI::App* AddProbeCommand(CLI::App& app, ProbeCommandOptions* options);
int RunProbeCommand(const ProbeCommandOptions& options);

}  // namespace hairceres
