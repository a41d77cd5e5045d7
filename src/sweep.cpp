// `hairceres sweep`: accuracy against time over solver settings. Each grid
// point is one RunEstimate into <out>/runs/<id>, capped at the run budget;
// its final image error is the compare probe's loss at its estimate (image_rel_mse
// without render noise; result.json's image_rel_mse is listed as well) and its
// parameter error the RMS over free parameters of |estimate - truth| / range.
// sweep.json and report.html are rewritten after every run, so an
// interrupted sweep keeps every finished point.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "interrupt.h"
#include "report_html.h"
#include "reports.h"
#include "svg_plot.h"
#include "cost/parameter_block.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The paper's Adam: 16 pixels per step, 8192 radiance and 128 derivative samples.
constexpr int kPaperBatch = 16, kPaperSpp = 8192, kPaperDerivSpp = 128;

struct SweepPoint {
  std::string id, solver;
  int pixels = 0, spp = 0, deriv_spp = 0;  // LM: lm_pixels/lm_spp/lm_deriv_spp; Adam: batch/spp/deriv_spp
  bool paper = false;
  std::string command;
  bool done = false, interrupted = false;
  json result;
  double probe_loss = NAN, param_error = NAN;
};

std::vector<SweepPoint> Grid(const SweepOptions& o) {
  auto or_default = [](const std::vector<int>& given, std::vector<int> fallback) {
    return given.empty() ? fallback : given;
  };
  std::vector<SweepPoint> grid;
  auto want = [&](const char* solver) {
    return std::find(o.solvers.begin(), o.solvers.end(), solver) != o.solvers.end();
  };
  if (want("lm")) {
    for (int p : or_default(o.lm_pixels, {32, 128}))
      for (int s : or_default(o.lm_spp, o.quick ? std::vector<int>{64} : std::vector<int>{128, 1024}))
        for (int d : or_default(o.lm_deriv_spp, o.quick ? std::vector<int>{128} : std::vector<int>{64, 256})) {
          SweepPoint pt;
          pt.solver = "lm";
          pt.pixels = p, pt.spp = s, pt.deriv_spp = d;
          pt.id = "lm_p" + std::to_string(p) + "_s" + std::to_string(s) + "_d" + std::to_string(d);
          grid.push_back(pt);
        }
  }
  if (want("adam")) {
    std::vector<std::array<int, 3>> adam;
    for (int b : or_default(o.batch, {16}))
      for (int s : or_default(o.spp, o.quick ? std::vector<int>{1024} : std::vector<int>{256, 1024}))
        for (int d : or_default(o.deriv_spp, {32})) adam.push_back({b, s, d});
    const std::array<int, 3> paper = {kPaperBatch, kPaperSpp, kPaperDerivSpp};
    if (std::find(adam.begin(), adam.end(), paper) == adam.end()) adam.push_back(paper);
    for (const auto& [b, s, d] : adam) {
      SweepPoint pt;
      pt.solver = "adam";
      pt.pixels = b, pt.spp = s, pt.deriv_spp = d;
      pt.paper = b == kPaperBatch && s == kPaperSpp && d == kPaperDerivSpp;
      pt.id = "adam_b" + std::to_string(b) + "_s" + std::to_string(s) + "_d" + std::to_string(d);
      grid.push_back(pt);
    }
  }
  return grid;
}

// The settings of a point on top of the common ones.
EstimateOptions PointOptions(const SweepOptions& o, const SweepPoint& pt, const fs::path& out, double budget) {
  EstimateOptions eo = o.estimate;
  eo.uncertainty = false;  // not shown, and as costly as a short run
  eo.solver = pt.solver;
  eo.out_dir = (out / "runs" / pt.id).string();
  eo.time_budget = budget;
  if (pt.solver == "lm") {
    eo.lm_pixels = pt.pixels, eo.lm_spp = pt.spp, eo.lm_deriv_spp = pt.deriv_spp;
  } else {
    eo.batch = pt.pixels, eo.spp = pt.spp, eo.deriv_spp = pt.deriv_spp;
  }
  return eo;
}

