// Subcommands of the hairceres command line. Each Add* binds a subcommand's
// flags to its options; each Run* returns the process exit status.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "report/compare.h"
#include "report/suite.h"
#include "report/sweep.h"
#include "solve/fisher.h"
#include "solve/options.h"
#include "solve/probe.h"

namespace CLI {
class App;
class Validator;
}

namespace hairceres {

// Rejects NaN and infinities, which CLI11's ranges let through (NaN fails
// every comparison). Compose with a range: CLI::PositiveNumber & FiniteNumber().
CLI::Validator FiniteNumber();

// The options given on `app`'s command line, as words ("--name", value...),
// leaving out those named in `skip` (e.g. "--out"): with the same program and
// subcommand they reproduce the run.
std::vector<std::string> GivenArguments(const CLI::App& app, const std::vector<std::string>& skip);

// A report's command lines: "hairceres <subcommand> <given...>", and the
// given arguments, less `own` (the report's own flags), that its runs repeat.
struct ReportCommandLines {
  std::vector<std::string> command_words;
  std::vector<std::string> run_arguments;
};
ReportCommandLines ReportCommands(const CLI::App& command, const std::vector<std::string>& own);

// hairceres [--solver lm|adam] ...: one estimate (the default experiment
// unless a scene is given).
int RunEstimateCommand(const EstimateOptions& options);

struct BcsdfCommandOptions {
  std::string params_path;
  double theta_i_deg = 0.0, theta_o_deg = 0.0, phi_deg = 0.0, h = 0.0;
  bool has_theta_i = false, has_theta_o = false, has_phi = false, has_h = false;
  std::string batch_path;
  std::string plot_path;
};

void AddBcsdfCommand(CLI::App& app, BcsdfCommandOptions* options);
int RunBcsdfCommand(const BcsdfCommandOptions& options);

struct RenderCommandOptions {
  std::string scene_path, params_path, output_path, derivatives_path, stats_path;
  int spp = 16;
  int threads = 0;
  uint64_t seed = 1;
  double exposure = 1.0;
  uint64_t memory_limit = 0;  // --memory-limit in bytes; 0: the cgroup's limit or physical memory
};

void AddRenderCommand(CLI::App& app, RenderCommandOptions* options);
int RunRenderCommand(const RenderCommandOptions& options);

// The estimator's flags, less --solver; --time-budget is Adam's.
CLI::App* AddCompareCommand(CLI::App& app, CompareOptions* options);
// `command` is the parsed subcommand, for the command lines in the report.
int RunCompareCommand(CompareOptions options, const CLI::App& command);

CLI::App* AddSweepCommand(CLI::App& app, SweepOptions* options);
int RunSweepCommand(SweepOptions options, const CLI::App& command);

// `hairceres probe`: the common loss at parameter files (or results), and
// with --segment at evenly spaced points between two of them (a barrier
// between two estimates means two basins). Writes JSON and prints a table.
struct ProbeCommandOptions {
  ExperimentOptions experiment;  // scene, target, truth, start (effects), threads
  std::vector<std::string> params_paths;
  int segment = 0;
  std::string out_path = "probe.json";
  ProbeOptions probe;
};

CLI::App* AddProbeCommand(CLI::App& app, ProbeCommandOptions* options);
int RunProbeCommand(const ProbeCommandOptions& options);

// `hairceres fisher`: the Fisher information at a parameter file and the
// bound it puts on each parameter (src/solve/fisher.h); writes JSON and
// prints a table.
struct FisherCommandOptions {
  ExperimentOptions experiment;  // scene, fix, threads, defensive share
  std::string params_path;
  FisherOptions fisher;
  std::string out_path = "fisher.json";
};

CLI::App* AddFisherCommand(CLI::App& app, FisherCommandOptions* options);
int RunFisherCommand(const FisherCommandOptions& options);

// `hairceres suite`: accuracy on random truths against the Fisher bound.
CLI::App* AddSuiteCommand(CLI::App& app, SuiteOptions* options);
int RunSuiteCommand(SuiteOptions options, const CLI::App& command);

}  // namespace hairceres
