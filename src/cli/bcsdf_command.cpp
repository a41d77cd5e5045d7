// `hairceres bcsdf`: one BCSDF evaluation (value, lobes, gradient) or a batch,
// and the azimuthal polar plot of the lobes.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <vector>

#include <CLI/CLI.hpp>
#include <ceres/jet.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "solve/input_error.h"
#include "solve/output_files.h"
#include "cost/parameter_block.h"
#include "render/atomic_file.h"
#include "render/bcsdf.h"
#include "render/medulla_profiles.h"

namespace hairceres {
namespace {

using GradJet = ceres::Jet<double, kNumFurParams>;

struct QueryDeg {
  double theta_i, theta_o, phi, h;
};

void ValidateQuery(const QueryDeg& q, const std::string& where) {
  const auto check = [&](double x, const char* name, double lo, double hi) {
    if (!std::isfinite(x)) throw InputError(where + std::string(name) + " is not finite");
    if (x < lo || x > hi) {
      std::ostringstream msg;
      msg << std::setprecision(12) << where << name << " = " << x << " is outside [" << lo << ", " << hi << "]";
      throw InputError(msg.str());
    }
  };
  check(q.theta_i, "theta_i", -90.0, 90.0);
  check(q.theta_o, "theta_o", -90.0, 90.0);
  check(q.phi, "phi", -1e6, 1e6);
  check(q.h, "h", -1.0, 1.0);
}

BcsdfQuery ToRadians(const QueryDeg& q) {
  return {q.theta_i * kDegToRad, q.theta_o * kDegToRad, q.phi * kDegToRad, q.h};
}

std::shared_ptr<const MedullaProfiles> DefaultProfiles() {
  return MedullaProfiles::LoadOrBuild(MedullaSettings{}, DefaultMedullaRange());
}

// Value, lobes and the gradient in each parameter's own unit (per degree for
// the angles, since FurParams holds degrees).
nlohmann::json EvaluateToJson(const FurParams<double>& p, const QueryDeg& qd,
                              const BcsdfConfig& config) {
  FurParams<GradJet> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = GradJet(p[i], i);
  const BcsdfValue<GradJet> v = EvaluateBcsdf(pj, ToRadians(qd), config);
  nlohmann::json out;
  out["value"] = v.total.a;
  nlohmann::json lobes = nlohmann::json::object();
  for (int k = 0; k < kNumLobes; ++k) lobes[std::string(kLobeNames[k])] = v.lobes[k].a;
  out["lobes"] = lobes;
  nlohmann::json grad = nlohmann::json::object();
  for (int i = 0; i < kNumFurParams; ++i) grad[std::string(kFurParamNames[i])] = v.total.v[i];
  out["gradient"] = grad;
  return out;
}

double JsonNumber(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.contains(key)) throw InputError(where + "missing '" + key + "'");
  if (!j[key].is_number()) throw InputError(where + "'" + key + "' is not a number");
  return j[key].get<double>();
}

int RunBatch(const std::string& path, const BcsdfConfig& config) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a folder, not a batch file");
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open batch file");
  std::vector<std::string> results;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(where + "malformed JSON");
    }
    if (!j.is_object()) throw InputError(where + "a query must be a JSON object");
    for (const auto& [key, value] : j.items()) {
      if (key != "params" && key != "theta_i" && key != "theta_o" && key != "phi" && key != "h") {
        throw InputError(where + "unknown key '" + key + "'");
      }
    }
    if (!j.contains("params")) throw InputError(where + "missing 'params'");
    const FurParams<double> p = FurParamsFromJson(j["params"], where.substr(0, where.size() - 2));
    const QueryDeg q{JsonNumber(j, "theta_i", where), JsonNumber(j, "theta_o", where),
                     JsonNumber(j, "phi", where), JsonNumber(j, "h", where)};
    ValidateQuery(q, where);
    results.push_back(EvaluateToJson(p, q, config).dump());
  }
  if (in.bad()) throw InputError(path + ": read error");
  for (const std::string& r : results) std::cout << r << "\n";
  return 0;
}

void CheckPlotPath(const std::string& png_path) {
  if (std::filesystem::path(png_path).extension() != ".png") {
    throw InputError(png_path + ": the plot must be a .png file");
  }
  CheckOutputPath(png_path);
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char ch : s) {
    if (ch == '\'') out += "''";
    else out += ch;
  }
  return out + "'";
}

