#include "report/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "render/colour_map.h"
#include "report/html.h"
#include "report/svg_plot.h"
#include "report/trajectory.h"
#include "solve/estimate.h"
#include "solve/interrupt.h"
#include "solve/output_files.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// LM first: it is short, and kept if Adam is interrupted.
constexpr Solver kSolvers[] = {Solver::kLm, Solver::kAdam};
const std::map<std::string, std::string> kColours = {{"lm", "#1f77b4"}, {"adam", "#d62728"}};
const std::map<std::string, std::string> kTitles = {{"lm", "LM"}, {"adam", "Adam"}};

struct SolverRun {
  std::string name;  // "lm", "adam"
  RunRecord run;
  Trajectory trajectory;  // thinned and probed (empty loss when not probed)
  std::string command;
};

struct Comparison {
  std::vector<SolverRun> runs;
  std::string command;
  bool interrupted = false, probed = false;
  std::optional<FurParams<double>> truth;
  std::vector<double> levels;  // probe-loss levels of the time-to-loss table
  std::optional<double> adam_final_loss, adam_time, lm_time, speedup;

  const SolverRun* Find(const std::string& name) const {
    for (const SolverRun& r : runs) {
      if (r.name == name) return &r;
    }
    return nullptr;
  }
};

json OptionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string Cell(const std::optional<double>& v) { return v ? ShortNumber(*v) : "-"; }

// Times for a log axis: the initial values (0 s) drawn at the left edge.
std::vector<double> PlotTimes(const std::vector<double>& seconds, double left_edge) {
  std::vector<double> t = seconds;
  for (double& s : t) s = std::max(s, left_edge);
  return t;
}

EstimateOptions RunOptions(const CompareOptions& o, Solver solver, bool first) {
  EstimateOptions eo = o.estimate;
  if (!o.eval_spp_given) eo.evaluation.eval_spp = o.default_eval_spp;
  eo.solver = solver;
  eo.out_dir = (fs::path(o.out_dir) / std::string(SolverName(solver))).string();
  eo.time_budget = o.time_budget;
  eo.evaluation.render_initial = first;  // the same render for both: once
  return eo;
}

std::string RunCommand(const CompareOptions& o, const EstimateOptions& eo) {
  std::vector<std::string> words = {"hairceres", "--solver", std::string(SolverName(eo.solver))};
  words.insert(words.end(), o.run_arguments.begin(), o.run_arguments.end());
  if (!o.eval_spp_given) {
    words.push_back("--eval-spp");
    words.push_back(std::to_string(eo.evaluation.eval_spp));
  }
  for (const std::string& w : {std::string("--out"), eo.out_dir, std::string("--time-budget"), ShortNumber(o.time_budget)}) {
    words.push_back(w);
  }
  return ShellCommand(words);
}

// Runs (or with --report-only loads) each solver; a Ctrl-C ends the
// comparison with what finished.
void RunSolvers(const CompareOptions& o, const Experiment& e, Comparison* c) {
  for (Solver solver : kSolvers) {
    if (Interrupted()) {
      c->interrupted = true;
      return;
    }
    const EstimateOptions eo = RunOptions(o, solver, c->runs.empty());
    SolverRun r{std::string(SolverName(solver)), {}, {}, RunCommand(o, eo)};
    if (!o.report_only) {
      std::fprintf(stderr, "compare: %s\n", r.command.c_str());
      CreateOutputFolder(eo.out_dir);
      r.run = Estimate(e, eo);
      if (r.run.interrupted) c->interrupted = true;
    } else {
      r.run = ReadRunRecord(eo.out_dir);
    }
    c->runs.push_back(std::move(r));
    if (c->interrupted) return;
  }
}

