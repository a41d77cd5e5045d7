#include "report/sweep.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "report/html.h"
#include "report/pareto.h"
#include "report/svg_plot.h"
#include "solve/estimate.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
#include "solve/output_files.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The paper's Adam: 16 pixels per step, 8192 radiance and 128 derivative samples.
constexpr std::array<int, 3> kPaperAdam = {16, 8192, 128};

struct SweepPoint {
  std::string id;
  Solver solver = Solver::kLm;
  int pixels = 0, spp = 0, deriv_spp = 0;  // LM: pixels/spp/deriv_spp; Adam: batch/spp/deriv_spp
  bool paper = false;
  std::string command;
  bool done = false, interrupted = false;
  std::optional<RunRecord> record;
  double probe_loss = NAN, param_error = NAN;

  double wall() const { return done ? record->wall_seconds : NAN; }
  std::string solver_name() const { return std::string(SolverName(solver)); }
};

std::vector<int> OrDefault(const std::vector<int>& given, std::vector<int> fallback) {
  return given.empty() ? fallback : given;
}

SweepPoint Point(Solver solver, int pixels, int spp, int deriv_spp) {
  SweepPoint pt;
  pt.solver = solver;
  pt.pixels = pixels, pt.spp = spp, pt.deriv_spp = deriv_spp;
  pt.paper = solver == Solver::kAdam && std::array<int, 3>{pixels, spp, deriv_spp} == kPaperAdam;
  pt.id = std::string(solver == Solver::kLm ? "lm_p" : "adam_b") + std::to_string(pixels) + "_s" +
          std::to_string(spp) + "_d" + std::to_string(deriv_spp);
  return pt;
}

std::vector<SweepPoint> Grid(const SweepOptions& o) {
  const auto want = [&](Solver s) { return std::find(o.solvers.begin(), o.solvers.end(), s) != o.solvers.end(); };
  std::vector<SweepPoint> grid;
  if (want(Solver::kLm)) {
    for (int p : OrDefault(o.lm_pixels, {32, 128}))
      for (int s : OrDefault(o.lm_spp, o.quick ? std::vector<int>{64} : std::vector<int>{128, 1024}))
        for (int d : OrDefault(o.lm_deriv_spp, o.quick ? std::vector<int>{128} : std::vector<int>{64, 256}))
          grid.push_back(Point(Solver::kLm, p, s, d));
  }
  if (want(Solver::kAdam)) {
    std::vector<std::array<int, 3>> adam;
    for (int b : OrDefault(o.adam_batch, {16}))
      for (int s : OrDefault(o.adam_spp, o.quick ? std::vector<int>{1024} : std::vector<int>{256, 1024}))
        for (int d : OrDefault(o.adam_deriv_spp, {32})) adam.push_back({b, s, d});
    if (std::find(adam.begin(), adam.end(), kPaperAdam) == adam.end()) adam.push_back(kPaperAdam);
    for (const auto& [b, s, d] : adam) grid.push_back(Point(Solver::kAdam, b, s, d));
  }
  return grid;
}

// The settings of a point on top of the common ones.
EstimateOptions PointOptions(const SweepOptions& o, const SweepPoint& pt, double budget, bool first) {
  EstimateOptions eo = o.estimate;
  if (!o.eval_spp_given) eo.evaluation.eval_spp = o.default_eval_spp;
  eo.evaluation.uncertainty = false;   // not shown, and as costly as a short run
  eo.evaluation.render_initial = first;  // the same for every run
  eo.solver = pt.solver;
  eo.out_dir = (fs::path(o.out_dir) / "runs" / pt.id).string();
  eo.time_budget = budget;
  if (pt.solver == Solver::kLm) {
    eo.lm.pixels = pt.pixels, eo.lm.spp = pt.spp, eo.lm.deriv_spp = pt.deriv_spp;
  } else {
    eo.adam.batch = pt.pixels, eo.adam.spp = pt.spp, eo.adam.deriv_spp = pt.deriv_spp;
  }
  return eo;
}

std::string PointCommand(const SweepOptions& o, const SweepPoint& pt, const EstimateOptions& eo, double budget) {
  const bool lm = pt.solver == Solver::kLm;
  std::vector<std::string> w = {"hairceres", "--solver", pt.solver_name()};
  w.insert(w.end(), o.run_arguments.begin(), o.run_arguments.end());
  for (const std::string& a :
       {std::string(lm ? "--lm-pixels" : "--adam-batch"), std::to_string(pt.pixels),
        std::string(lm ? "--lm-spp" : "--adam-spp"), std::to_string(pt.spp),
        std::string(lm ? "--lm-deriv-spp" : "--adam-deriv-spp"), std::to_string(pt.deriv_spp)}) {
    w.push_back(a);
  }
  if (!o.eval_spp_given) {
    w.push_back("--eval-spp");
    w.push_back(std::to_string(eo.evaluation.eval_spp));
  }
  for (const std::string& a : {std::string("--time-budget"), ShortNumber(budget), std::string("--out"), eo.out_dir}) {
    w.push_back(a);
  }
  return ShellCommand(w);
}

