// `hairceres suite`: the estimator's accuracy against what the images
// determine. Per scene it draws truths (half uniform inside the bounds, half
// light fur: sigma_c_a and sigma_m_a uniform in [0, 1]) plus the seed truth,
// renders each target, runs the estimator from starts that do not depend on
// the truth (the seed's initial values, the centre of the box), computes the
// Fisher bound at each truth (solve/fisher.h) and judges each parameter:
// a determined one (bound <= 2% of its range) passes within 5% of its range
// of the truth, an undetermined one (> 10%) passes when reported undetermined;
// weak ones, and those whose bound is unresolved, are shown, not judged. suite.json and report.html are rewritten
// after every estimate.
#pragma once

#include <string>
#include <vector>

#include "render/fur_params.h"
#include "render/rng.h"
#include "solve/fisher.h"
#include "solve/options.h"

namespace hairceres {

struct SuiteOptions {
  EstimateOptions estimate;         // common to every run (solver, LM/Adam flags, target and eval paths)
  std::vector<std::string> scenes;  // empty: the default experiment's scene
  int truths = 12;                  // random truths per scene, plus the seed truth
  std::vector<std::string> starts = {"seed", "centre"};
  FisherOptions fisher;             // its target_spp is the experiment's
  std::string out_dir = "out/suite";
  std::vector<std::string> command_words;  // for the report's "reproduce" line
};

struct SuiteTruth {
  std::string name;  // "seed", "uniform1", "light2", ...
  std::string kind;  // "seed", "uniform", "light"
  FurParams<double> params;
};

// The seed truth, then `count` random truths: the first half uniform, the
// rest light fur. kappa stays inside (0, 1): the medulla is simulated.
std::vector<SuiteTruth> DrawSuiteTruths(int count, Rng& rng);

// The start of a name: "seed" (the seed's initial values), "centre".
FurParams<double> SuiteStart(const std::string& name);

// Whether a parameter passes: determined within 5% of its range, undetermined
// when reported so; null (not judged) for weak and fixed ones, and where the
// bound is unresolved (its verdict cannot be trusted).
inline constexpr double kSuiteTolerancePercent = 5.0;
std::optional<bool> SuitePass(Verdict verdict, bool resolved, double error_percent, bool reported_undetermined);

// Returns the exit status (130 when interrupted).
int RunSuite(const SuiteOptions& options);

}  // namespace hairceres
