// `hairceres compare`: Adam and LM on the same experiment (scene, target,
// initial values, seed), each through RunEstimate into its own folder; then,
// off the clock, every logged estimate of both runs is measured with one
// probe (ProbeLosses), the common loss for "time to reach a loss". The
// solvers' own losses cannot serve: Adam's is over 16 pixels of one step, LM's
// over its own weighted subset.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "interrupt.h"
#include "report_html.h"
#include "reports.h"
#include "svg_plot.h"
#include "cost/parameter_block.h"
#include "render/image_io.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* const kSolvers[] = {"lm", "adam"};  // LM first: it is short, and kept if Adam is interrupted
const std::map<std::string, std::string> kColours = {{"lm", "#1f77b4"}, {"adam", "#d62728"}};
const std::map<std::string, std::string> kTitles = {{"lm", "LM"}, {"adam", "Adam"}};

// The estimates of a run in the order they became available: the initial
// values at 0 s, after each logged iteration the next row's parameters (a
// row holds the iterate the iteration started from, stamped when it ended),
// and the run's result at its wall time.
struct Trajectory {
  std::vector<double> seconds;
  std::vector<FurParams<double>> params;
  std::vector<double> loss;  // probe losses, once measured
};

Trajectory TrajectoryOf(const EstimateRun& run) {
  Trajectory t;
  t.seconds.push_back(0.0);
  t.params.push_back(FurParamsFromJson(run.result["init"], "result.json init"));
  for (size_t k = 0; k + 1 < run.history.size(); ++k) {
    t.seconds.push_back(run.history[k].seconds);
    t.params.push_back(run.history[k + 1].params);
  }
  t.seconds.push_back(run.result["wall_seconds"].get<double>());
  t.params.push_back(FurParamsFromJson(run.result["params"], "result.json params"));
  return t;
}

// About `count` of the trajectory's points, half evenly spaced in time and
// half in log time (the plots' axis), always the first and the last.
Trajectory Thinned(const Trajectory& t, int count) {
  const size_t n = t.seconds.size();
  if (n <= size_t(std::max(count, 2))) return t;
  std::set<size_t> keep = {0, n - 1};
  const double end = t.seconds.back();
  const double first = std::max(1e-3, t.seconds[1]);
  for (int i = 0; i < count / 2; ++i) {
    const double f = double(i) / (count / 2 - 1 + 1e-9);
    for (double target : {f * end, first * std::pow(end / first, f)}) {
      const size_t at = std::lower_bound(t.seconds.begin(), t.seconds.end(), target) - t.seconds.begin();
      keep.insert(std::min(at, n - 1));
    }
  }
  Trajectory out;
  for (size_t i : keep) {
    out.seconds.push_back(t.seconds[i]);
    out.params.push_back(t.params[i]);
  }
  return out;
}

// The first time the trajectory's probe loss is at most `level`.
std::optional<double> TimeToLoss(const Trajectory& t, double level) {
  for (size_t i = 0; i < t.loss.size(); ++i) {
    if (t.loss[i] <= level) return t.seconds[i];
  }
  return std::nullopt;
}

json OptionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string Cell(const json& v) { return v.is_number() ? ShortNumber(v.get<double>()) : "-"; }

// Times for a log axis: the initial values (0 s) drawn at the left edge.
std::vector<double> PlotTimes(const std::vector<double>& seconds, double left_edge) {
  std::vector<double> t = seconds;
  for (double& s : t) s = std::max(s, left_edge);
  return t;
}

struct SolverRun {
  std::string name;
  EstimateRun run;
  Trajectory trajectory;  // thinned and probed (empty loss when not probed)
};

std::string ImageFigure(const std::string& src, const std::string& caption) {
  return "<figure><img src=\"" + XmlEscape(src) + "\" alt=\"" + XmlEscape(caption) + "\"><figcaption>" +
         XmlEscape(caption) + "</figcaption></figure>\n";
}