// Polar plot of each lobe and the sum against phi at fixed theta_i, theta_o;
// at the given h, or averaged over h (the far field) when h is not given.
void PlotLobes(const FurParams<double>& p, const QueryDeg& q, bool has_h,
               const BcsdfConfig& config, const std::string& png_path) {
  // gnuplot reads the curves from a scratch file (never committed, removed on
  // return) and draws into the PNG's temporary name.
  const AtomicFile data(png_path + ".dat");
  AtomicFile png(png_path);
  {
    std::ofstream out(data.temp_path());
    if (!out) throw InputError(png_path + ": cannot write in its folder");
    constexpr int kPhiSteps = 720;
    constexpr int kHSteps = 64;
    for (int k = 0; k <= kPhiSteps; ++k) {
      const double phi_deg = -180.0 + 360.0 * k / kPhiSteps;
      std::array<double, kNumLobes + 1> acc{};
      const int nh = has_h ? 1 : kHSteps;
      for (int j = 0; j < nh; ++j) {
        const double h = has_h ? q.h : -1.0 + (j + 0.5) * 2.0 / kHSteps;
        const BcsdfValue<double> v =
            EvaluateBcsdf(p, ToRadians({q.theta_i, q.theta_o, phi_deg, h}), config);
        for (int l = 0; l < kNumLobes; ++l) acc[l] += v.lobes[l] / nh;
        acc[kNumLobes] += v.total / nh;
      }
      out << phi_deg;
      for (double a : acc) out << " " << a;
      out << "\n";
    }
  }
  char title[160];
  if (has_h) {
    std::snprintf(title, sizeof(title), "fur BCSDF lobes vs phi: theta_i = %.1f, theta_o = %.1f deg, h = %.3f",
                  q.theta_i, q.theta_o, q.h);
  } else {
    std::snprintf(title, sizeof(title),
                  "fur BCSDF lobes vs phi: theta_i = %.1f, theta_o = %.1f deg, averaged over h", q.theta_i,
                  q.theta_o);
  }
  std::ostringstream script;
  script << "set terminal pngcairo size 900,900 font ',11'\nset termoption noenhanced\n"
         << "set output " << Quote(png.temp_path()) << "\n"
         << "set polar\nset angles degrees\nset grid polar 30\nset size square\n"
         << "unset xtics\nunset ytics\nset border 0\nset key outside bottom center horizontal\n"
         << "set title " << Quote(title) << "\n"
         << "plot ";
  const char* colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b"};
  for (int l = 0; l < kNumLobes; ++l) {
    script << Quote(data.temp_path()) << " using 1:" << (l + 2) << " with lines lw 2 lc rgb '"
           << colors[l] << "' title '" << kLobeNames[l] << "', ";
  }
  script << Quote(data.temp_path()) << " using 1:" << (kNumLobes + 2)
         << " with lines lw 3 dt 2 lc rgb 'black' title 'sum'\n";
  FILE* gp = popen("gnuplot 2>&1", "w");
  if (!gp) throw std::runtime_error("cannot run gnuplot (install gnuplot-nox)");
  fputs(script.str().c_str(), gp);
  const int status = pclose(gp);
  if (status != 0 || !std::filesystem::exists(png.temp_path())) {
    throw std::runtime_error("gnuplot failed to draw " + png_path + " (is gnuplot-nox installed?)");
  }
  if (const std::error_code ec = png.Commit()) throw InputError(png_path + ": cannot write: " + ec.message());
}

}  // namespace

void AddBcsdfCommand(CLI::App& app, BcsdfCommandOptions* o) {
  CLI::App* cmd = app.add_subcommand("bcsdf", "Evaluate the fur BCSDF, its lobes and gradient");
  cmd->add_option("--params", o->params_path, "Parameter file (JSON, the ten names)");
  cmd->add_option("--theta-i", o->theta_i_deg, "theta_i, degrees")->each([o](const std::string&) {
    o->has_theta_i = true;
  });
  cmd->add_option("--theta-o", o->theta_o_deg, "theta_o, degrees")->each([o](const std::string&) {
    o->has_theta_o = true;
  });
  cmd->add_option("--phi", o->phi_deg, "phi = phi_o - phi_i, degrees")
      ->each([o](const std::string&) { o->has_phi = true; });
  cmd->add_option("--h", o->h, "offset across the fiber, [-1, 1]")->each([o](const std::string&) {
    o->has_h = true;
  });
  cmd->add_option("--batch", o->batch_path, "One JSON query per line; one result per line");
  cmd->add_option("--plot", o->plot_path, "Draw the lobes as an azimuthal polar plot (PNG)");
}

int RunBcsdfCommand(const BcsdfCommandOptions& o) {
  if (!o.batch_path.empty()) {
    if (!o.params_path.empty() || o.has_theta_i || o.has_theta_o || o.has_phi || o.has_h) {
      throw InputError("bcsdf: --batch takes its parameters and angles from the file");
    }
    const auto profiles = DefaultProfiles();
    return RunBatch(o.batch_path, BcsdfConfig{profiles.get(), kAllLobes});
  }
  if (o.params_path.empty()) throw InputError("bcsdf: --params is required (or --batch)");
  if (!o.plot_path.empty()) CheckPlotPath(o.plot_path);
  const FurParams<double> p = LoadFurParams(o.params_path);
  const bool need_phi = o.plot_path.empty();
  if (!o.has_theta_i || !o.has_theta_o || (need_phi && !o.has_phi) ||
      (need_phi && !o.has_h)) {
    throw InputError(
        "bcsdf: give --theta-i, --theta-o, --phi and --h (with --plot, phi and h are optional)");
  }
  const QueryDeg q{o.theta_i_deg, o.theta_o_deg, o.phi_deg, o.has_h ? o.h : 0.0};
  ValidateQuery(q, "bcsdf: ");
  const auto profiles = DefaultProfiles();
  const BcsdfConfig config{profiles.get(), kAllLobes};
  if (!o.plot_path.empty()) {
    PlotLobes(p, q, o.has_h, config, o.plot_path);
    if (!o.has_phi) return 0;
  }
  std::cout << EvaluateToJson(p, q, config).dump() << "\n";
  return 0;
}

}  // namespace hairceres
