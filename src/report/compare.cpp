#include "report/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "render/colour_map.h"
#include "report/html.h"
#include "report/speedup.h"
#include "report/svg_plot.h"
#include "report/trajectory.h"
#include "solve/estimate.h"
#include "solve/interrupt.h"
#include "solve/memory_budget.h"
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
  MeasuredTrajectory loss, param_error;  // against time (param_error: with a truth)
};

// One seed's runs, in <out>/<folder> ("" for a single seed, "seed<N>/" else).
struct SeedRuns {
  uint64_t seed = 0;
  std::string folder;
  std::vector<SolverRun> runs;

  const SolverRun* Find(const std::string& name) const {
    for (const SolverRun& r : runs) {
      if (r.name == name) return &r;
    }
    return nullptr;
  }
  bool complete() const { return Find("lm") && Find("adam"); }
};

struct Level {
  double loss;
  std::string label;  // "0.2 x initial", "2 x truth"
};

struct Comparison {
  std::vector<SeedRuns> seeds;
  std::string command;
  bool interrupted = false, probed = false;
  std::optional<FurParams<double>> truth;
  std::optional<double> initial_loss, truth_loss;  // the probe at the start and at the truth
  std::vector<Level> levels;
  std::vector<Speedup> speedups;  // one per level, over the seeds whose both runs finished
  std::optional<Speedup> headline, headline_param;
  // The first seed's speed-up at its own Adam's final loss (fragile: it
  // depends on where that one run happens to end).
  std::optional<double> adam_final_loss, adam_time, lm_time, speedup;

  const SeedRuns* first() const { return seeds.empty() || seeds.front().runs.empty() ? nullptr : &seeds.front(); }
};

json OptionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string Cell(const std::optional<double>& v) { return v ? ShortNumber(*v) : "-"; }

// Times for a log axis: the initial values (0 s) drawn at the left edge.
std::vector<double> PlotTimes(const std::vector<double>& seconds, double left_edge) {
  std::vector<double> t = seconds;
  for (double& s : t) s = std::max(s, left_edge);
  return t;
}

std::string SeedFolder(const CompareOptions& o, uint64_t seed) {
  return o.seeds.size() > 1 ? "seed" + std::to_string(seed) + "/" : "";
}

EstimateOptions RunOptions(const CompareOptions& o, uint64_t seed, Solver solver, bool first) {
  EstimateOptions eo = o.estimate;
  if (!o.eval_spp_given) eo.evaluation.eval_spp = o.default_eval_spp;
  eo.seed = seed;
  eo.solver = solver;
  eo.out_dir = (fs::path(o.out_dir) / (SeedFolder(o, seed) + std::string(SolverName(solver)))).string();
  eo.time_budget = o.time_budget;
  eo.evaluation.render_initial = first;  // the same render for every run: once
  return eo;
}

std::string RunCommand(const CompareOptions& o, const EstimateOptions& eo) {
  std::vector<std::string> words = {"hairceres", "--solver", std::string(SolverName(eo.solver))};
  words.insert(words.end(), o.run_arguments.begin(), o.run_arguments.end());
  if (!o.eval_spp_given) {
    words.push_back("--eval-spp");
    words.push_back(std::to_string(eo.evaluation.eval_spp));
  }
  for (const std::string& w : {std::string("--seed"), std::to_string(eo.seed), std::string("--out"), eo.out_dir,
                               std::string("--time-budget"), ShortNumber(o.time_budget)}) {
    words.push_back(w);
  }
  return ShellCommand(words);
}