// The common loss at the thinned trajectories, off the clock.
void ProbeTrajectories(const CompareOptions& o, const Experiment& e, Comparison* c) {
  std::vector<FurParams<double>> points;
  for (SolverRun& r : c->runs) {
    r.trajectory = Thinned(TrajectoryOf(r.run), o.probe_points);
    points.insert(points.end(), r.trajectory.params.begin(), r.trajectory.params.end());
  }
  std::fprintf(stderr, "compare: probing %zu estimates (%d pixels, 2 x %d paths each)\n", points.size(),
               o.probe.pixels, o.probe.spp);
  try {
    const std::vector<double> losses = ProbeLosses(e, points, o.probe);
    size_t next = 0;
    for (SolverRun& r : c->runs) {
      r.trajectory.loss.assign(losses.begin() + next, losses.begin() + next + r.trajectory.params.size());
      next += r.trajectory.params.size();
    }
    c->probed = true;
  } catch (const Interruption&) {
    c->interrupted = true;
  }
}

// LM's speed-up at Adam's final loss, and the loss levels: 1-2-5 fractions
// of the initial loss, down to the lowest reached (the probe's noise makes
// finer levels meaningless).
void Summarise(Comparison* c) {
  const SolverRun* adam = c->Find("adam");
  const SolverRun* lm = c->Find("lm");
  if (!c->probed) return;
  if (adam && lm) {
    c->adam_final_loss = adam->trajectory.loss.back();
    c->adam_time = TimeToLoss(adam->trajectory, *c->adam_final_loss);
    c->lm_time = TimeToLoss(lm->trajectory, *c->adam_final_loss);
    if (c->adam_time && c->lm_time && *c->lm_time > 0.0) c->speedup = *c->adam_time / *c->lm_time;
  }
  const double init_loss = c->runs.front().trajectory.loss.front();
  double lowest = std::numeric_limits<double>::infinity();
  for (const SolverRun& r : c->runs) {
    for (double l : r.trajectory.loss) lowest = std::min(lowest, l);
  }
  for (int e = 0; e < 2 && init_loss > 0.0; ++e) {
    for (double m : {0.5, 0.2, 0.1}) {
      const double level = init_loss * m * std::pow(10.0, -e);
      if (level >= lowest) c->levels.push_back(level);
    }
  }
}

json SolverJson(const Comparison& c, const SolverRun& r) {
  const RunRecord& res = r.run;
  json s;
  s["result"] = r.name + "/result.json";
  s["history"] = r.name + "/history.csv";
  s["command"] = r.command;
  const json record = RunRecordToJson(res);
  s["params"] = record["params"];
  s["uncertainty"] = record["uncertainty"];
  s["errors"] = json(nullptr);
  s["relative_errors"] = json(nullptr);
  if (c.truth) {
    s["errors"] = json::object();
    s["relative_errors"] = json::object();
    for (int i = 0; i < kNumFurParams; ++i) {
      const std::string name(kFurParamNames[i]);
      const double d = res.params[i] - (*c.truth)[i];
      s["errors"][name] = d;
      s["relative_errors"][name] = std::abs(d) / kFurParamBounds[i].range();
    }
  }
  s["param_rms_error"] = OptionalJson(res.ParamRmsError());
  s["image_rel_mse"] = OptionalJson(res.image_rel_mse);
  s["init_image_rel_mse"] = OptionalJson(c.runs.front().run.init_image_rel_mse);
  s["wall_seconds"] = res.wall_seconds;
  s["iterations"] = res.iterations;
  s["interrupted"] = res.interrupted;
  s["final_loss"] = c.probed ? json(r.trajectory.loss.back()) : json(nullptr);
  s["initial_loss"] = c.probed ? json(r.trajectory.loss.front()) : json(nullptr);
  s["time_to_loss"] = json::array();
  for (double level : c.levels) {
    s["time_to_loss"].push_back({{"loss", level}, {"seconds", OptionalJson(TimeToLoss(r.trajectory, level))}});
  }
  s["trajectory"] = {{"seconds", r.trajectory.seconds}, {"loss", r.trajectory.loss}};
  return s;
}