std::string Describe(const SweepPoint& pt) {
  std::ostringstream s;
  s << (pt.solver == Solver::kLm ? "LM " : "Adam ") << pt.pixels << " px, " << pt.spp << "/" << pt.deriv_spp
    << " spp" << (pt.paper ? " (paper)" : "");
  return s.str();
}

std::vector<size_t> FrontOf(const std::vector<SweepPoint>& points, double SweepPoint::*error) {
  std::vector<double> cost, err;
  for (const SweepPoint& pt : points) {
    cost.push_back(pt.wall());
    err.push_back(pt.done ? pt.*error : NAN);
  }
  return ParetoFront(cost, err);
}

// A staircase: each front point holds until the next, cheaper-to-better one.
PlotSeries FrontLine(const std::vector<SweepPoint>& points, const std::vector<size_t>& front,
                     double SweepPoint::*error) {
  PlotSeries line;
  line.name = "Pareto front";
  line.colour = "#555555";
  line.dashed = true;
  for (size_t k = 0; k < front.size(); ++k) {
    const SweepPoint& pt = points[front[k]];
    if (k > 0) {
      line.x.push_back(pt.wall());
      line.y.push_back(points[front[k - 1]].*error);
    }
    line.x.push_back(pt.wall());
    line.y.push_back(pt.*error);
  }
  return line;
}

std::string FrontPlot(const std::vector<SweepPoint>& points, double SweepPoint::*error, const std::string& title,
                      const std::string& y_label) {
  PlotOptions po;
  po.title = title;
  po.x_label = "wall seconds";
  po.y_label = y_label;
  po.log_x = po.log_y = true;
  po.width = 560;
  po.height = 360;
  SvgPlot plot(po);
  plot.Add(FrontLine(points, FrontOf(points, error), error));
  for (Solver solver : {Solver::kLm, Solver::kAdam}) {
    for (bool paper : {false, true}) {
      PlotSeries s;
      s.name = paper ? "Adam, paper's settings" : (solver == Solver::kLm ? "LM" : "Adam");
      s.colour = paper ? "#ff7f0e" : (solver == Solver::kLm ? "#1f77b4" : "#d62728");
      s.line = false;
      s.markers = true;
      s.marker_radius = paper ? 6.0 : 4.0;
      for (const SweepPoint& pt : points) {
        if (!pt.done || pt.solver != solver || pt.paper != paper) continue;
        s.x.push_back(pt.wall());
        s.y.push_back(pt.*error);
        s.tooltips.push_back(Describe(pt) + ": " + ShortNumber(pt.*error) + " in " + ShortNumber(pt.wall()) + " s");
      }
      if (!s.x.empty()) plot.Add(std::move(s));
    }
  }
  return plot.Render();
}

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json PointJson(const SweepPoint& pt, bool front_image, bool front_params) {
  json j = {{"id", pt.id},
            {"solver", pt.solver_name()},
            {"paper", pt.paper},
            {"command", pt.command},
            {"done", pt.done},
            {"interrupted", pt.interrupted},
            {"result", "runs/" + pt.id + "/result.json"}};
  if (pt.solver == Solver::kLm) {
    j["settings"] = {{"lm_pixels", pt.pixels}, {"lm_spp", pt.spp}, {"lm_deriv_spp", pt.deriv_spp}};
  } else {
    j["settings"] = {{"adam_batch", pt.pixels}, {"adam_spp", pt.spp}, {"adam_deriv_spp", pt.deriv_spp}};
  }
  j["wall_seconds"] = pt.done ? json(pt.record->wall_seconds) : json(nullptr);
  j["iterations"] = pt.done ? json(pt.record->iterations) : json(nullptr);
  j["image_rel_mse"] = pt.done && pt.record->image_rel_mse ? json(*pt.record->image_rel_mse) : json(nullptr);
  j["probe_loss"] = Number(pt.probe_loss);
  j["param_rms_error"] = Number(pt.param_error);
  j["pareto_image"] = front_image;
  j["pareto_params"] = front_params;
  return j;
}

struct SweepState {
  std::vector<SweepPoint> points;
  std::string command;
  double budget = 0.0;
  bool interrupted = false, finished = false;

  const SweepPoint* FirstDone() const {
    for (const SweepPoint& pt : points) {
      if (pt.done) return &pt;
    }
    return nullptr;
  }
};

