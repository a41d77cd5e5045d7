// One estimate end to end on a set-up experiment: the solver, the final
// evaluation and the run record (result.json, history.csv, the images) in the
// output folder. The command line (src/cli/) sets up the experiment and the
// folder; compare and sweep run several estimates on one experiment.
#pragma once

#include <nlohmann/json.hpp>

#include "solve/experiment.h"
#include "solve/options.h"
#include "solve/run_record.h"

namespace hairceres {

// Writes into options.out_dir, which must exist. On Ctrl-C the solver stops
// at its next iteration and the record holds the best estimate so far
// ("interrupted": true).
RunRecord Estimate(const Experiment& e, const EstimateOptions& options);

// The settings as result.json records them (without "fixed").
nlohmann::json SettingsJson(const EstimateOptions& options, const Experiment& e);

// SetUpExperiment for results in `folder`: when it fails (or `before_targets`
// refuses), a folder that did not exist before (CreateOutputFolder's answer)
// is removed again, so that bad input leaves nothing behind.
Experiment SetUpExperimentIn(const ExperimentOptions& options, const std::string& folder, bool folder_existed,
                             const ExperimentCheck& before_targets = {});

// Requests beyond the scene are capped (PixelSampler::DrawSubset): more LM
// pixels (or Adam pixels per step) than the scene covers use each covered
// pixel once. The notes that say so (printed as they are made).
std::vector<std::string> CapNotes(const Experiment& e, const EstimateOptions& options);

// What the experiment is, on stderr: scene, covered pixels, effects, where
// the target came from, what is frozen.
void PrintExperiment(const Experiment& e);

}  // namespace hairceres
