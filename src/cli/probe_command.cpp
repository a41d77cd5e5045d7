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

int RunProbeCommand(const ProbeCommandOptions& o) {
  if (o.segment > 0 && o.params_paths.size() != 2) {
    throw InputError("--segment needs exactly two --params files (" + std::to_string(o.params_paths.size()) +
                     " given)");
  }
  CheckOutputPath(o.out_path);
  struct Point {
    std::string label;
    double t;  // position on the segment (0: first file, 1: second); NaN off it
    FurParams<double> params;
  };
  std::vector<Point> points;
  for (const std::string& path : o.params_paths) points.push_back({path, NAN, LoadParamsOrResult(path)});
  if (o.segment > 0) {
    const FurParams<double> a = points[0].params, b = points[1].params;
    points[0].t = 0.0;
    points[1].t = 1.0;
    // Between the endpoints, in order; the endpoints' own rows are above.
    for (int k = 1; k <= o.segment; ++k) {
      const double t = double(k) / double(o.segment + 1);
      FurParams<double> p;
      for (int i = 0; i < kNumFurParams; ++i) p[i] = a[i] + t * (b[i] - a[i]);
      std::ostringstream label;
      label << "segment t=" << t;
      points.push_back({label.str(), t, p});
    }
  }
  const InterruptHandler interrupt_handler;
  std::vector<FurParams<double>> params;
  for (const Point& p : points) params.push_back(p.params);
  std::fprintf(stderr, "probe: %zu point(s), %d pixels x 2 x %d paths each\n", points.size(), o.probe.pixels,
               o.probe.spp);
  const std::vector<double> losses = ProbeLosses(SetUpExperiment(o.experiment), params, o.probe);

  nlohmann::json j;
  j["probe"] = {{"pixels", o.probe.pixels}, {"spp", o.probe.spp}, {"seed", o.probe.seed}};
  j["points"] = nlohmann::json::array();
  for (size_t k = 0; k < points.size(); ++k) {
    const Point& p = points[k];
    // A point whose every pixel failed has no loss (null, never NaN).
    const nlohmann::json loss = std::isfinite(losses[k]) ? nlohmann::json(losses[k]) : nlohmann::json(nullptr);
    j["points"].push_back({{"label", p.label},
                           {"segment_t", std::isfinite(p.t) ? nlohmann::json(p.t) : nlohmann::json(nullptr)},
                           {"params", FurParamsToJson(p.params)},
                           {"loss", loss}});
    std::printf("%-40s %s\n", p.label.c_str(), loss.is_null() ? "null" : std::to_string(losses[k]).c_str());
  }
  WriteFileAtomically(o.out_path, j.dump(2) + "\n");
  std::fprintf(stderr, "probe: wrote %s\n", o.out_path.c_str());
  return 0;
}

}  // namespace hairceres