bool On(const std::vector<size_t>& front, size_t i) { return std::find(front.begin(), front.end(), i) != front.end(); }

json SweepJson(const SweepOptions& o, const SweepState& s) {
  const std::vector<size_t> front_image = FrontOf(s.points, &SweepPoint::probe_loss);
  const std::vector<size_t> front_params = FrontOf(s.points, &SweepPoint::param_error);
  const SweepPoint* any_done = s.FirstDone();
  json j;
  j["scene"] = any_done ? json(any_done->record->scene()) : json(nullptr);
  j["seed"] = o.estimate.seed;
  j["quick"] = o.quick;
  j["run_budget"] = s.budget;
  j["eval_spp"] = any_done ? any_done->record->settings["eval_spp"] : json(nullptr);
  j["probe"] = {{"pixels", o.probe.pixels}, {"spp", o.probe.spp}, {"seed", o.probe.seed}};
  j["interrupted"] = s.interrupted;
  j["finished"] = s.finished;
  j["command"] = s.command;
  j["runs"] = json::array();
  for (size_t i = 0; i < s.points.size(); ++i) {
    j["runs"].push_back(PointJson(s.points[i], On(front_image, i), On(front_params, i)));
  }
  auto ids = [&](const std::vector<size_t>& front) {
    json a = json::array();
    for (size_t i : front) a.push_back(s.points[i].id);
    return a;
  };
  j["pareto_image"] = ids(front_image);
  j["pareto_params"] = ids(front_params);
  // The corners: the fastest and the most accurate point of each front.
  auto corners = [&](const std::vector<size_t>& front) {
    return front.empty() ? json(nullptr)
                         : json({{"fastest", s.points[front.front()].id}, {"most_accurate", s.points[front.back()].id}});
  };
  j["front_corners"] = {{"image", corners(front_image)}, {"params", corners(front_params)}};
  return j;
}

std::string RunsTable(const json& j, const SweepState& s) {
  std::vector<std::vector<std::string>> rows = {{"run", "solver", "pixels", "spp", "deriv. spp", "wall seconds",
                                                 "iterations", "image error (probe)", "image_rel_mse",
                                                 "parameter error", "front (image)", "front (params)"}};
  auto cell = [](const json& v) { return v.is_number() ? ShortNumber(v.get<double>()) : std::string("-"); };
  for (size_t i = 0; i < s.points.size(); ++i) {
    const SweepPoint& pt = s.points[i];
    const json& p = j["runs"][i];
    rows.push_back({"<a href=\"runs/" + pt.id + "/result.json\">" + pt.id + "</a>" + (pt.paper ? " (paper)" : ""),
                    pt.solver_name(), std::to_string(pt.pixels), std::to_string(pt.spp), std::to_string(pt.deriv_spp),
                    cell(p["wall_seconds"]), cell(p["iterations"]), cell(p["probe_loss"]), cell(p["image_rel_mse"]),
                    cell(p["param_rms_error"]), p["pareto_image"].get<bool>() ? "yes" : "",
                    p["pareto_params"].get<bool>() ? "yes" : ""});
    if (!pt.done) rows.back()[5] = pt.interrupted ? "interrupted" : "not run";
    if (!pt.done && !pt.interrupted) rows.back()[0] = pt.id;  // a run's link only once its result exists
  }
  return "<h2>Runs</h2>\n" + HtmlTable(rows);
}

std::string SweepPage(const SweepOptions& o, const json& j, const SweepState& s) {
  std::ostringstream body;
  body << "<h1>Accuracy against time</h1>\n<p>Scene <code>"
       << XmlEscape(j["scene"].is_string() ? j["scene"].get<std::string>() : "-") << "</code>, seed "
       << o.estimate.seed << ", each run to its stopping rule or " << ShortNumber(s.budget) << " s of estimation. "
       << (s.interrupted ? "<strong>Interrupted</strong>: the finished runs are shown. "
                         : (s.finished ? "" : "<strong>In progress</strong>. "))
       << "Image error: the loss of <code>hairceres compare</code>'s probe at the final estimate (" << o.probe.pixels
       << " pixels drawn once, two fixed sets of " << o.probe.spp << " paths each, traced at each run's estimate: "
       << "image_rel_mse without render noise). Parameter error: "
       << "the RMS over the free parameters of |estimate - truth| / bound range. The Pareto front (dashed) joins "
       << "the runs that no other run beats in both time and error; the paper's Adam (16 pixels, 8192/128 "
       << "samples) is the large orange dot.</p>\n<div class=\"plots\">\n"
       << FrontPlot(s.points, &SweepPoint::probe_loss, "final image error", "probe loss")
       << FrontPlot(s.points, &SweepPoint::param_error, "final parameter error", "RMS |error| / range") << "</div>\n"
       << RunsTable(j, s) << "<h2>Reproduce</h2>\n";
  std::string lines = s.command + "\n\n# its runs:\n";
  for (const SweepPoint& pt : s.points) lines += pt.command + "\n";
  body << HtmlPre(lines);
  if (const SweepPoint* first = s.FirstDone()) {
    const json record = RunRecordToJson(*first->record);
    body << "<h2>Settings</h2>\n<p>Of the first run (" << first->id << "/result.json <code>settings</code>; "
         << "the grid changes the solver's pixels and samples):</p>\n"
         << HtmlPre(record["settings"].dump(2)) << "<p>Effects simulated (its <code>effects</code>):</p>\n"
         << HtmlPre(record["effects"].dump(2));
  }
  body << "<p>Numbers: <a href=\"sweep.json\">sweep.json</a>.</p>\n";
  return HtmlPage("hairceres sweep", body.str());
}