// Runs (or with --report-only loads) each solver on each seed; a Ctrl-C ends
// the comparison with what finished.
void RunSolvers(const CompareOptions& o, const Experiment& e, Comparison* c) {
  for (uint64_t seed : o.seeds) {
    c->seeds.push_back({seed, SeedFolder(o, seed), {}});
    for (Solver solver : kSolvers) {
      if (Interrupted()) c->interrupted = true;
      if (c->interrupted) return;
      const bool first = c->seeds.size() == 1 && c->seeds.front().runs.empty();
      const EstimateOptions eo = RunOptions(o, seed, solver, first);
      SolverRun r{std::string(SolverName(solver)), {}, {}, RunCommand(o, eo), {}, {}};
      if (!o.report_only) {
        std::fprintf(stderr, "compare: %s\n", r.command.c_str());
        CreateOutputFolder(eo.out_dir);
        r.run = Estimate(e, eo);
        if (r.run.interrupted) c->interrupted = true;
      } else {
        r.run = ReadRunRecord(eo.out_dir);
      }
      c->seeds.back().runs.push_back(std::move(r));
    }
  }
}

// The common loss at the start, the truth and the thinned trajectories, off the clock.
void ProbeTrajectories(const CompareOptions& o, const Experiment& e, Comparison* c) {
  // The truth's exposure is not known where the exposure is fitted.
  const bool truth_probed = c->truth && !e.FitsExposure();
  std::vector<Solution> points = {{e.init, e.StartExposures()}};
  if (truth_probed) points.push_back({*c->truth, e.StartExposures()});
  for (SeedRuns& s : c->seeds) {
    for (SolverRun& r : s.runs) {
      r.trajectory = Thinned(TrajectoryOf(r.run), o.probe_points);
      const std::vector<Solution> own = r.trajectory.Points();
      points.insert(points.end(), own.begin(), own.end());
    }
  }
  std::fprintf(stderr, "compare: probing %zu estimates (%d pixels, 2 x %d paths each)\n", points.size(),
               o.probe.pixels, o.probe.spp);
  try {
    const std::vector<double> losses = ProbeLosses(e, points, o.probe);
    size_t next = 0;
    c->initial_loss = losses[next++];
    if (truth_probed) c->truth_loss = losses[next++];
    for (SeedRuns& s : c->seeds) {
      for (SolverRun& r : s.runs) {
        r.trajectory.loss.assign(losses.begin() + next, losses.begin() + next + r.trajectory.params.size());
        next += r.trajectory.params.size();
        r.loss = LossOf(r.trajectory);
      }
    }
    c->probed = true;
  } catch (const Interruption&) {
    c->interrupted = true;
  }
}

// The loss levels: 1-2-5 fractions of the initial loss down to the lowest
// reached (the probe's noise makes finer ones meaningless), and 2 and 4 times
// the loss at the truth (the target's own noise sets that floor).
std::vector<Level> LossLevels(const Comparison& c) {
  std::vector<Level> levels;
  if (!c.probed || !c.initial_loss || *c.initial_loss <= 0.0) return levels;
  double lowest = std::numeric_limits<double>::infinity();
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) {
      for (double l : r.trajectory.loss) lowest = std::min(lowest, l);
    }
  }
  for (int e = 0; e < 2; ++e) {
    for (double m : {0.5, 0.2, 0.1}) {
      const double f = m * std::pow(10.0, -e);
      if (*c.initial_loss * f >= lowest) levels.push_back({*c.initial_loss * f, ShortNumber(f) + " x initial"});
    }
  }
  if (c.truth_loss && *c.truth_loss > 0.0) {
    for (double m : {4.0, 2.0}) {
      if (m * *c.truth_loss < *c.initial_loss) levels.push_back({m * *c.truth_loss, ShortNumber(m) + " x truth"});
    }
  }
  std::sort(levels.begin(), levels.end(), [](const Level& a, const Level& b) { return a.loss > b.loss; });
  return levels;
}

// The speed-up at `level` of the measure `of` over the seeds whose both runs finished.
Speedup SpeedupOver(const CompareOptions& o, const Comparison& c, double level,
                    MeasuredTrajectory SolverRun::*of) {
  std::vector<uint64_t> seeds;
  std::vector<MeasuredTrajectory> adam, lm;
  for (const SeedRuns& s : c.seeds) {
    if (!s.complete()) continue;
    seeds.push_back(s.seed);
    adam.push_back(s.Find("adam")->*of);
    lm.push_back(s.Find("lm")->*of);
  }
  return SpeedupAt(level, seeds, adam, lm, o.time_budget);
}