std::vector<std::string> PointArguments(const SweepPoint& pt) {
  if (pt.solver == "lm") {
    return {"--lm-pixels", std::to_string(pt.pixels), "--lm-spp", std::to_string(pt.spp), "--lm-deriv-spp",
            std::to_string(pt.deriv_spp)};
  }
  return {"--batch", std::to_string(pt.pixels), "--spp", std::to_string(pt.spp), "--deriv-spp",
          std::to_string(pt.deriv_spp)};
}

std::string Describe(const SweepPoint& pt) {
  std::ostringstream s;
  if (pt.solver == "lm") s << "LM " << pt.pixels << " px, " << pt.spp << "/" << pt.deriv_spp << " spp";
  else s << "Adam " << pt.pixels << " px, " << pt.spp << "/" << pt.deriv_spp << " spp" << (pt.paper ? " (paper)" : "");
  return s.str();
}

double Wall(const SweepPoint& pt) { return pt.done ? pt.result["wall_seconds"].get<double>() : NAN; }

// The Pareto front of the finished points in (wall seconds, error).
std::vector<size_t> FrontOf(const std::vector<SweepPoint>& points, double SweepPoint::*error) {
  std::vector<double> cost, err;
  for (const SweepPoint& pt : points) {
    cost.push_back(Wall(pt));
    err.push_back(pt.done ? pt.*error : NAN);
  }
  return ParetoFront(cost, err);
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
  const std::vector<size_t> front = FrontOf(points, error);
  PlotSeries line;
  line.name = "Pareto front";
  line.colour = "#555555";
  line.dashed = true;
  // A staircase: each front point holds until the next, cheaper-to-better one.
  for (size_t k = 0; k < front.size(); ++k) {
    const SweepPoint& pt = points[front[k]];
    if (k > 0) {
      line.x.push_back(Wall(pt));
      line.y.push_back(points[front[k - 1]].*error);
    }
    line.x.push_back(Wall(pt));
    line.y.push_back(pt.*error);
  }
  plot.Add(std::move(line));
  for (const char* solver : {"lm", "adam"}) {
    for (bool paper : {false, true}) {
      PlotSeries s;
      s.name = paper ? "Adam, paper's settings" : (std::string(solver) == "lm" ? "LM" : "Adam");
      s.colour = paper ? "#ff7f0e" : (std::string(solver) == "lm" ? "#1f77b4" : "#d62728");
      s.line = false;
      s.markers = true;
      s.marker_radius = paper ? 6.0 : 4.0;
      for (const SweepPoint& pt : points) {
        if (!pt.done || pt.solver != solver || pt.paper != paper) continue;
        s.x.push_back(Wall(pt));
        s.y.push_back(pt.*error);
        s.tooltips.push_back(Describe(pt) + ": " + ShortNumber(pt.*error) + " in " + ShortNumber(Wall(pt)) + " s");
      }
      if (!s.x.empty()) plot.Add(std::move(s));
    }
  }
  return plot.Render();
}

json PointJson(const SweepPoint& pt, bool front_image, bool front_params) {
  json j = {{"id", pt.id},
            {"solver", pt.solver},
            {"paper", pt.paper},
            {"command", pt.command},
            {"done", pt.done},
            {"interrupted", pt.interrupted},
            {"result", "runs/" + pt.id + "/result.json"}};
  if (pt.solver == "lm") {
    j["settings"] = {{"lm_pixels", pt.pixels}, {"lm_spp", pt.spp}, {"lm_deriv_spp", pt.deriv_spp}};
  } else {
    j["settings"] = {{"batch", pt.pixels}, {"spp", pt.spp}, {"deriv_spp", pt.deriv_spp}};
  }
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  j["wall_seconds"] = pt.done ? pt.result["wall_seconds"] : json(nullptr);
  j["iterations"] = pt.done ? pt.result["iterations"] : json(nullptr);
  j["image_rel_mse"] = pt.done ? pt.result["image_rel_mse"] : json(nullptr);
  j["probe_loss"] = number(pt.probe_loss);
  j["param_rms_error"] = number(pt.param_error);
  j["pareto_image"] = front_image;
  j["pareto_params"] = front_params;
  return j;
}