json CompareJson(const CompareOptions& o, const Comparison& c) {
  json j;
  j["scene"] = c.runs.empty() ? json(nullptr) : json(c.runs.front().run.scene());
  j["seed"] = o.estimate.seed;
  j["time_budget"] = o.time_budget;
  j["interrupted"] = c.interrupted;
  j["probe"] = {{"pixels", o.probe.pixels},
                {"spp", o.probe.spp},
                {"seed", o.probe.seed},
                {"measured", c.probed},
                {"loss", "pool/all pixels * mean_j (t_j - I1_j)(t_j - I2_j) / (t_j^2 + 0.01) over a fixed uniform "
                         "pixel sample with two path sets traced at each estimate with the same seeds: "
                         "image_rel_mse without render noise"}};
  j["loss_levels"] = c.levels;
  j["solvers"] = json::object();
  for (const SolverRun& r : c.runs) j["solvers"][r.name] = SolverJson(c, r);
  j["adam_final_loss"] = OptionalJson(c.adam_final_loss);
  j["adam_time_to_final_loss"] = OptionalJson(c.adam_time);
  j["lm_time_to_adam_final_loss"] = OptionalJson(c.lm_time);
  j["lm_speedup_at_adam_final_loss"] = OptionalJson(c.speedup);
  j["commands"] = {{"compare", c.command}};
  for (const SolverRun& r : c.runs) j["commands"][r.name] = r.command;
  return j;
}

std::string IntroSection(const CompareOptions& o, const Comparison& c) {
  std::ostringstream body;
  body << "<h1>Adam against LM</h1>\n<p>Scene <code>" << XmlEscape(c.runs.empty() ? "-" : c.runs.front().run.scene())
       << "</code>, seed " << o.estimate.seed << ", Adam for " << ShortNumber(o.time_budget)
       << " s, LM to its stopping rule." << (c.interrupted ? " <strong>Interrupted</strong>: what finished is shown." : "")
       << "</p>\n";
  if (c.speedup) {
    body << "<p><strong>lm_speedup_at_adam_final_loss = " << ShortNumber(*c.speedup) << "</strong>: Adam first "
         << "reaches its final loss (" << ShortNumber(*c.adam_final_loss) << ") after " << ShortNumber(*c.adam_time)
         << " s, LM after " << ShortNumber(*c.lm_time) << " s.</p>\n";
  } else if (c.adam_final_loss) {
    body << "<p>LM does not reach Adam's final loss (" << ShortNumber(*c.adam_final_loss) << ").</p>\n";
  }
  body << "<p>The loss in these plots is one <em>probe</em> for both solvers, measured after the runs: "
       << o.probe.pixels << " pixels drawn once, uniformly from those the groom covers, each with two "
       << "independent sets of " << o.probe.spp << " paths traced at every estimate with the same seeds; "
       << "the mean of (t - I1)(t - I2) / (t^2 + 0.01) times the covered fraction of the image estimates "
       << "image_rel_mse without the noise of the render itself (its own noise: about 0.0015 on the default "
       << "experiment with 2048 pixels and 256 paths). The solvers' own losses (last "
       << "plot) use other pixels and samples and are not comparable.</p>\n";
  return body.str();
}

// Half the first logged time: where the initial values sit on a log axis.
double LeftEdge(const Comparison& c) {
  double first = std::numeric_limits<double>::infinity();
  for (const SolverRun& r : c.runs) {
    for (const HistoryRow& row : r.run.history) {
      if (row.seconds > 0.0) first = std::min(first, row.seconds);
    }
  }
  return std::isfinite(first) ? first / 2.0 : 0.1;
}

PlotSeries Series(const SolverRun& r) {
  PlotSeries s;
  s.name = kTitles.at(r.name);
  s.colour = kColours.at(r.name);
  return s;
}

// A loss against wall time, log-log.
PlotOptions LossPlotOptions(const std::string& title, const std::string& y_label, int width) {
  PlotOptions po;
  po.title = title;
  po.x_label = "wall seconds";
  po.y_label = y_label;
  po.log_x = po.log_y = true;
  po.width = width;
  po.height = 340;
  return po;
}

