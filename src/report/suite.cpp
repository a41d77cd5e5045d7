#include "report/suite.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "report/html.h"
#include "report/svg_plot.h"
#include "solve/estimate.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"
#include "solve/run_record.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct SuiteRun {
  std::string scene, start, dir;
  SuiteTruth truth;
  FisherBounds bounds;  // at the truth
  RunRecord record;
};

struct SuiteState {
  std::vector<SuiteRun> runs;
  bool interrupted = false, finished = false;
  std::string command;
};

json Optional(const std::optional<double>& v) { return v && std::isfinite(*v) ? json(*v) : json(nullptr); }

// One parameter of one run: error, bound, reported uncertainty, verdicts, pass.
json ParamJson(const SuiteRun& r, int i) {
  const std::string name(kFurParamNames[i]);
  const double range = kFurParamBounds[i].range();
  const double error = r.record.params[i] - r.truth.params[i];
  const bool reported_undetermined =
      std::find(r.record.undetermined.begin(), r.record.undetermined.end(), name) != r.record.undetermined.end();
  const Verdict verdict = r.bounds.verdict[i];
  const std::optional<double>& sigma = r.record.uncertainty[i];
  const bool resolved = r.bounds.resolved[i];
  const std::optional<bool> pass = SuitePass(verdict, resolved, 100.0 * std::abs(error) / range, reported_undetermined);
  return {{"truth", r.truth.params[i]},
          {"estimate", r.record.params[i]},
          {"error", error},
          {"error_percent_of_range", 100.0 * error / range},
          {"bound", Optional(r.bounds.sd[i])},
          {"bound_percent_of_range", Optional(r.bounds.percent[i])},
          {"bound_sd_percent", Optional(r.bounds.percent_sd[i])},
          {"bound_resolved", resolved},
          {"uncertainty", Optional(sigma)},
          {"within_3_sigma", sigma ? json(std::abs(error) <= 3.0 * *sigma) : json(nullptr)},
          {"verdict", std::string(VerdictName(verdict))},
          {"verdict_at_estimate", r.record.verdict[i] ? json(std::string(VerdictName(*r.record.verdict[i]))) : json(nullptr)},
          {"reported_undetermined", reported_undetermined},
          {"pass", pass ? json(*pass) : json(nullptr)}};
}

json RunJson(const SuiteRun& r) {
  json params = json::object();
  for (int i = 0; i < kNumFurParams; ++i) params[std::string(kFurParamNames[i])] = ParamJson(r, i);
  return {{"scene", r.scene}, {"truth", r.truth.name}, {"kind", r.truth.kind}, {"start", r.start},
          {"dir", r.dir}, {"wall_seconds", r.record.wall_seconds}, {"image_rel_mse", Optional(r.record.image_rel_mse)},
          {"params", params}};
}

// Per scene: how many determined parameters passed, how many undetermined
// ones were reported so, the calibration of the reported sigma on the
// determined ones, the wall time. A verdict whose bound is unresolved (too
// noisy to place, docs/fisher.md) is counted apart and not judged.
json Summary(const json& runs) {
  json by_scene = json::object();
  for (const json& run : runs) {
    json& s = by_scene[run["scene"].get<std::string>()];
    if (s.is_null()) s = {{"determined", 0}, {"determined_pass", 0}, {"undetermined", 0}, {"undetermined_pass", 0},
                          {"determined_with_sigma", 0}, {"determined_within_3_sigma", 0}, {"unresolved", 0},
                          {"max_wall_seconds", 0.0}};
    s["max_wall_seconds"] = std::max(s["max_wall_seconds"].get<double>(), run["wall_seconds"].get<double>());
    for (const auto& [name, p] : run["params"].items()) {
      const std::string verdict = p["verdict"];
      if (verdict != "fixed" && p["bound_resolved"] != true) {
        s["unresolved"] = s["unresolved"].get<int>() + 1;
      } else if (verdict == "determined") {
        s["determined"] = s["determined"].get<int>() + 1;
        s["determined_pass"] = s["determined_pass"].get<int>() + (p["pass"] == true);
        if (p["within_3_sigma"].is_boolean()) {
          s["determined_with_sigma"] = s["determined_with_sigma"].get<int>() + 1;
          s["determined_within_3_sigma"] = s["determined_within_3_sigma"].get<int>() + (p["within_3_sigma"] == true);
        }
      } else if (verdict == "undetermined") {
        s["undetermined"] = s["undetermined"].get<int>() + 1;
        s["undetermined_pass"] = s["undetermined_pass"].get<int>() + (p["pass"] == true);
      }
    }
  }
  return by_scene;
}