// The median over the finished seeds of Adam's final value of a measure.
std::optional<double> MedianAdamFinal(const Comparison& c, MeasuredTrajectory SolverRun::*of) {
  std::vector<double> finals;
  for (const SeedRuns& s : c.seeds) {
    if (s.complete() && !(s.Find("adam")->*of).value.empty()) finals.push_back((s.Find("adam")->*of).value.back());
  }
  return Median(finals);
}

void Summarise(const CompareOptions& o, Comparison* c) {
  if (c->truth) {
    for (SeedRuns& s : c->seeds) {
      for (SolverRun& r : s.runs) {
        Trajectory t = r.trajectory.params.empty() ? Thinned(TrajectoryOf(r.run), o.probe_points) : r.trajectory;
        r.param_error = ParamErrorOf(t, *c->truth, r.run.NotEstimated());
      }
    }
    if (const auto level = MedianAdamFinal(*c, &SolverRun::param_error)) {
      c->headline_param = SpeedupOver(o, *c, *level, &SolverRun::param_error);
    }
  }
  if (!c->probed) return;
  c->levels = LossLevels(*c);
  for (const Level& level : c->levels) c->speedups.push_back(SpeedupOver(o, *c, level.loss, &SolverRun::loss));
  if (const auto level = MedianAdamFinal(*c, &SolverRun::loss)) c->headline = SpeedupOver(o, *c, *level, &SolverRun::loss);
  const SeedRuns* first = c->first();
  if (first && first->complete()) {
    c->adam_final_loss = first->Find("adam")->trajectory.loss.back();
    c->adam_time = TimeToReach(first->Find("adam")->loss, *c->adam_final_loss);
    c->lm_time = TimeToReach(first->Find("lm")->loss, *c->adam_final_loss);
    if (c->adam_time && c->lm_time && *c->lm_time > 0.0) c->speedup = *c->adam_time / *c->lm_time;
  }
}

json SpeedupJson(const Speedup& s) {
  json per_seed = json::array();
  for (const SeedSpeedup& one : s.per_seed) {
    per_seed.push_back({{"seed", one.seed},
                        {"adam_seconds", OptionalJson(one.adam_seconds)},
                        {"lm_seconds", OptionalJson(one.lm_seconds)},
                        {"speedup", OptionalJson(one.speedup)},
                        {"lower_bound", one.lower_bound}});
  }
  return {{"level", s.level}, {"median", OptionalJson(s.median)}, {"lower_bound", s.lower_bound},
          {"at_start", s.at_start}, {"per_seed", per_seed}};
}

json SolverJson(const Comparison& c, const SeedRuns& seed, const SolverRun& r) {
  const RunRecord& res = r.run;
  json s;
  s["result"] = seed.folder + r.name + "/result.json";
  s["history"] = seed.folder + r.name + "/history.csv";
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
  s["init_image_rel_mse"] = OptionalJson(c.first()->runs.front().run.init_image_rel_mse);
  s["wall_seconds"] = res.wall_seconds;
  s["iterations"] = res.iterations;
  s["interrupted"] = res.interrupted;
  s["final_loss"] = c.probed ? json(r.trajectory.loss.back()) : json(nullptr);
  s["initial_loss"] = c.probed ? json(r.trajectory.loss.front()) : json(nullptr);
  s["time_to_loss"] = json::array();
  for (const Level& level : c.levels) {
    s["time_to_loss"].push_back({{"loss", level.loss}, {"seconds", OptionalJson(TimeToReach(r.loss, level.loss))}});
  }
  s["trajectory"] = {{"seconds", r.trajectory.seconds}, {"loss", r.trajectory.loss},
                     {"param_rms_error", r.param_error.value}};
  return s;
}