// The probe loss of both solvers against time (also written as probe_loss.svg).
std::string ProbeLossPlot(const Comparison& c, double left_edge) {
  SvgPlot plot(LossPlotOptions("probe loss (common to both)", "probe loss", 560));
  for (const SolverRun& r : c.runs) {
    if (!c.probed) break;
    PlotSeries s = Series(r);
    s.markers = r.trajectory.loss.size() < 80;
    s.x = PlotTimes(r.trajectory.seconds, left_edge);
    s.y = r.trajectory.loss;
    plot.Add(std::move(s));
  }
  if (c.adam_final_loss) {
    PlotSeries level;
    level.name = "Adam's final loss";
    level.colour = "#888888";
    level.dashed = true;
    level.x = {left_edge, c.Find("adam")->trajectory.seconds.back()};
    level.y = {*c.adam_final_loss, *c.adam_final_loss};
    plot.Add(std::move(level));
  }
  return plot.Render();
}

std::string OwnLossPlot(const Comparison& c, double left_edge) {
  SvgPlot plot(LossPlotOptions("each solver's own loss (not comparable)", "loss as logged", 460));
  for (const SolverRun& r : c.runs) {
    PlotSeries s = Series(r);
    for (const HistoryRow& row : r.run.history) {
      s.x.push_back(std::max(row.seconds, left_edge));
      s.y.push_back(row.loss);
    }
    plot.Add(std::move(s));
  }
  return plot.Render();
}

std::string TimeToLossTable(const Comparison& c) {
  if (c.levels.empty()) return "";
  const SolverRun* adam = c.Find("adam");
  const SolverRun* lm = c.Find("lm");
  std::vector<std::vector<std::string>> rows = {{"probe loss", "Adam (s)", "LM (s)", "Adam / LM"}};
  auto add_row = [&](const std::string& label, double level) {
    const auto a = adam ? TimeToLoss(adam->trajectory, level) : std::nullopt;
    const auto l = lm ? TimeToLoss(lm->trajectory, level) : std::nullopt;
    rows.push_back({label, a ? ShortNumber(*a) : "not reached", l ? ShortNumber(*l) : "not reached",
                    a && l && *l > 0.0 ? ShortNumber(*a / *l) : "-"});
  };
  for (double level : c.levels) add_row(ShortNumber(level), level);
  if (c.adam_final_loss) add_row(ShortNumber(*c.adam_final_loss) + " (Adam's final)", *c.adam_final_loss);
  return "<h3>Time to reach a loss</h3>\n" + HtmlTable(rows);
}

std::string ParameterTable(const Comparison& c) {
  std::vector<std::string> header = {"parameter", "unit", "bounds", "truth", "initial"};
  for (const SolverRun& r : c.runs) {
    for (const char* col : {" estimate", " |error| / range", " std. dev."}) header.push_back(kTitles.at(r.name) + col);
  }
  std::vector<std::vector<std::string>> rows = {header};
  for (int i = 0; i < kNumFurParams; ++i) {
    const ParamBounds& b = kFurParamBounds[i];
    std::vector<std::string> row = {std::string(kFurParamNames[i]), std::string(kFurParamUnits[i]),
                                    ShortNumber(b.lower) + " .. " + ShortNumber(b.upper),
                                    c.truth ? ShortNumber((*c.truth)[i]) : "-",
                                    c.runs.empty() ? "-" : ShortNumber(c.runs.front().run.init[i])};
    for (const SolverRun& r : c.runs) {
      row.push_back(ShortNumber(r.run.params[i]));
      row.push_back(c.truth ? ShortNumber(std::abs(r.run.params[i] - (*c.truth)[i]) / b.range()) : "-");
      row.push_back(Cell(r.run.uncertainty[i]));
    }
    rows.push_back(row);
  }
  return HtmlTable(rows);
}

std::string SummaryTable(const Comparison& c) {
  std::vector<std::vector<std::string>> rows = {{"", "image_rel_mse", "initial image_rel_mse",
                                                 "parameter RMS error / range", "wall seconds", "iterations",
                                                 "final probe loss", "interrupted"}};
  for (const SolverRun& r : c.runs) {
    rows.push_back({kTitles.at(r.name), Cell(r.run.image_rel_mse), Cell(c.runs.front().run.init_image_rel_mse),
                    Cell(r.run.ParamRmsError()), ShortNumber(r.run.wall_seconds), std::to_string(r.run.iterations),
                    c.probed ? ShortNumber(r.trajectory.loss.back()) : "-", r.run.interrupted ? "yes" : "no"});
  }
  return HtmlTable(rows);
}