std::string Cell(const json& v, bool percent = false) {
  if (v.is_boolean()) return v.get<bool>() ? "pass" : "<b>FAIL</b>";
  if (!v.is_number()) return v.is_string() ? XmlEscape(v.get<std::string>()) : "-";
  return ShortNumber(v.get<double>()) + (percent ? "%" : "");
}

std::string RunsTable(const json& runs) {
  std::vector<std::vector<std::string>> rows = {{"scene / truth / start", "parameter", "truth", "estimate",
                                                 "error % range", "bound % range", "its sd", "uncertainty", "verdict",
                                                 "reported undetermined", "pass"}};
  for (const json& run : runs) {
    const std::string id = XmlEscape(fs::path(run["scene"].get<std::string>()).stem().string() + " / " +
                                     run["truth"].get<std::string>() + " / " + run["start"].get<std::string>()) +
                           " (" + ShortNumber(run["wall_seconds"].get<double>()) + " s)";
    for (const auto& [name, p] : run["params"].items()) {
      if (p["verdict"] == "fixed") continue;
      rows.push_back({id, name, Cell(p["truth"]), Cell(p["estimate"]), Cell(p["error_percent_of_range"], true),
                      Cell(p["bound_percent_of_range"], true), Cell(p["bound_sd_percent"], true), Cell(p["uncertainty"]),
                      p["bound_resolved"] == true ? Cell(p["verdict"]) : Cell(p["verdict"]) + " (unresolved)",
                      p["reported_undetermined"].get<bool>() ? "yes" : "", Cell(p["pass"])});
    }
  }
  return HtmlTable(rows);
}

const char* VerdictColour(const std::string& verdict) {
  return verdict == "determined" ? "#2ca02c" : verdict == "weak" ? "#ff7f0e" : "#d62728";
}

// |error| against the bound (log-log, one point per run and parameter), and
// |error| / sigma (coverage: at most 3 for 90% of the determined ones).
std::string Plots(const json& runs) {
  SvgPlot error_plot({"error against bound", "bound (% of range)", "|error| (% of range)", true, true});
  SvgPlot coverage_plot({"coverage of the reported uncertainty", "bound (% of range)", "|error| / uncertainty", true, true});
  SvgPlot time_plot({"wall time per estimate", "estimate", "wall seconds", false, false});
  double lo = 1e300, hi = 0.0;
  for (const char* verdict : {"determined", "weak", "undetermined"}) {
    PlotSeries errors{verdict}, coverage{verdict};
    for (PlotSeries* s : {&errors, &coverage}) {
      s->colour = VerdictColour(verdict);
      s->line = false;
      s->markers = true;
    }
    for (const json& run : runs) {
      for (const auto& [name, p] : run["params"].items()) {
        if (p["verdict"] != verdict || !p["bound_percent_of_range"].is_number()) continue;
        const double bound = p["bound_percent_of_range"], error = std::abs(p["error_percent_of_range"].get<double>());
        const std::string tip = run["truth"].get<std::string>() + " " + name;
        errors.x.push_back(bound), errors.y.push_back(error), errors.tooltips.push_back(tip);
        lo = std::min(lo, bound), hi = std::max(hi, bound);
        if (!p["uncertainty"].is_number()) continue;
        coverage.x.push_back(bound), coverage.y.push_back(std::abs(p["error"].get<double>()) / p["uncertainty"].get<double>());
        coverage.tooltips.push_back(tip);
      }
    }
    error_plot.Add(errors);
    coverage_plot.Add(coverage);
  }
  if (hi > 0.0) {
    error_plot.Add({"|error| = bound", {lo, hi}, {lo, hi}, "#555555", true, false, true});
    coverage_plot.Add({"3 sigma", {lo, hi}, {3.0, 3.0}, "#555555", true, false, true});
  }
  PlotSeries wall{"", {}, {}, "#1f77b4", false, true};
  for (const json& run : runs) {
    wall.x.push_back(double(wall.x.size() + 1));
    wall.y.push_back(run["wall_seconds"].get<double>());
  }
  time_plot.Add(wall);
  return "<div class=\"plots\">\n" + error_plot.Render() + coverage_plot.Render() + time_plot.Render() + "</div>\n";
}