// Error maps of the initial values and of each estimate against the target,
// on one shared scale (the 99th percentile of all of them); returns the body
// of the image section.
std::string ImageGrid(const fs::path& out, const std::vector<SolverRun>& runs) {
  std::string html = "<h2>Images</h2>\n<div>\n";
  const std::string first = runs.empty() ? "lm" : runs.front().name;
  const fs::path reference = out / first;
  if (!fs::exists(reference / "target.png")) {
    return html + "<p>No images: the runs were interrupted before writing them, or the scene has several "
                  "views (their images are in the run folders).</p></div>\n";
  }
  html += ImageFigure(first + "/target.png", "target");
  if (fs::exists(reference / "initial.png")) html += ImageFigure(first + "/initial.png", "initial values");
  for (const SolverRun& r : runs) {
    if (fs::exists(out / r.name / "estimate.png")) {
      html += ImageFigure(r.name + "/estimate.png", kTitles.at(r.name) + " estimate");
    }
  }
  html += "</div>\n";
  // Single-view scenes only: a multi-view estimate writes one image per view.
  const fs::path target_exr = reference / "target.exr";
  if (!fs::exists(target_exr)) return html;
  const Image target = ReadLuminanceImage(target_exr.string(), 0, 0);
  std::vector<std::pair<std::string, std::vector<double>>> maps;
  if (fs::exists(reference / "initial.exr")) {
    maps.push_back({"initial", RelativeErrorMap(ReadLuminanceImage((reference / "initial.exr").string(),
                                                                   target.width, target.height),
                                                target)});
  }
  for (const SolverRun& r : runs) {
    const fs::path exr = out / r.name / "estimate.exr";
    if (!fs::exists(exr)) continue;
    maps.push_back({r.name, RelativeErrorMap(ReadLuminanceImage(exr.string(), target.width, target.height),
                                             target)});
  }
  if (maps.empty()) return html;
  std::vector<double> all;
  for (const auto& m : maps) all.insert(all.end(), m.second.begin(), m.second.end());
  std::sort(all.begin(), all.end());
  const double max = std::max(1e-6, all[size_t(0.99 * double(all.size() - 1))]);
  html += "<div>\n";
  for (const auto& [name, map] : maps) {
    const std::string file = "error_" + name + ".png";
    WriteColourMapPng((out / file).string(), map, target.width, target.height, max);
    html += ImageFigure(file, "relative error, " + (name == "initial" ? name : kTitles.at(name)));
  }
  html += "</div>\n" +
          ColourBarSvg(max, "|I - I_target| / sqrt(I_target^2 + 0.01), per pixel (its square is "
                            "image_rel_mse's term); same scale for all maps");
  return html;
}

// A plot per parameter of f(run, point, parameter) against time.
// Parameters not estimated (fixed, or shown by no simulated effect) are left out.
std::string ParameterPlots(const std::vector<SolverRun>& runs, const std::optional<FurParams<double>>& truth,
                           double left_edge, bool errors) {
  const std::vector<std::string> fixed = NotEstimated(runs.front().run.result);
  std::string html = "<div class=\"plots\">\n";
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    if (std::find(fixed.begin(), fixed.end(), name) != fixed.end()) continue;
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
    for (const SolverRun& r : runs) {
      // The full history for trajectories (a few hundred points suffice).
      const Trajectory full = Thinned(TrajectoryOf(r.run), 400);
      PlotSeries s;
      s.name = kTitles.at(r.name);
      s.colour = kColours.at(r.name);
      s.x = PlotTimes(full.seconds, left_edge);
      for (const FurParams<double>& p : full.params) {
        s.y.push_back(errors ? std::abs(p[i] - (*truth)[i]) / kFurParamBounds[i].range() : p[i]);
      }
      t_max = std::max(t_max, full.seconds.back());
      plot.Add(std::move(s));
    }
    if (!errors && truth) {
      PlotSeries t;
      t.name = "truth";
      t.colour = "#2ca02c";
      t.dashed = true;
      t.x = {left_edge, t_max};
      t.y = {(*truth)[i], (*truth)[i]};
      plot.Add(std::move(t));
    }
    html += plot.Render();
  }
  return html + "</div>\n";
}

}  // namespace

CLI::App* AddCompareCommand(CLI::App& app, CompareOptions* o) {
  CLI::App* sub = app.add_subcommand(
      "compare", "Adam against LM on one experiment: report.html and compare.json");
  AddEstimateOptions(*sub, &o->estimate);
  for (const char* name : {"--solver", "--out", "--time-budget"}) sub->remove_option(sub->get_option(name));
  sub->add_option("--out", o->out_dir, "Output folder (runs in <out>/lm and <out>/adam)");
  sub->add_option("--time-budget", o->time_budget,
                  "Seconds of Adam; LM stops by its own rule, at the latest then")
      ->check(CLI::PositiveNumber & FiniteNumber());
  sub->add_flag("--report-only", o->report_only,
                "Reuse the runs in <out>/lm and <out>/adam: measure and report again without running");
  AddProbeOptions(*sub, &o->probe);
  sub->add_option("--probe-points", o->probe_points, "Estimates of a long history that are measured")
      ->check(CLI::Range(2, 100000));
  return sub;
}

