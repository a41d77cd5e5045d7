// `hairceres sweep`: accuracy against time over solver settings. Each grid
// point is one estimate into <out>/runs/<id>, capped at the run budget; its
// image error is the probe's loss at its estimate, its parameter error the
// RMS over the free parameters of |estimate - truth| / range. sweep.json and
// report.html are rewritten after every run, so an interrupted sweep keeps
// every finished point.
#pragma once

#include <string>
#include <vector>

#include "solve/options.h"
#include "solve/probe.h"

namespace hairceres {

struct SweepOptions {
  EstimateOptions estimate;  // settings common to every run
  std::string out_dir = "out/sweep";
  // The runs' final renders' paths unless given (their image error is the
  // probe's; image_rel_mse is informational here).
  bool eval_spp_given = false;
  int default_eval_spp = 64;
  bool quick = false;
  double run_budget = 0.0;  // seconds per run; 0: 60 (--quick: 10)
  std::vector<Solver> solvers = {Solver::kLm, Solver::kAdam};
  // The grid, per solver a full factorial of its lists (empty: the mode's
  // defaults); Adam always includes the paper's 16/8192/128.
  std::vector<int> lm_pixels, lm_spp, lm_deriv_spp;
  std::vector<int> adam_batch, adam_spp, adam_deriv_spp;
  ProbeOptions probe;
  // For the report's "reproduce" lines (as CompareOptions).
  std::vector<std::string> command_words;
  std::vector<std::string> run_arguments;
};

// Returns the exit status (130 when interrupted).
int RunSweep(const SweepOptions& options);

}  // namespace hairceres