void WriteSweepOutputs(const SweepOptions& o, const SweepState& s) {
  const fs::path out(o.out_dir);
  const json j = SweepJson(o, s);
  WriteFileAtomically((out / "sweep.json").string(), j.dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), SweepPage(o, j, s));
}

// Runs one point and measures it; false when interrupted.
bool RunPoint(const SweepOptions& o, const Experiment& e, SweepPoint* pt, bool first, double budget) {
  const EstimateOptions eo = PointOptions(o, *pt, budget, first);
  CreateOutputFolder(eo.out_dir);
  RunRecord record = Estimate(e, eo);
  if (record.interrupted) {
    pt->interrupted = true;
    return false;
  }
  pt->param_error = record.ParamRmsError().value_or(NAN);
  pt->record = std::move(record);
  pt->done = true;
  std::fprintf(stderr, "sweep: probing %s (%d pixels, 2 x %d paths each)\n", pt->id.c_str(), o.probe.pixels,
               o.probe.spp);
  try {
    // Fresh paths at the estimate, the same pixels and seeds for every run.
    pt->probe_loss = ProbeLosses(e, {{pt->record->params, pt->record->exposure}}, o.probe).front();
  } catch (const Interruption&) {
    return false;
  }
  return true;
}

// Every run of the grid with its final evaluation, and the probe, against
// the memory the process may use.
void CheckSweepMemory(const SweepOptions& o, const std::vector<SweepPoint>& points, double budget, const Experiment& e) {
  const MemoryModel m = ModelOf(e, o.estimate.experiment);
  MemoryEstimate estimate = ExperimentMemory(m, o.estimate.experiment);
  for (size_t i = 0; i < points.size(); ++i) AddEstimateMemory(m, PointOptions(o, points[i], budget, i == 0), &estimate);
  estimate.phases.push_back(ProbeMemory(m, o.probe));
  CheckMemory(estimate, AvailableMemory(o.estimate.experiment.memory_limit));
}

}  // namespace

int RunSweep(const SweepOptions& o) {
  const fs::path out(o.out_dir);
  const bool out_existed = CreateOutputFolder((out / "runs").string());
  CheckOutputPath((out / "sweep.json").string());
  const InterruptHandler interrupt_handler;
  SweepState s;
  s.budget = o.run_budget > 0.0 ? o.run_budget : (o.quick ? 10.0 : 60.0);
  s.command = ShellCommand(o.command_words);
  s.points = Grid(o);
  for (SweepPoint& pt : s.points) pt.command = PointCommand(o, pt, PointOptions(o, pt, s.budget, false), s.budget);
  const Experiment e = SetUpExperimentIn(o.estimate.experiment, o.out_dir, out_existed, [&](const Experiment& set_up) {
    CheckSweepMemory(o, s.points, s.budget, set_up);
  });
  PrintExperiment(e);
  int finished_runs = 0;
  for (size_t i = 0; i < s.points.size() && !s.interrupted; ++i) {
    if (Interrupted()) {
      s.interrupted = true;
      break;
    }
    std::fprintf(stderr, "sweep: run %zu of %zu: %s\n", i + 1, s.points.size(), s.points[i].command.c_str());
    s.interrupted = !RunPoint(o, e, &s.points[i], finished_runs == 0, s.budget);
    if (s.points[i].done) ++finished_runs;
    if (s.points[i].done) WriteSweepOutputs(o, s);
  }
  s.finished = !s.interrupted;
  WriteSweepOutputs(o, s);
  std::fprintf(stderr, "sweep: %d of %zu runs%s; wrote %s\n", finished_runs, s.points.size(),
               s.interrupted ? " (interrupted)" : "", (out / "report.html").string().c_str());
  return s.interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