// sweep.json and report.html for the points so far.
void WriteSweepOutputs(const SweepOptions& o, const std::vector<SweepPoint>& points, const fs::path& out,
                       double budget, const std::string& sweep_command, bool interrupted, bool finished) {
  const std::vector<size_t> front_image = FrontOf(points, &SweepPoint::probe_loss);
  const std::vector<size_t> front_params = FrontOf(points, &SweepPoint::param_error);
  auto on = [](const std::vector<size_t>& front, size_t i) {
    return std::find(front.begin(), front.end(), i) != front.end();
  };
  json j;
  const SweepPoint* any_done = nullptr;
  for (const SweepPoint& pt : points) {
    if (pt.done && !any_done) any_done = &pt;
  }
  j["scene"] = any_done ? any_done->result["settings"]["scene"] : json(nullptr);
  j["seed"] = o.estimate.seed;
  j["quick"] = o.quick;
  j["run_budget"] = budget;
  j["eval_spp"] = any_done ? any_done->result["settings"]["eval_spp"] : json(nullptr);
  j["probe"] = {{"pixels", o.probe.pixels}, {"spp", o.probe.spp}, {"seed", o.probe.seed}};
  j["interrupted"] = interrupted;
  j["finished"] = finished;
  j["command"] = sweep_command;
  j["runs"] = json::array();
  for (size_t i = 0; i < points.size(); ++i) j["runs"].push_back(PointJson(points[i], on(front_image, i), on(front_params, i)));
  auto ids = [&](const std::vector<size_t>& front) {
    json a = json::array();
    for (size_t i : front) a.push_back(points[i].id);
    return a;
  };
  j["pareto_image"] = ids(front_image);
  j["pareto_params"] = ids(front_params);
  // The corners: the fastest and the most accurate point of each front.
  auto corners = [&](const std::vector<size_t>& front) {
    return front.empty() ? json(nullptr)
                         : json({{"fastest", points[front.front()].id}, {"most_accurate", points[front.back()].id}});
  };
  j["front_corners"] = {{"image", corners(front_image)}, {"params", corners(front_params)}};

  std::ostringstream body;
  body << "<h1>Accuracy against time</h1>\n<p>Scene <code>"
       << XmlEscape(j["scene"].is_string() ? j["scene"].get<std::string>() : "-") << "</code>, seed "
       << o.estimate.seed << ", each run to its stopping rule or " << ShortNumber(budget) << " s of estimation. "
       << (interrupted ? "<strong>Interrupted</strong>: the finished runs are shown. "
                       : (finished ? "" : "<strong>In progress</strong>. "))
       << "Image error: the loss of <code>hairceres compare</code>'s probe at the final estimate ("
       << o.probe.pixels << " pixels drawn once, two fixed sets of " << o.probe.spp
       << " paths each, traced at each run's estimate: "
       << "image_rel_mse without render noise). Parameter error: "
       << "the RMS over the free parameters of |estimate - truth| / bound range. The Pareto front (dashed) joins "
       << "the runs that no other run beats in both time and error; the paper's Adam (16 pixels, 8192/128 "
       << "samples) is the large orange dot.</p>\n<div class=\"plots\">\n"
       << FrontPlot(points, &SweepPoint::probe_loss, "final image error", "probe loss")
       << FrontPlot(points, &SweepPoint::param_error, "final parameter error", "RMS |error| / range") << "</div>\n";
  std::vector<std::vector<std::string>> rows = {{"run", "solver", "pixels", "spp", "deriv. spp", "wall seconds",
                                                 "iterations", "image error (probe)", "image_rel_mse",
                                                 "parameter error", "front (image)", "front (params)"}};
  std::vector<bool> highlight = {false};
  for (size_t i = 0; i < points.size(); ++i) {
    const SweepPoint& pt = points[i];
    const json p = PointJson(pt, on(front_image, i), on(front_params, i));
    auto cell = [](const json& v) { return v.is_number() ? ShortNumber(v.get<double>()) : std::string("-"); };
    rows.push_back({"<a href=\"runs/" + pt.id + "/result.json\">" + pt.id + "</a>" + (pt.paper ? " (paper)" : ""),
                    pt.solver, std::to_string(pt.pixels), std::to_string(pt.spp), std::to_string(pt.deriv_spp),
                    cell(p["wall_seconds"]), cell(p["iterations"]), cell(p["probe_loss"]), cell(p["image_rel_mse"]),
                    cell(p["param_rms_error"]), on(front_image, i) ? "yes" : "", on(front_params, i) ? "yes" : ""});
    if (!pt.done) rows.back()[5] = pt.interrupted ? "interrupted" : "not run";
    // A run's link only once its result exists.
    if (!pt.done && !pt.interrupted) rows.back()[0] = pt.id;
  }
  body << "<h2>Runs</h2>\n" << HtmlTable(rows);
  body << "<h2>Reproduce</h2>\n";
  std::string lines = sweep_command + "\n\n# its runs:\n";
  for (const SweepPoint& pt : points) lines += pt.command + "\n";
  body << HtmlPre(lines);
  if (any_done) {
    body << "<h2>Settings</h2>\n<p>Of the first run (" << any_done->id << "/result.json <code>settings</code>; "
         << "the grid changes the solver's pixels and samples):</p>\n"
         << HtmlPre(any_done->result["settings"].dump(2)) << "<p>Effects simulated (its <code>effects</code>):</p>\n"
         << HtmlPre(any_done->result.value("effects", json(nullptr)).dump(2));
  }
  body << "<p>Numbers: <a href=\"sweep.json\">sweep.json</a>.</p>\n";
  WriteFileAtomically((out / "sweep.json").string(), j.dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), HtmlPage("hairceres sweep", body.str()));
}

}  // namespace