int RunCompareCommand(const CompareOptions& o, const CLI::App& command) {
  std::error_code ec;
  const fs::path out(o.out_dir);
  const bool out_existed = fs::exists(out, ec);
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw InputError(o.out_dir + ": cannot create the output folder");
  CheckOutputPath((out / "compare.json").string());
  const InterruptHandler interrupt_handler;

  const std::vector<std::string> given = GivenArguments(command, {});
  const std::vector<std::string> passed_on =
      GivenArguments(command, {"--out", "--time-budget", "--probe-pixels", "--probe-spp", "--probe-seed",
                               "--probe-points", "--report-only"});
  std::map<std::string, std::string> commands;
  {
    std::vector<std::string> words = {"hairceres", "compare"};
    words.insert(words.end(), given.begin(), given.end());
    commands["compare"] = ShellCommand(words);
  }

  // The runs. RunEstimate installs its own Ctrl-C handler; a stop request
  // survives it, so an interrupted run ends the comparison.
  std::vector<SolverRun> runs;
  bool interrupted = false;
  const bool eval_spp_given = command.get_option("--eval-spp")->count() > 0;
  for (const char* solver : kSolvers) {
    if (interrupted || Interrupted()) {
      interrupted = true;
      break;
    }
    EstimateOptions eo = o.estimate;
    if (!eval_spp_given) eo.eval_spp = o.default_eval_spp;
    eo.solver = solver;
    eo.out_dir = (out / solver).string();
    eo.time_budget = o.time_budget;
    eo.render_initial = runs.empty();  // the same render for both: once
    std::vector<std::string> words = {"hairceres", "--solver", solver};
    words.insert(words.end(), passed_on.begin(), passed_on.end());
    if (!eval_spp_given) {
      words.push_back("--eval-spp");
      words.push_back(std::to_string(eo.eval_spp));
    }
    for (const std::string& w : {std::string("--out"), eo.out_dir, std::string("--time-budget"),
                                 ShortNumber(o.time_budget)}) {
      words.push_back(w);
    }
    commands[solver] = ShellCommand(words);
    if (o.report_only) {
      runs.push_back({solver, LoadEstimateRun(eo.out_dir), {}});
      continue;
    }
    std::fprintf(stderr, "compare: %s\n", commands[solver].c_str());
    int status = 0;
    try {
      status = RunEstimate(eo);
    } catch (const Interruption& e) {
      // Nothing of this run was written (its target render was interrupted).
      std::fprintf(stderr, "compare: %s: %s\n", solver, e.what());
      interrupted = true;
      break;
    } catch (...) {
      if (runs.empty() && !out_existed) fs::remove(out, ec);  // only if still empty
      throw;
    }
    if (status == kInterruptedExitStatus) interrupted = true;
    else if (status != 0) return status;
    runs.push_back({solver, LoadEstimateRun(eo.out_dir), {}});
  }

  // The common loss, off the clock.
  std::optional<FurParams<double>> truth;
  if (!runs.empty() && runs.front().run.result["truth"].is_object()) {
    truth = FurParamsFromJson(runs.front().run.result["truth"], "result.json truth");
  }
  bool probed = false;
  if (!interrupted && !runs.empty()) {
    std::vector<FurParams<double>> points;
    for (SolverRun& r : runs) {
      r.trajectory = Thinned(TrajectoryOf(r.run), o.probe_points);
      points.insert(points.end(), r.trajectory.params.begin(), r.trajectory.params.end());
    }
    std::fprintf(stderr, "compare: probing %zu estimates (%d pixels, 2 x %d paths each)\n", points.size(),
                 o.probe.pixels, o.probe.spp);
    try {
      const std::vector<double> losses = ProbeLosses(o.estimate, points, o.probe);
      size_t next = 0;
      for (SolverRun& r : runs) {
        r.trajectory.loss.assign(losses.begin() + next, losses.begin() + next + r.trajectory.params.size());
        next += r.trajectory.params.size();
      }
      probed = true;
    } catch (const Interruption&) {
      interrupted = true;
    }
  }

  // compare.json
  const SolverRun* adam = nullptr;
  const SolverRun* lm = nullptr;
  for (const SolverRun& r : runs) (r.name == "adam" ? adam : lm) = &r;
  std::optional<double> adam_final_loss, adam_time, lm_time, speedup;
  if (probed && adam && lm) {
    adam_final_loss = adam->trajectory.loss.back();
    adam_time = TimeToLoss(adam->trajectory, *adam_final_loss);
    lm_time = TimeToLoss(lm->trajectory, *adam_final_loss);
    if (adam_time && lm_time && *lm_time > 0.0) speedup = *adam_time / *lm_time;
  }
  // Loss levels: 1-2-5 fractions of the initial loss, down to the lowest
  // reached but not below a hundredth (the probe's noise is a few 0.001 on
  // the default experiment, and near the truth its loss may even dip below 0).
  std::vector<double> levels;
  if (probed) {
    const double init_loss = runs.front().trajectory.loss.front();
    double lowest = std::numeric_limits<double>::infinity();
    for (const SolverRun& r : runs) {
      for (double l : r.trajectory.loss) lowest = std::min(lowest, l);
    }
    for (int e = 0; e < 2 && init_loss > 0.0; ++e) {
      for (double m : {0.5, 0.2, 0.1}) {
        const double level = init_loss * m * std::pow(10.0, -e);
        if (level >= lowest) levels.push_back(level);
      }
    }
  }
  json j;
  j["scene"] = runs.empty() ? json(nullptr) : runs.front().run.result["settings"]["scene"];
  j["seed"] = o.estimate.seed;
  j["time_budget"] = o.time_budget;
  j["interrupted"] = interrupted;
  j["probe"] = {{"pixels", o.probe.pixels},
                {"spp", o.probe.spp},
                {"seed", o.probe.seed},
                {"measured", probed},
                {"loss", "pool/all pixels * mean_j (t_j - I1_j)(t_j - I2_j) / (t_j^2 + 0.01) over a fixed "
                         "uniform pixel sample with two path sets traced at each estimate with the same seeds: "
                         "image_rel_mse without render noise"}};
  j["loss_levels"] = levels;
  j["solvers"] = json::object();
  for (const SolverRun& r : runs) {
    const json& res = r.run.result;
    json s;
    s["result"] = r.name + "/result.json";
    s["history"] = r.name + "/history.csv";
    s["command"] = commands[r.name];
    s["params"] = res["params"];
    s["uncertainty"] = res["uncertainty"];
    s["errors"] = json(nullptr);
    s["relative_errors"] = json(nullptr);
    if (truth) {
      s["errors"] = json::object();
      s["relative_errors"] = json::object();
      for (int i = 0; i < kNumFurParams; ++i) {
        const std::string name(kFurParamNames[i]);
        const double d = res["params"][name].get<double>() - (*truth)[i];
        s["errors"][name] = d;
        s["relative_errors"][name] = std::abs(d) / kFurParamBounds[i].range();
      }
    }
    const double rms = ParamRmsError(res);
    s["param_rms_error"] = rms >= 0.0 ? json(rms) : json(nullptr);
    s["image_rel_mse"] = res["image_rel_mse"];
    s["init_image_rel_mse"] = runs.front().run.result["init_image_rel_mse"];
    s["wall_seconds"] = res["wall_seconds"];
    s["iterations"] = res["iterations"];
    s["interrupted"] = res["interrupted"];
    s["final_loss"] = probed ? json(r.trajectory.loss.back()) : json(nullptr);
    s["initial_loss"] = probed ? json(r.trajectory.loss.front()) : json(nullptr);
    s["time_to_loss"] = json::array();
    for (double level : levels) {
      s["time_to_loss"].push_back({{"loss", level}, {"seconds", OptionalJson(TimeToLoss(r.trajectory, level))}});
    }
    s["trajectory"] = {{"seconds", r.trajectory.seconds}, {"loss", r.trajectory.loss}};
    j["solvers"][r.name] = s;
  }
  j["adam_final_loss"] = OptionalJson(adam_final_loss);
  j["adam_time_to_final_loss"] = OptionalJson(adam_time);
  j["lm_time_to_adam_final_loss"] = OptionalJson(lm_time);
  j["lm_speedup_at_adam_final_loss"] = OptionalJson(speedup);
  j["commands"] = commands;

  // report.html
  std::ostringstream body;
  body << "<h1>Adam against LM</h1>\n<p>Scene <code>" << XmlEscape(j["scene"].is_string() ? j["scene"].get<std::string>() : "-")
       << "</code>, seed " << o.estimate.seed << ", Adam for " << ShortNumber(o.time_budget)
       << " s, LM to its stopping rule." << (interrupted ? " <strong>Interrupted</strong>: what finished is shown." : "")
       << "</p>\n";
  if (speedup) {
    body << "<p><strong>lm_speedup_at_adam_final_loss = " << ShortNumber(*speedup) << "</strong>: Adam first "
         << "reaches its final loss (" << ShortNumber(*adam_final_loss) << ") after " << ShortNumber(*adam_time)
         << " s, LM after " << ShortNumber(*lm_time) << " s.</p>\n";
  } else if (probed && adam && lm) {
    body << "<p>LM does not reach Adam's final loss (" << ShortNumber(*adam_final_loss) << ").</p>\n";
  }
  body << "<p>The loss in these plots is one <em>probe</em> for both solvers, measured after the runs: "
       << o.probe.pixels << " pixels drawn once, uniformly from those the groom covers, each with two "
       << "independent sets of " << o.probe.spp << " paths traced at every estimate with the same seeds; "
       << "the mean of (t - I1)(t - I2) / (t^2 + 0.01) times the covered fraction of the image estimates "
       << "image_rel_mse without the noise of the render itself (its own noise: about 0.0015 on the default "
       << "experiment with 2048 pixels and 256 paths). The solvers' own losses (last "
       << "plot) use other pixels and samples and are not comparable.</p>\n";

  const double left_edge = [&] {
    double first = std::numeric_limits<double>::infinity();
    for (const SolverRun& r : runs) {
      for (const HistoryRow& row : r.run.history) {
        if (row.seconds > 0.0) first = std::min(first, row.seconds);
      }
    }
    return std::isfinite(first) ? first / 2.0 : 0.1;
  }();
  body << "<h2>Loss against time</h2>\n<div class=\"plots\">\n";
  {
    PlotOptions po;
    po.title = "probe loss (common to both)";
    po.x_label = "wall seconds";
    po.y_label = "probe loss";
    po.log_x = po.log_y = true;
    po.width = 560;
    po.height = 340;
    SvgPlot plot(po);
    for (const SolverRun& r : runs) {
      if (!probed) break;
      PlotSeries s;
      s.name = kTitles.at(r.name);
      s.colour = kColours.at(r.name);
      s.markers = r.trajectory.loss.size() < 80;
      s.x = PlotTimes(r.trajectory.seconds, left_edge);
      s.y = r.trajectory.loss;
      plot.Add(std::move(s));
    }
    if (adam_final_loss) {
      PlotSeries level;
      level.name = "Adam's final loss";
      level.colour = "#888888";
      level.dashed = true;
      level.x = {left_edge, adam->trajectory.seconds.back()};
      level.y = {*adam_final_loss, *adam_final_loss};
      plot.Add(std::move(level));
    }
    body << plot.Render();
    PlotOptions own = po;
    own.title = "each solver's own loss (not comparable)";
    own.y_label = "loss as logged";
    own.width = 460;
    SvgPlot own_plot(own);
    for (const SolverRun& r : runs) {
      PlotSeries s;
      s.name = kTitles.at(r.name);
      s.colour = kColours.at(r.name);
      for (const HistoryRow& row : r.run.history) {
        s.x.push_back(std::max(row.seconds, left_edge));
        s.y.push_back(row.loss);
      }
      own_plot.Add(std::move(s));
    }
    body << own_plot.Render() << "</div>\n";
  }
  if (!levels.empty()) {
    std::vector<std::vector<std::string>> rows = {{"probe loss", "Adam (s)", "LM (s)", "Adam / LM"}};
    auto add_row = [&](const std::string& label, double level) {
      const auto a = adam ? TimeToLoss(adam->trajectory, level) : std::nullopt;
      const auto l = lm ? TimeToLoss(lm->trajectory, level) : std::nullopt;
      rows.push_back({label, a ? ShortNumber(*a) : "not reached", l ? ShortNumber(*l) : "not reached",
                      a && l && *l > 0.0 ? ShortNumber(*a / *l) : "-"});
    };
    for (double level : levels) add_row(ShortNumber(level), level);
    if (adam_final_loss) add_row(ShortNumber(*adam_final_loss) + " (Adam's final)", *adam_final_loss);
    body << "<h3>Time to reach a loss</h3>\n" << HtmlTable(rows);
  }

  body << "<h2>Parameters</h2>\n";
  {
    std::vector<std::string> header = {"parameter", "unit", "bounds", "truth", "initial"};
    for (const SolverRun& r : runs) {
      for (const char* c : {" estimate", " |error| / range", " std. dev."}) header.push_back(kTitles.at(r.name) + c);
    }
    std::vector<std::vector<std::string>> rows = {header};
    for (int i = 0; i < kNumFurParams; ++i) {
      const std::string name(kFurParamNames[i]);
      std::vector<std::string> row = {name, std::string(kFurParamUnits[i]),
                                      ShortNumber(kFurParamBounds[i].lower) + " .. " +
                                          ShortNumber(kFurParamBounds[i].upper),
                                      truth ? ShortNumber((*truth)[i]) : "-",
                                      runs.empty() ? "-" : Cell(runs.front().run.result["init"][name])};
      for (const SolverRun& r : runs) {
        row.push_back(Cell(r.run.result["params"][name]));
        row.push_back(Cell(j["solvers"][r.name]["relative_errors"].is_object()
                               ? j["solvers"][r.name]["relative_errors"][name]
                               : json(nullptr)));
        row.push_back(Cell(r.run.result["uncertainty"][name]));
      }
      rows.push_back(row);
    }
    body << HtmlTable(rows);
    std::vector<std::vector<std::string>> summary = {{"", "image_rel_mse", "initial image_rel_mse", "parameter RMS error / range",
                                                      "wall seconds", "iterations", "final probe loss", "interrupted"}};
    for (const SolverRun& r : runs) {
      const json& s = j["solvers"][r.name];
      summary.push_back({kTitles.at(r.name), Cell(s["image_rel_mse"]), Cell(s["init_image_rel_mse"]),
                         Cell(s["param_rms_error"]), Cell(s["wall_seconds"]), Cell(s["iterations"]),
                         Cell(s["final_loss"]), s["interrupted"].get<bool>() ? "yes" : "no"});
    }
    body << HtmlTable(summary);
  }
  if (!runs.empty()) {
    body << "<h3>Trajectories of the free parameters (truth dashed)</h3>\n" << ParameterPlots(runs, truth, left_edge, false);
    if (truth) body << "<h3>Errors against time</h3>\n" << ParameterPlots(runs, truth, left_edge, true);
  }
  body << ImageGrid(out, runs);

  body << "<h2>Reproduce</h2>\n";
  std::string lines = commands["compare"] + "\n\n# the two runs it made:\n";
  for (const SolverRun& r : runs) lines += commands[r.name] + "\n";
  body << HtmlPre(lines);
  body << "<h2>Settings</h2>\n";
  if (!runs.empty()) {
    // What the estimator decided to simulate (the same for both runs: it
    // depends on the scene and the initial values), with each effect's share
    // of the estimate's image energy.
    const json& first = runs.front().run.result;
    body << "<p>Effects simulated (" << runs.front().name << "/result.json <code>effects</code>"
         << "; not estimated since no simulated effect shows them: "
         << XmlEscape(first.value("frozen_by_effects", json::array()).dump()) << "):</p>\n"
         << HtmlPre(first.value("effects", json(nullptr)).dump(2));
    for (const SolverRun& r : runs) {
      body << "<p>" << kTitles.at(r.name) << " (" << r.name << "/result.json <code>settings</code>):</p>\n"
           << HtmlPre(r.run.result["settings"].dump(2));
    }
  }
  body << "<p>Numbers: <a href=\"compare.json\">compare.json</a>";
  for (const SolverRun& r : runs) {
    body << ", <a href=\"" << r.name << "/result.json\">" << r.name << "/result.json</a>, <a href=\"" << r.name
         << "/history.csv\">" << r.name << "/history.csv</a>";
  }
  body << ".</p>\n";

  WriteFileAtomically((out / "compare.json").string(), j.dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), HtmlPage("hairceres compare", body.str()));
  std::fprintf(stderr, "compare: lm_speedup_at_adam_final_loss %s%s; wrote %s\n",
               speedup ? ShortNumber(*speedup).c_str() : "null", interrupted ? " (interrupted)" : "",
               (out / "report.html").string().c_str());
  return interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