json CompareJson(const CompareOptions& o, const Comparison& c) {
  json j;
  j["scene"] = c.first() ? json(c.first()->runs.front().run.scene()) : json(nullptr);
  j["seed"] = o.seeds.front();
  j["seeds"] = o.seeds;
  j["time_budget"] = o.time_budget;
  j["interrupted"] = c.interrupted;
  j["probe"] = {{"pixels", o.probe.pixels},
                {"spp", o.probe.spp},
                {"seed", o.probe.seed},
                {"measured", c.probed},
                {"initial_loss", OptionalJson(c.initial_loss)},
                {"truth_loss", OptionalJson(c.truth_loss)},
                {"loss", "pool/all pixels * mean_j (t_j - I1_j)(t_j - I2_j) / (t_j^2 + 0.01) over a fixed uniform "
                         "pixel sample with two path sets traced at each estimate with the same seeds: "
                         "image_rel_mse without render noise"}};
  j["loss_levels"] = json::array();
  j["speedups"] = json::array();
  for (size_t k = 0; k < c.levels.size(); ++k) {
    j["loss_levels"].push_back(c.levels[k].loss);
    json s = SpeedupJson(c.speedups[k]);
    s["label"] = c.levels[k].label;
    j["speedups"].push_back(s);
  }
  j["lm_speedup"] = c.headline ? SpeedupJson(*c.headline) : json(nullptr);
  j["lm_speedup_param_error"] = c.headline_param ? SpeedupJson(*c.headline_param) : json(nullptr);
  j["runs"] = json::array();
  for (const SeedRuns& s : c.seeds) {
    json solvers = json::object();
    for (const SolverRun& r : s.runs) solvers[r.name] = SolverJson(c, s, r);
    j["runs"].push_back({{"seed", s.seed}, {"solvers", solvers}});
  }
  j["solvers"] = j["runs"].empty() ? json::object() : j["runs"][0]["solvers"];
  j["adam_final_loss"] = OptionalJson(c.adam_final_loss);
  j["adam_time_to_final_loss"] = OptionalJson(c.adam_time);
  j["lm_time_to_adam_final_loss"] = OptionalJson(c.lm_time);
  j["lm_speedup_at_adam_final_loss"] = OptionalJson(c.speedup);
  j["commands"] = {{"compare", c.command}};
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) j["commands"][s.folder + r.name] = r.command;
  }
  return j;
}

// "25.3", "> 25.3" (a lower bound), "-".
std::string SpeedupCell(const std::optional<double>& x, bool lower_bound) {
  return x ? (lower_bound ? "&ge; " : "") + ShortNumber(*x) : "-";
}

std::string HeadlineSentence(const Speedup& s, const std::string& measure, int seeds) {
  std::string html = "<p><strong>LM reaches a " + measure + " of " + ShortNumber(s.level) + " (the median over " +
                     std::to_string(seeds) + " seed(s) of Adam's final one) " +
                     SpeedupCell(s.median, s.lower_bound) + " times sooner than Adam</strong> (median over seeds";
  if (s.lower_bound) html += "; a lower bound: where Adam never got there, its budget counts as its time";
  html += "; per seed:";
  for (const SeedSpeedup& one : s.per_seed) {
    html += " " + std::to_string(one.seed) + ": " + SpeedupCell(one.speedup, one.lower_bound);
  }
  return html + ").</p>\n";
}