CLI::App* AddSweepCommand(CLI::App& app, SweepOptions* o) {
  CLI::App* sub = app.add_subcommand("sweep", "Accuracy against time over solver settings: report.html and sweep.json");
  AddEstimateOptions(*sub, &o->estimate);
  for (const char* name : {"--solver", "--out", "--time-budget", "--lm-pixels", "--lm-spp", "--lm-deriv-spp",
                           "--batch", "--spp", "--deriv-spp"}) {
    sub->remove_option(sub->get_option(name));
  }
  sub->add_option("--out", o->out_dir, "Output folder (runs in <out>/runs/<id>)");
  sub->add_flag("--quick", o->quick, "A smaller grid and 10 s runs: about 2 minutes");
  sub->add_option("--run-budget", o->run_budget, "Seconds of estimation per run at most (0: 60, --quick 10)")
      ->check(CLI::NonNegativeNumber & FiniteNumber());
  sub->add_option("--solvers", o->solvers, "Solvers to sweep")->delimiter(',')->check(CLI::IsMember({"lm", "adam"}));
  AddProbeOptions(*sub, &o->probe);
  const auto counts = CLI::Range(1, 1 << 24);
  sub->add_option("--lm-pixels", o->lm_pixels, "LM pixels per outer iteration, e.g. 32,128")->delimiter(',')->check(counts);
  sub->add_option("--lm-spp", o->lm_spp, "LM value paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--lm-deriv-spp", o->lm_deriv_spp, "LM variation paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--batch", o->batch, "Adam pixels per step")->delimiter(',')->check(counts);
  sub->add_option("--spp", o->spp, "Adam radiance paths per pixel")->delimiter(',')->check(counts);
  sub->add_option("--deriv-spp", o->deriv_spp, "Adam derivative paths per pixel")->delimiter(',')->check(counts);
  return sub;
}

