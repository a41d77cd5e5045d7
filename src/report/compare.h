// `hairceres compare`: LM and Adam on one experiment (scene, target, start,
// seed), each an ordinary estimate in its own folder; then, off the clock,
// every logged estimate of both is measured with one probe (solve/probe.h),
// the common loss for "time to reach a loss". report.html and compare.json
// tie them together; docs/schemas.md lists compare.json's keys.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "solve/options.h"
#include "solve/probe.h"

namespace hairceres {

struct CompareOptions {
  EstimateOptions estimate;  // the runs' settings; solver, seed, out_dir and time_budget are set per run
  // Each solver runs once per seed: into <out>/lm and <out>/adam for one
  // seed, <out>/seed<N>/lm and .../adam for several.
  std::vector<uint64_t> seeds;
  std::string out_dir = "out/compare";
  double time_budget = 600.0;  // Adam runs this long; LM stops by its own rule, at the latest then
  ProbeOptions probe;
  bool report_only = false;    // reuse <out>/lm and <out>/adam
  int probe_points = 40;       // a long history is thinned to about this many probed estimates
  // The final renders' paths unless given: the probe measures the losses.
  bool eval_spp_given = false;
  int default_eval_spp = 1024;
  // For the report's "reproduce" lines: the compare command's words, and the
  // given arguments each run's command line repeats.
  std::vector<std::string> command_words;
  std::vector<std::string> run_arguments;
};

// Returns the exit status (130 when interrupted: what finished is reported).
int RunCompare(const CompareOptions& options);

}  // namespace hairceres
