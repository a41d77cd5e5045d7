// `hairceres probe`: compare's common loss (ProbeLosses) at parameter files
// of the user's choosing, and along the straight segment between two of them.
// It answers what the solvers' own noisy losses cannot: is one estimate a
// better fit than another, and do two lie in the same basin (no barrier on
// the segment between them)?

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "estimate_flags.h"
#include "cost/parameter_block.h"
#include "solve/input_error.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"
#include "solve/run_record.h"

namespace hairceres {

CLI::App* AddProbeCommand(CLI::App& app, ProbeCommandOptions* o) {
  CLI::App* sub = app.add_subcommand(
      "probe", "The common loss of compare at parameter files, and along the segment between two");
  // The experiment's options only: scene, target, truth and the start (whose
  // values and fixed parameters decide the simulated effects, as in an estimate).
  AddExperimentFlags(*sub, &o->experiment);
  sub->add_option("--params", o->params_paths, "Parameter or result.json files to measure (one or more)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--segment", o->segment,
                  "With two --params: also this many evenly spaced points strictly between them")
      ->check(CLI::Range(0, 1000));
  sub->add_option("-o,--out", o->out_path, "JSON file written (default probe.json)");
  AddProbeFlags(*sub, &o->probe);
  return sub;
}

namespace {

struct ProbeCommandPoint {
  std::string label;
  double t;  // position on the segment (0: first file, 1: second); NaN off it
  Solution solution;
};

// `segment` evenly spaced points strictly between a and b (exposures in log).
std::vector<ProbeCommandPoint> Segment(const Solution& a, const Solution& b, int segment) {
  std::vector<ProbeCommandPoint> points;
  for (int k = 1; k <= segment; ++k) {
    const double t = double(k) / double(segment + 1);
    Solution p;
    for (int i = 0; i < kNumFurParams; ++i) p.params[i] = a.params[i] + t * (b.params[i] - a.params[i]);
    if (a.exposure.size() == b.exposure.size()) {
      for (size_t v = 0; v < a.exposure.size(); ++v) {
        p.exposure.push_back(std::exp(std::log(a.exposure[v]) + t * (std::log(b.exposure[v]) - std::log(a.exposure[v]))));
      }
    }
    std::ostringstream label;
    label << "segment t=" << t;
    points.push_back({label.str(), t, p});
  }
  return points;
}

}  // namespace

int RunProbeCommand(const ProbeCommandOptions& o) {
  if (o.segment > 0 && o.params_paths.size() != 2) {
    throw InputError("--segment needs exactly two --params files (" + std::to_string(o.params_paths.size()) +
                     " given)");
  }
  CheckOutputPath(o.out_path);
  std::vector<ProbeCommandPoint> points;
  for (const std::string& path : o.params_paths) points.push_back({path, NAN, LoadParamsOrResult(path)});
  if (o.segment > 0) {
    points[0].t = 0.0;
    points[1].t = 1.0;
    // Between the endpoints, in order; the endpoints' own rows are above.
    for (ProbeCommandPoint& p : Segment(points[0].solution, points[1].solution, o.segment)) points.push_back(p);
  }
  const InterruptHandler interrupt_handler;
  // Settings that cannot fit are refused before the targets are rendered.
  const auto check_memory = [&](const Experiment& e) {
    const MemoryModel m = ModelOf(e, o.experiment);
    MemoryEstimate estimate = ExperimentMemory(m, o.experiment);
    estimate.phases.push_back(ProbeMemory(m, o.probe));
    CheckMemory(estimate, AvailableMemory(o.experiment.memory_limit));
  };
  const Experiment e = SetUpExperiment(o.experiment, check_memory);
  std::vector<Solution> solutions;
  for (const ProbeCommandPoint& p : points) {
    if (!p.solution.exposure.empty() && p.solution.exposure.size() != e.setup.scene.views.size()) {
      throw InputError(p.label + ": its exposures are for " + std::to_string(p.solution.exposure.size()) +
                       " view(s), the scene has " + std::to_string(e.setup.scene.views.size()));
    }
    solutions.push_back(p.solution);
  }
  std::fprintf(stderr, "probe: %zu point(s), %d pixels x 2 x %d paths each\n", points.size(), o.probe.pixels,
               o.probe.spp);
  const std::vector<double> losses = ProbeLosses(e, solutions, o.probe);

  nlohmann::json j;
  j["probe"] = {{"pixels", o.probe.pixels}, {"spp", o.probe.spp}, {"seed", o.probe.seed}};
  j["points"] = nlohmann::json::array();
  for (size_t k = 0; k < points.size(); ++k) {
    const ProbeCommandPoint& p = points[k];
    // A point whose every pixel failed has no loss (null, never NaN).
    const nlohmann::json loss = std::isfinite(losses[k]) ? nlohmann::json(losses[k]) : nlohmann::json(nullptr);
    j["points"].push_back({{"label", p.label},
                           {"segment_t", std::isfinite(p.t) ? nlohmann::json(p.t) : nlohmann::json(nullptr)},
                           {"params", FurParamsToJson(p.solution.params)},
                           {"exposure", p.solution.exposure},
                           {"loss", loss}});
    std::printf("%-40s %s\n", p.label.c_str(), loss.is_null() ? "null" : std::to_string(losses[k]).c_str());
  }
  WriteFileAtomically(o.out_path, j.dump(2) + "\n");
  std::fprintf(stderr, "probe: wrote %s\n", o.out_path.c_str());
  return 0;
}

}  // namespace hairceres