int RunSweepCommand(const SweepOptions& o, const CLI::App& command) {
  std::error_code ec;
  const fs::path out(o.out_dir);
  const bool out_existed = fs::exists(out, ec);
  fs::create_directories(out / "runs", ec);
  if (ec || !fs::is_directory(out / "runs")) throw InputError(o.out_dir + ": cannot create the output folder");
  CheckOutputPath((out / "sweep.json").string());
  const InterruptHandler interrupt_handler;
  const double budget = o.run_budget > 0.0 ? o.run_budget : (o.quick ? 10.0 : 60.0);
  const int eval_spp = command.get_option("--eval-spp")->count() > 0 ? o.estimate.eval_spp : o.default_eval_spp;

  std::vector<std::string> words = {"hairceres", "sweep"};
  const std::vector<std::string> given = GivenArguments(command, {});
  words.insert(words.end(), given.begin(), given.end());
  const std::string sweep_command = ShellCommand(words);
  const std::vector<std::string> passed_on =
      GivenArguments(command, {"--out", "--quick", "--run-budget", "--solvers", "--lm-pixels", "--lm-spp",
                               "--lm-deriv-spp", "--batch", "--spp", "--deriv-spp", "--probe-pixels",
                               "--probe-spp", "--probe-seed"});
  std::vector<SweepPoint> points = Grid(o);
  for (SweepPoint& pt : points) {
    std::vector<std::string> w = {"hairceres", "--solver", pt.solver};
    w.insert(w.end(), passed_on.begin(), passed_on.end());
    for (const std::string& a : PointArguments(pt)) w.push_back(a);
    if (command.get_option("--eval-spp")->count() == 0) {
      w.push_back("--eval-spp");
      w.push_back(std::to_string(eval_spp));
    }
    for (const std::string& a : {std::string("--time-budget"), ShortNumber(budget), std::string("--out"),
                                 (out / "runs" / pt.id).string()}) {
      w.push_back(a);
    }
    pt.command = ShellCommand(w);
  }
  bool interrupted = false;
  int finished_runs = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    SweepPoint& pt = points[i];
    if (Interrupted()) {
      interrupted = true;
      break;
    }
    std::fprintf(stderr, "sweep: run %zu of %zu: %s\n", i + 1, points.size(), pt.command.c_str());
    int status = 0;
    try {
      EstimateOptions eo = PointOptions(o, pt, out, budget);
      eo.eval_spp = eval_spp;
      eo.render_initial = finished_runs == 0;  // the same for every run
      status = RunEstimate(eo);
    } catch (const Interruption& e) {
      std::fprintf(stderr, "sweep: %s: %s\n", pt.id.c_str(), e.what());
      interrupted = true;
      break;
    } catch (...) {
      if (finished_runs == 0 && !out_existed) fs::remove_all(out, ec);
      throw;
    }
    if (status == kInterruptedExitStatus) {
      pt.interrupted = true;
      interrupted = true;
      break;
    }
    if (status != 0) return status;
    pt.result = LoadEstimateRun((out / "runs" / pt.id).string()).result;
    const double rms = ParamRmsError(pt.result);
    pt.param_error = rms >= 0.0 ? rms : NAN;
    try {
      // Fresh paths at the estimate, the same pixels and seeds for every run.
      pt.probe_loss = ProbeLosses(o.estimate, {FurParamsFromJson(pt.result["params"], pt.id)}, o.probe).front();
    } catch (const Interruption&) {
      interrupted = true;
    }
    pt.done = true;
    ++finished_runs;
    WriteSweepOutputs(o, points, out, budget, sweep_command, interrupted, false);
    if (interrupted) break;
  }
  WriteSweepOutputs(o, points, out, budget, sweep_command, interrupted, !interrupted);
  std::fprintf(stderr, "sweep: %d of %zu runs%s; wrote %s\n", finished_runs, points.size(),
               interrupted ? " (interrupted)" : "", (out / "report.html").string().c_str());
  return interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