std::string SuitePage(const json& j, const SuiteState& s) {
  std::ostringstream body;
  body << "<h1>Accuracy suite</h1>\n<p>"
       << (s.interrupted ? "<strong>Interrupted</strong>: the finished estimates are shown. "
                         : (s.finished ? "" : "<strong>In progress</strong>. "))
       << "Per truth and parameter: the error of the estimate, the Fisher bound at the truth (our loss's, "
       << "for a target of " << j["target_spp"] << " paths), the reported uncertainty and the verdict. "
       << "Pass: a determined parameter (bound at most 2% of its range) within "
       << ShortNumber(kSuiteTolerancePercent) << "% of its range of the truth; an undetermined one (more than 10%) "
       << "reported undetermined; weak ones are not judged, nor are those whose bound is unresolved (its own "
       << "jackknife sd above a quarter of it: raise --fisher-spp).</p>\n"
       << Plots(j["runs"]) << "<h2>Summary</h2>\n" << HtmlPre(j["summary"].dump(2)) << "<h2>Estimates</h2>\n"
       << RunsTable(j["runs"]) << "<h2>Reproduce</h2>\n" << HtmlPre(s.command)
       << "<p>Numbers: <a href=\"suite.json\">suite.json</a>.</p>\n";
  return HtmlPage("hairceres suite", body.str());
}

void WriteSuiteOutputs(const SuiteOptions& o, const SuiteState& s) {
  json j;
  j["command"] = s.command;
  j["seed"] = o.estimate.seed;
  j["solver"] = std::string(SolverName(o.estimate.solver));
  j["target_spp"] = o.estimate.experiment.target_spp;
  j["fisher_spp"] = o.fisher.spp;
  j["finished"] = s.finished;
  j["interrupted"] = s.interrupted;
  j["runs"] = json::array();
  for (const SuiteRun& r : s.runs) j["runs"].push_back(RunJson(r));
  j["summary"] = Summary(j["runs"]);
  const fs::path out(o.out_dir);
  WriteFileAtomically((out / "suite.json").string(), j.dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), SuitePage(j, s));
}