std::string IntroSection(const CompareOptions& o, const Comparison& c) {
  std::ostringstream body;
  std::string seeds;
  for (uint64_t s : o.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
  body << "<h1>Adam against LM</h1>\n<p>Scene <code>"
       << XmlEscape(c.first() ? c.first()->runs.front().run.scene() : "-") << "</code>, seed(s) " << seeds
       << ", Adam for " << ShortNumber(o.time_budget) << " s, LM to its stopping rule."
       << (c.interrupted ? " <strong>Interrupted</strong>: what finished is shown." : "") << "</p>\n";
  // A headline at a level the start is already at (Adam ended no better
  // than where it began) has no time to compare.
  const auto headline = [&](const std::optional<Speedup>& h, const std::string& measure) {
    if (!h) return;
    if (h->at_start) {
      body << "<p><strong>Adam's median final " << measure << " (" << ShortNumber(h->level)
           << ") is no lower than the start's</strong>: there is no time to compare at it.</p>\n";
    } else {
      body << HeadlineSentence(*h, measure, int(h->per_seed.size()));
    }
  };
  headline(c.headline, "probe loss");
  headline(c.headline_param, "parameter RMS error");
  if (c.speedup) {
    body << "<p>On seed " << o.seeds.front() << " alone, at that run's own final Adam loss ("
         << ShortNumber(*c.adam_final_loss) << ", first reached after " << ShortNumber(*c.adam_time) << " s; LM after "
         << ShortNumber(*c.lm_time) << " s): lm_speedup_at_adam_final_loss = " << ShortNumber(*c.speedup)
         << ". That figure depends on where one Adam run happens to end; the medians above do not.</p>\n";
  }
  body << "<p>The loss in these plots is one <em>probe</em> for both solvers, measured after the runs: "
       << o.probe.pixels << " pixels drawn once, uniformly from those the groom covers, each with two "
       << "independent sets of " << o.probe.spp << " paths traced at every estimate with the same seeds; "
       << "the mean of (t - I1)(t - I2) / (t^2 + 0.01) times the covered fraction of the image estimates "
       << "image_rel_mse without the noise of the render itself (its own noise: about 0.0015 on the default "
       << "experiment with 2048 pixels and 256 paths)"
       << (c.truth_loss ? "; at the truth it is " + ShortNumber(*c.truth_loss) + " (the target's own noise)" : "")
       << ". The solvers' own losses use other pixels and samples and are not comparable.</p>\n";
  return body.str();
}

// Half the first logged time: where the initial values sit on a log axis.
double LeftEdge(const Comparison& c) {
  double first = std::numeric_limits<double>::infinity();
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) {
      for (const HistoryRow& row : r.run.history) {
        if (row.seconds > 0.0) first = std::min(first, row.seconds);
      }
    }
  }
  return std::isfinite(first) ? first / 2.0 : 0.1;
}

PlotSeries Series(const std::string& solver) {
  PlotSeries s;
  s.name = kTitles.at(solver);
  s.colour = kColours.at(solver);
  return s;
}

// A measure against wall time, log-log.
PlotOptions MeasurePlotOptions(const std::string& title, const std::string& y_label, int width) {
  PlotOptions po;
  po.title = title;
  po.x_label = "wall seconds";
  po.y_label = y_label;
  po.log_x = po.log_y = true;
  po.width = width;
  po.height = 340;
  return po;
}

// Every seed's trajectory of a measure (thin), and with several seeds each
// solver's median over them (thick).
std::string MeasurePlot(const Comparison& c, MeasuredTrajectory SolverRun::*of, const PlotOptions& po,
                        double left_edge, const std::optional<double>& level) {
  SvgPlot plot(po);
  const bool several = c.seeds.size() > 1;
  double t_max = left_edge;
  for (const char* solver : {"lm", "adam"}) {
    std::vector<MeasuredTrajectory> all;
    for (const SeedRuns& s : c.seeds) {
      const SolverRun* r = s.Find(solver);
      if (!r || (r->*of).value.empty()) continue;
      PlotSeries line = Series(solver);
      if (several) {
        line.name.clear();  // the medians carry the legend
        line.stroke_width = 0.8;
      }
      line.markers = !several && (r->*of).value.size() < 80;
      line.x = PlotTimes((r->*of).seconds, left_edge);
      line.y = (r->*of).value;
      t_max = std::max(t_max, (r->*of).seconds.back());
      plot.Add(std::move(line));
      all.push_back(r->*of);
    }
    if (!several || all.empty()) continue;
    PlotSeries median = Series(solver);
    median.name += ", median";
    median.stroke_width = 3.0;
    for (double f = 0.0; f <= 1.0 + 1e-9; f += 1.0 / 200) median.x.push_back(left_edge * std::pow(t_max / left_edge, f));
    median.y = MedianTrajectory(all, median.x);
    plot.Add(std::move(median));
  }
  if (level) {
    PlotSeries line;
    line.name = "level of the headline";
    line.colour = "#888888";
    line.dashed = true;
    line.x = {left_edge, t_max};
    line.y = {*level, *level};
    plot.Add(std::move(line));
  }
  return plot.Render();
}