// A plot per free parameter of its value (errors: |error| / range) against time.
std::string ParameterPlots(const Comparison& c, double left_edge, bool errors) {
  const std::vector<std::string> skip = c.runs.front().run.NotEstimated();
  std::string html = "<div class=\"plots\">\n";
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    const std::string unit(kFurParamUnits[i]);
    PlotOptions o;
    o.title = name;
    o.x_label = "wall seconds";
    o.y_label = errors ? "|error| / range" : name + (unit.empty() ? "" : " (" + unit + ")");
    o.log_x = true;
    o.log_y = errors;
    o.width = 300;
    o.height = 210;
    SvgPlot plot(o);
    double t_max = left_edge;
    for (const SolverRun& r : c.runs) {
      const Trajectory full = Thinned(TrajectoryOf(r.run), 400);  // a few hundred points suffice
      PlotSeries s = Series(r);
      s.x = PlotTimes(full.seconds, left_edge);
      for (const FurParams<double>& p : full.params) {
        s.y.push_back(errors ? std::abs(p[i] - (*c.truth)[i]) / kFurParamBounds[i].range() : p[i]);
      }
      t_max = std::max(t_max, full.seconds.back());
      plot.Add(std::move(s));
    }
    if (!errors && c.truth) {
      PlotSeries t;
      t.name = "truth";
      t.colour = "#2ca02c";
      t.dashed = true;
      t.x = {left_edge, t_max};
      t.y = {(*c.truth)[i], (*c.truth)[i]};
      plot.Add(std::move(t));
    }
    html += plot.Render();
  }
  return html + "</div>\n";
}

// The estimates' relative error maps on one shared scale (single-view scenes;
// a multi-view estimate's images are in its run folder).
std::string ErrorMaps(const fs::path& out, const Comparison& c, const fs::path& reference) {
  const fs::path target_exr = reference / "target.exr";
  if (!fs::exists(target_exr)) return "";
  const Image target = ReadLuminanceImage(target_exr.string(), 0, 0);
  std::vector<std::pair<std::string, std::vector<double>>> maps;
  auto add = [&](const std::string& name, const fs::path& exr) {
    if (!fs::exists(exr)) return;
    maps.push_back({name, RelativeErrorMap(ReadLuminanceImage(exr.string(), target.width, target.height), target)});
  };
  add("initial", reference / "initial.exr");
  for (const SolverRun& r : c.runs) add(r.name, out / r.name / "estimate.exr");
  if (maps.empty()) return "";
  std::vector<std::vector<double>> values;
  for (const auto& m : maps) values.push_back(m.second);
  const double max = ErrorMapScale(values);
  std::string html = "<div>\n";
  for (const auto& [name, map] : maps) {
    const std::string file = "error_" + name + ".png";
    WriteColourMapPng((out / file).string(), map, target.width, target.height, max);
    html += ImageFigure(file, "relative error, " + (name == "initial" ? name : kTitles.at(name)));
  }
  return html + "</div>\n" +
         ColourBarSvg(max, "|I - I_target| / sqrt(I_target^2 + 0.01), per pixel (its square is "
                           "image_rel_mse's term); same scale for all maps");
}

std::string ImageSection(const fs::path& out, const Comparison& c) {
  std::string html = "<h2>Images</h2>\n<div>\n";
  const std::string first = c.runs.empty() ? "lm" : c.runs.front().name;
  const fs::path reference = out / first;
  if (!fs::exists(reference / "target.png")) {
    return html + "<p>No images: the runs were interrupted before writing them, or the scene has several "
                  "views (their images are in the run folders).</p></div>\n";
  }
  html += ImageFigure(first + "/target.png", "target");
  if (fs::exists(reference / "initial.png")) html += ImageFigure(first + "/initial.png", "initial values");
  for (const SolverRun& r : c.runs) {
    if (fs::exists(out / r.name / "estimate.png")) {
      html += ImageFigure(r.name + "/estimate.png", kTitles.at(r.name) + " estimate");
    }
  }
  return html + "</div>\n" + ErrorMaps(out, c, reference);
}