// One estimate of one truth from one start; false when interrupted.
bool RunOne(const SuiteOptions& o, const std::string& scene, const SuiteTruth& truth, const std::string& start,
            std::optional<FisherBounds>* bounds, SuiteState* s) {
  const fs::path dir = fs::path(o.out_dir) / fs::path(scene.empty() ? "default" : scene).stem() / truth.name / start;
  CreateOutputFolder(dir.string());
  WriteFileAtomically((dir / "truth.json").string(), FurParamsToJson(truth.params).dump(2) + "\n");
  WriteFileAtomically((dir / "start.json").string(), FurParamsToJson(SuiteStart(start)).dump(2) + "\n");
  EstimateOptions eo = o.estimate;
  eo.experiment.scene_path = scene;
  eo.experiment.truth_path = (dir / "truth.json").string();
  eo.experiment.init_path = (dir / "start.json").string();
  eo.out_dir = dir.string();
  const Experiment e = SetUpExperiment(eo.experiment, [&](const Experiment& set_up) {
    const MemoryModel m = ModelOf(set_up, eo.experiment);
    MemoryEstimate estimate = ExperimentMemory(m, eo.experiment);
    AddEstimateMemory(m, eo, &estimate);
    if (!*bounds) estimate.phases.push_back(FisherMemory(m, o.fisher, "--fisher-spp"));
    CheckMemory(estimate, AvailableMemory(eo.experiment.memory_limit));
  });
  if (!*bounds) {
    FisherOptions fo = o.fisher;
    fo.target_spp = eo.experiment.target_spp;
    *bounds = ComputeFisher(e, truth.params, e.StartExposures(), fo).bounds;
  }
  std::fprintf(stderr, "suite: %s, truth %s, start %s\n", e.setup.scene.path.c_str(), truth.name.c_str(), start.c_str());
  RunRecord record = Estimate(e, eo);
  if (record.interrupted) return false;
  s->runs.push_back({e.setup.scene.path, start, dir.string(), truth, **bounds, std::move(record)});
  return true;
}

}  // namespace

std::vector<SuiteTruth> DrawSuiteTruths(int count, Rng& rng) {
  std::vector<SuiteTruth> truths = {{"seed", "seed", SeedTruth()}};
  for (int k = 0; k < count; ++k) {
    const bool light = k >= count / 2;
    SuiteTruth t;
    t.kind = light ? "light" : "uniform";
    t.name = t.kind + std::to_string(light ? k - count / 2 + 1 : k + 1);
    for (int i = 0; i < kNumFurParams; ++i) {
      const ParamBounds& b = kFurParamBounds[i];
      const bool absorption = i == kSigmaCA || i == kSigmaMA;
      t.params[i] = light && absorption ? rng.Uniform(0.0, 1.0) : rng.Uniform(b.lower, b.upper);
    }
    truths.push_back(t);
  }
  return truths;
}

FurParams<double> SuiteStart(const std::string& name) {
  return name == "seed" ? SeedInitial() : BoundsCentre();
}

std::optional<bool> SuitePass(Verdict verdict, bool resolved, double error_percent, bool reported_undetermined) {
  if (!resolved) return std::nullopt;
  if (verdict == Verdict::kDetermined) return error_percent <= kSuiteTolerancePercent;
  if (verdict == Verdict::kUndetermined) return reported_undetermined;
  return std::nullopt;
}

int RunSuite(const SuiteOptions& o) {
  CreateOutputFolder(o.out_dir);
  CheckOutputPath((fs::path(o.out_dir) / "suite.json").string());
  const InterruptHandler interrupt_handler;
  SuiteState s;
  s.command = ShellCommand(o.command_words);
  const std::vector<std::string> scenes = o.scenes.empty() ? std::vector<std::string>{""} : o.scenes;
  for (const std::string& scene : scenes) {
    Rng rng(HashSeed(o.estimate.seed, {0x5e1}));  // the same truths on every scene
    for (const SuiteTruth& truth : DrawSuiteTruths(o.truths, rng)) {
      std::optional<FisherBounds> bounds;
      for (const std::string& start : o.starts) {
        bool finished = false;
        try {
          finished = !Interrupted() && RunOne(o, scene, truth, start, &bounds, &s);
        } catch (const Interruption&) {
          // in the Fisher bound or the set-up: the finished estimates are kept
        }
        if (!finished) s.interrupted = true;
        if (s.interrupted) break;
        WriteSuiteOutputs(o, s);
      }
      if (s.interrupted) break;
    }
    if (s.interrupted) break;
  }
  s.finished = !s.interrupted;
  WriteSuiteOutputs(o, s);
  std::fprintf(stderr, "suite: %zu estimates%s; wrote %s\n", s.runs.size(), s.interrupted ? " (interrupted)" : "",
               (fs::path(o.out_dir) / "report.html").string().c_str());
  return s.interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