std::string ProbeLossPlot(const Comparison& c, double left_edge) {
  return MeasurePlot(c, &SolverRun::loss, MeasurePlotOptions("probe loss (common to both)", "probe loss", 560),
                     left_edge, c.headline ? std::optional<double>(c.headline->level) : std::nullopt);
}

std::string SpeedupTable(const Comparison& c) {
  if (c.levels.empty()) return "";
  std::vector<std::vector<std::string>> rows = {
      {"probe loss", "level", "Adam (s, median)", "LM (s, median)", "speed-up (median)", "per seed: Adam / LM s"}};
  for (size_t k = 0; k < c.levels.size(); ++k) {
    const Speedup& s = c.speedups[k];
    std::vector<double> adam, lm;
    std::string per_seed;
    for (const SeedSpeedup& one : s.per_seed) {
      if (one.adam_seconds) adam.push_back(*one.adam_seconds);
      if (one.lm_seconds) lm.push_back(*one.lm_seconds);
      per_seed += (per_seed.empty() ? "" : "; ") + std::to_string(one.seed) + ": " +
                  (one.adam_seconds ? ShortNumber(*one.adam_seconds) : "not reached") + " / " +
                  (one.lm_seconds ? ShortNumber(*one.lm_seconds) : "not reached");
    }
    rows.push_back({ShortNumber(s.level), c.levels[k].label, Cell(Median(adam)), Cell(Median(lm)),
                    SpeedupCell(s.median, s.lower_bound), per_seed});
  }
  return "<h3>Time to reach a loss</h3>\n" + HtmlTable(rows) +
         "<p>Medians of the seconds over the seeds that got there; a speed-up marked &ge; counts Adam's budget "
         "where it never got there.</p>\n";
}

std::string ParameterTable(const Comparison& c) {
  const SeedRuns& seed = *c.first();
  std::vector<std::string> header = {"parameter", "unit", "bounds", "truth", "initial"};
  for (const SolverRun& r : seed.runs) {
    for (const char* col : {" estimate", " |error| / range", " std. dev."}) header.push_back(kTitles.at(r.name) + col);
  }
  std::vector<std::vector<std::string>> rows = {header};
  for (int i = 0; i < kNumFurParams; ++i) {
    const ParamBounds& b = kFurParamBounds[i];
    std::vector<std::string> row = {std::string(kFurParamNames[i]), std::string(kFurParamUnits[i]),
                                    ShortNumber(b.lower) + " .. " + ShortNumber(b.upper),
                                    c.truth ? ShortNumber((*c.truth)[i]) : "-", ShortNumber(seed.runs.front().run.init[i])};
    for (const SolverRun& r : seed.runs) {
      row.push_back(ShortNumber(r.run.params[i]));
      row.push_back(c.truth ? ShortNumber(std::abs(r.run.params[i] - (*c.truth)[i]) / b.range()) : "-");
      row.push_back(Cell(r.run.uncertainty[i]));
    }
    rows.push_back(row);
  }
  // Fitted exposures (a photo's scale), per view.
  const RunRecord& first = seed.runs.front().run;
  for (size_t v = 0; v < first.views.size(); ++v) {
    if (!first.exposure_fitted[v]) continue;
    std::vector<std::string> row = {"exposure (" + XmlEscape(first.views[v]) + ")", "", ShortNumber(kMinExposure) +
                                    " .. " + ShortNumber(kMaxExposure), "-", "fitted"};
    for (const SolverRun& r : seed.runs) {
      row.push_back(ShortNumber(r.run.exposure[v]));
      row.push_back("-");
      row.push_back(Cell(r.run.exposure_uncertainty[v]));
    }
    rows.push_back(row);
  }
  return HtmlTable(rows);
}