std::string ReproduceAndSettings(const Comparison& c) {
  std::string html = "<h2>Reproduce</h2>\n";
  std::string lines = c.command + "\n\n# the two runs it made:\n";
  for (const SolverRun& r : c.runs) lines += r.command + "\n";
  html += HtmlPre(lines) + "<h2>Settings</h2>\n";
  if (!c.runs.empty()) {
    // What the estimator decided to simulate (the same for both runs), with
    // each effect's share of the estimate's image energy.
    const RunRecord& first = c.runs.front().run;
    html += "<p>Effects simulated (" + c.runs.front().name +
            "/result.json <code>effects</code>; not estimated since no simulated effect shows them: " +
            XmlEscape(json(first.frozen_by_effects).dump()) + "):</p>\n" + HtmlPre(first.effects.dump(2));
    for (const SolverRun& r : c.runs) {
      html += "<p>" + kTitles.at(r.name) + " (" + r.name + "/result.json <code>settings</code>):</p>\n" +
              HtmlPre(RunRecordToJson(r.run)["settings"].dump(2));
    }
  }
  html += "<p>Numbers: <a href=\"compare.json\">compare.json</a>";
  for (const SolverRun& r : c.runs) {
    html += ", <a href=\"" + r.name + "/result.json\">" + r.name + "/result.json</a>, <a href=\"" + r.name +
            "/history.csv\">" + r.name + "/history.csv</a>";
  }
  return html + ".</p>\n";
}

std::string ComparePage(const CompareOptions& o, const Comparison& c, const std::string& probe_plot) {
  const double left_edge = LeftEdge(c);
  std::ostringstream body;
  body << IntroSection(o, c) << "<h2>Loss against time</h2>\n<div class=\"plots\">\n"
       << probe_plot << OwnLossPlot(c, left_edge) << "</div>\n"
       << TimeToLossTable(c) << "<h2>Parameters</h2>\n"
       << ParameterTable(c) << SummaryTable(c);
  if (!c.runs.empty()) {
    body << "<h3>Trajectories of the free parameters (truth dashed)</h3>\n" << ParameterPlots(c, left_edge, false);
    if (c.truth) body << "<h3>Errors against time</h3>\n" << ParameterPlots(c, left_edge, true);
  }
  body << ImageSection(o.out_dir, c) << ReproduceAndSettings(c);
  return HtmlPage("hairceres compare", body.str());
}

}  // namespace

int RunCompare(const CompareOptions& o) {
  const fs::path out(o.out_dir);
  const bool out_existed = CreateOutputFolder(o.out_dir);
  CheckOutputPath((out / "compare.json").string());
  const InterruptHandler interrupt_handler;
  Comparison c;
  c.command = ShellCommand(o.command_words);
  const Experiment e = SetUpExperimentIn(o.estimate.experiment, o.out_dir, out_existed);
  PrintExperiment(e);
  c.truth = e.truth;
  RunSolvers(o, e, &c);
  if (!c.interrupted && !c.runs.empty()) ProbeTrajectories(o, e, &c);
  Summarise(&c);
  const std::string probe_plot = ProbeLossPlot(c, LeftEdge(c));
  WriteFileAtomically((out / "probe_loss.svg").string(), probe_plot);
  WriteFileAtomically((out / "compare.json").string(), CompareJson(o, c).dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), ComparePage(o, c, probe_plot));
  std::fprintf(stderr, "compare: lm_speedup_at_adam_final_loss %s%s; wrote %s\n",
               c.speedup ? ShortNumber(*c.speedup).c_str() : "null", c.interrupted ? " (interrupted)" : "",
               (out / "report.html").string().c_str());
  return c.interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