std::string SummaryTable(const Comparison& c) {
  std::vector<std::vector<std::string>> rows = {{"seed", "solver", "image_rel_mse", "initial image_rel_mse",
                                                 "parameter RMS error / range", "wall seconds", "iterations",
                                                 "final probe loss", "interrupted"}};
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) {
      rows.push_back({std::to_string(s.seed), kTitles.at(r.name), Cell(r.run.image_rel_mse),
                      Cell(c.first()->runs.front().run.init_image_rel_mse), Cell(r.run.ParamRmsError()),
                      ShortNumber(r.run.wall_seconds), std::to_string(r.run.iterations),
                      c.probed ? ShortNumber(r.trajectory.loss.back()) : "-", r.run.interrupted ? "yes" : "no"});
    }
  }
  return HtmlTable(rows);
}

// A plot per free parameter of the first seed's value (errors: |error| /
// range) against time.
std::string ParameterPlots(const Comparison& c, double left_edge, bool errors) {
  const SeedRuns& seed = *c.first();
  const std::vector<std::string> skip = seed.runs.front().run.NotEstimated();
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
    for (const SolverRun& r : seed.runs) {
      const Trajectory full = Thinned(TrajectoryOf(r.run), 400);  // a few hundred points suffice
      PlotSeries s = Series(r.name);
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
std::string ErrorMaps(const fs::path& out, const SeedRuns& seed, const fs::path& reference) {
  const fs::path target_exr = reference / "target.exr";
  if (!fs::exists(target_exr)) return "";
  const Image target = ReadLuminanceImage(target_exr.string(), 0, 0);
  std::vector<std::pair<std::string, std::vector<double>>> maps;
  auto add = [&](const std::string& name, const fs::path& exr) {
    if (!fs::exists(exr)) return;
    maps.push_back({name, RelativeErrorMap(ReadLuminanceImage(exr.string(), target.width, target.height), target)});
  };
  add("initial", reference / "initial.exr");
  for (const SolverRun& r : seed.runs) add(r.name, out / (seed.folder + r.name) / "estimate.exr");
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

// The first seed's images.
std::string ImageSection(const fs::path& out, const SeedRuns& seed) {
  std::string html = "<h2>Images (seed " + std::to_string(seed.seed) + ")</h2>\n<div>\n";
  const std::string first = seed.folder + seed.runs.front().name;
  const fs::path reference = out / first;
  if (!fs::exists(reference / "target.png")) {
    return html + "<p>No images: the runs were interrupted before writing them, or the scene has several "
                  "views (their images are in the run folders).</p></div>\n";
  }
  html += ImageFigure(first + "/target.png", "target");
  if (fs::exists(reference / "initial.png")) html += ImageFigure(first + "/initial.png", "initial values");
  for (const SolverRun& r : seed.runs) {
    if (fs::exists(out / (seed.folder + r.name) / "estimate.png")) {
      html += ImageFigure(seed.folder + r.name + "/estimate.png", kTitles.at(r.name) + " estimate");
    }
  }
  return html + "</div>\n" + ErrorMaps(out, seed, reference);
}

std::string ReproduceAndSettings(const Comparison& c) {
  std::string lines = c.command + "\n\n# the runs it made:\n";
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) lines += r.command + "\n";
  }
  std::string html = "<h2>Reproduce</h2>\n" + HtmlPre(lines) + "<h2>Settings</h2>\n";
  if (const SeedRuns* first = c.first()) {
    // What the estimator decided to simulate (the same for every run), with
    // each effect's share of the estimate's image energy.
    const RunRecord& run = first->runs.front().run;
    html += "<p>Effects simulated (" + first->folder + first->runs.front().name +
            "/result.json <code>effects</code>; not estimated since no simulated effect shows them: " +
            XmlEscape(json(run.frozen_by_effects).dump()) + "):</p>\n" + HtmlPre(run.effects.dump(2));
    for (const SolverRun& r : first->runs) {
      html += "<p>" + kTitles.at(r.name) + " (" + first->folder + r.name + "/result.json <code>settings</code>):</p>\n" +
              HtmlPre(RunRecordToJson(r.run)["settings"].dump(2));
    }
  }
  html += "<p>Numbers: <a href=\"compare.json\">compare.json</a>";
  for (const SeedRuns& s : c.seeds) {
    for (const SolverRun& r : s.runs) {
      const std::string f = s.folder + r.name;
      html += ", <a href=\"" + f + "/result.json\">" + f + "/result.json</a>, <a href=\"" + f + "/history.csv\">" + f +
              "/history.csv</a>";
    }
  }
  return html + ".</p>\n";
}

std::string ComparePage(const CompareOptions& o, const Comparison& c, const std::string& probe_plot) {
  const double left_edge = LeftEdge(c);
  std::ostringstream body;
  body << IntroSection(o, c) << "<h2>Loss against time</h2>\n<div class=\"plots\">\n" << probe_plot;
  if (c.truth) {
    body << MeasurePlot(c, &SolverRun::param_error,
                        MeasurePlotOptions("parameter RMS error", "RMS |error| / range", 460), left_edge,
                        c.headline_param ? std::optional<double>(c.headline_param->level) : std::nullopt);
  }
  body << "</div>\n" << SpeedupTable(c) << "<h2>Runs</h2>\n" << SummaryTable(c);
  if (const SeedRuns* first = c.first()) {
    body << "<h2>Parameters (seed " << first->seed << ")</h2>\n" << ParameterTable(c)
         << "<h3>Trajectories of the free parameters (truth dashed)</h3>\n" << ParameterPlots(c, left_edge, false);
    if (c.truth) body << "<h3>Errors against time</h3>\n" << ParameterPlots(c, left_edge, true);
    body << ImageSection(o.out_dir, *first);
  }
  body << ReproduceAndSettings(c);
  return HtmlPage("hairceres compare", body.str());
}

// Both runs, their final evaluations and the probe (or, with --report-only,
// the probe alone) against the memory the process may use. The seeds' runs
// follow one another, and a seed does not change what a run holds: the first
// seed's stand for all.
void CheckCompareMemory(const CompareOptions& o, const Experiment& e) {
  const MemoryModel m = ModelOf(e, o.estimate.experiment);
  MemoryEstimate estimate = ExperimentMemory(m, o.estimate.experiment);
  if (!o.report_only) {
    for (Solver solver : kSolvers) {
      AddEstimateMemory(m, RunOptions(o, o.seeds.front(), solver, solver == kSolvers[0]), &estimate);
    }
  }
  estimate.phases.push_back(ProbeMemory(m, o.probe));
  CheckMemory(estimate, AvailableMemory(o.estimate.experiment.memory_limit));
}

}  // namespace

int RunCompare(const CompareOptions& o) {
  CHECK(!o.seeds.empty());
  const fs::path out(o.out_dir);
  const bool out_existed = CreateOutputFolder(o.out_dir);
  CheckOutputPath((out / "compare.json").string());
  const InterruptHandler interrupt_handler;
  Comparison c;
  c.command = ShellCommand(o.command_words);
  const Experiment e = SetUpExperimentIn(o.estimate.experiment, o.out_dir, out_existed,
                                         [&](const Experiment& set_up) { CheckCompareMemory(o, set_up); });
  PrintExperiment(e);
  c.truth = e.truth;
  RunSolvers(o, e, &c);
  if (!c.interrupted && c.first()) ProbeTrajectories(o, e, &c);
  Summarise(o, &c);
  const std::string probe_plot = ProbeLossPlot(c, LeftEdge(c));
  WriteFileAtomically((out / "probe_loss.svg").string(), probe_plot);
  WriteFileAtomically((out / "compare.json").string(), CompareJson(o, c).dump(2) + "\n");
  WriteFileAtomically((out / "report.html").string(), ComparePage(o, c, probe_plot));
  std::fprintf(stderr, "compare: lm_speedup %s%s at probe loss %s over %zu seed(s)%s; wrote %s\n",
               c.headline ? Cell(c.headline->median).c_str() : "null",
               c.headline && c.headline->lower_bound ? " (a lower bound)" : "",
               c.headline ? ShortNumber(c.headline->level).c_str() : "-", c.seeds.size(),
               c.interrupted ? " (interrupted)" : "", (out / "report.html").string().c_str());
  return c.interrupted ? kInterruptedExitStatus : 0;
}

}  // namespace hairceres
