#include "solve/run_record.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "cost/parameter_block.h"
#include "solve/output_files.h"

namespace hairceres {
namespace {

using json = nlohmann::json;

json OptionalJson(const std::optional<double>& v) { return v && std::isfinite(*v) ? json(*v) : json(nullptr); }

std::optional<double> OptionalNumber(const json& j, const char* key) {
  return j.contains(key) && j[key].is_number() ? std::optional<double>(j[key].get<double>()) : std::nullopt;
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": missing");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Names(const json& j) {
  return j.is_array() ? j.get<std::vector<std::string>>() : std::vector<std::string>{};
}

}  // namespace

std::vector<std::string> RunRecord::NotEstimated() const {
  std::vector<std::string> names = fixed;
  names.insert(names.end(), frozen_by_effects.begin(), frozen_by_effects.end());
  return names;
}

double ParamRmsError(const FurParams<double>& p, const FurParams<double>& truth,
                     const std::vector<std::string>& not_estimated) {
  double sum = 0.0;
  int n = 0;
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    if (std::find(not_estimated.begin(), not_estimated.end(), name) != not_estimated.end()) continue;
    const double d = (p[i] - truth[i]) / kFurParamBounds[i].range();
    sum += d * d;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

std::optional<double> RunRecord::ParamRmsError() const {
  if (!truth) return std::nullopt;
  return hairceres::ParamRmsError(params, *truth, NotEstimated());
}

std::string RunRecord::scene() const { return settings.value("scene", std::string()); }

json RunRecordToJson(const RunRecord& r) {
  json uncertainty = json::object();
  json scatter = json::object();
  for (int i = 0; i < kNumFurParams; ++i) {
    uncertainty[std::string(kFurParamNames[i])] = OptionalJson(r.uncertainty[i]);
    scatter[std::string(kFurParamNames[i])] = OptionalJson(r.scatter[i]);
  }
  json j = {{"solver", std::string(SolverName(r.solver))},
            {"params", FurParamsToJson(r.params)},
            {"init", FurParamsToJson(r.init)},
            {"truth", r.truth ? FurParamsToJson(*r.truth) : json(nullptr)},
            {"uncertainty", uncertainty},
            {"scatter", scatter},
            {"image_rel_mse", OptionalJson(r.image_rel_mse)},
            {"init_image_rel_mse", OptionalJson(r.init_image_rel_mse)},
            {"error_map_max", OptionalJson(r.error_map_max)},
            {"wall_seconds", r.wall_seconds},
            {"iterations", r.iterations},
            {"interrupted", r.interrupted},
            {"history", "history.csv"}};
  j["views"] = r.views;
  j["exposure"] = json::object();
  j["exposure_uncertainty"] = json::object();
  j["exposure_fitted"] = json::array();
  for (size_t v = 0; v < r.views.size(); ++v) {
    j["exposure"][r.views[v]] = r.exposure[v];
    j["exposure_uncertainty"][r.views[v]] = OptionalJson(r.exposure_uncertainty[v]);
    if (r.exposure_fitted[v]) j["exposure_fitted"].push_back(r.views[v]);
  }
  j["settings"] = r.settings;
  j["settings"]["fixed"] = r.fixed;
  j["effects"] = r.effects;
  j["frozen_by_effects"] = r.frozen_by_effects;
  j["undetermined"] = r.undetermined;
  j["verdict"] = json::object();
  j["verdict_resolved"] = json::object();
  for (int i = 0; i < kNumFurParams; ++i) {
    const std::string name(kFurParamNames[i]);
    j["verdict"][name] = r.verdict[i] ? json(std::string(VerdictName(*r.verdict[i]))) : json(nullptr);
    j["verdict_resolved"][name] = r.verdict[i] ? json(r.verdict_resolved[i]) : json(nullptr);
  }
  if (!r.notes.empty()) j["notes"] = r.notes;
  return j;
}

RunRecord RunRecordFromJson(const json& j, const std::string& source) {
  try {
    RunRecord r;
    const std::optional<Solver> solver = SolverFromName(j.at("solver").get<std::string>());
    if (!solver) throw std::runtime_error("unknown solver");
    r.solver = *solver;
    r.params = FurParamsFromJson(j.at("params"), source + " params");
    r.init = FurParamsFromJson(j.at("init"), source + " init");
    if (j.at("truth").is_object()) r.truth = FurParamsFromJson(j["truth"], source + " truth");
    for (int i = 0; i < kNumFurParams; ++i) {
      r.uncertainty[i] = OptionalNumber(j.at("uncertainty"), kFurParamNames[i].data());
      r.scatter[i] = OptionalNumber(j.value("scatter", json::object()), kFurParamNames[i].data());  // older: none
    }
    r.image_rel_mse = OptionalNumber(j, "image_rel_mse");
    r.init_image_rel_mse = OptionalNumber(j, "init_image_rel_mse");
    r.error_map_max = OptionalNumber(j, "error_map_max");
    r.wall_seconds = j.at("wall_seconds").get<double>();
    r.iterations = j.at("iterations").get<int>();
    r.interrupted = j.at("interrupted").get<bool>();
    // The views in the scene's order ("exposure" is keyed by name).
    r.views = Names(j.value("views", json::array()));  // older records: none
    const std::vector<std::string> fitted = Names(j.value("exposure_fitted", json::array()));
    for (const std::string& view : r.views) {
      r.exposure.push_back(j.at("exposure").at(view).get<double>());
      r.exposure_fitted.push_back(std::find(fitted.begin(), fitted.end(), view) != fitted.end());
      r.exposure_uncertainty.push_back(OptionalNumber(j.at("exposure_uncertainty"), view.c_str()));
    }
    r.settings = j.at("settings");
    r.fixed = Names(r.settings.value("fixed", json::array()));
    r.settings.erase("fixed");
    r.effects = j.value("effects", json(nullptr));
    r.frozen_by_effects = Names(j.value("frozen_by_effects", json::array()));
    r.undetermined = Names(j.value("undetermined", json::array()));
    const json verdict = j.value("verdict", json::object());  // older records: none
    const json resolved = j.value("verdict_resolved", json::object());
    for (int i = 0; i < kNumFurParams; ++i) {
      const std::string name(kFurParamNames[i]);
      r.verdict_resolved[i] = resolved.contains(name) && resolved[name] == true;
      if (!verdict.contains(name) || verdict[name].is_null()) continue;
      r.verdict[i] = VerdictFromName(verdict[name].get<std::string>());
      if (!r.verdict[i]) throw std::runtime_error("verdict of " + name + ": unknown \"" + verdict[name].get<std::string>() + "\"");
    }
    r.notes = Names(j.value("notes", json::array()));
    return r;
  } catch (const json::exception& e) {
    throw std::runtime_error(source + ": " + e.what());
  }
}

std::string HistoryCsv(const RunRecord& record) {
  std::ostringstream csv;
  // Full precision, so that frozen parameters read back bit-identical.
  csv << std::setprecision(17) << "seconds,loss";
  for (auto name : kFurParamNames) csv << "," << name;
  for (size_t v = 0; v < record.views.size(); ++v) {
    if (record.exposure_fitted[v]) csv << ",exposure_" << record.views[v];
  }
  csv << "\n";
  for (const HistoryRow& row : record.history) {
    csv << row.seconds << "," << row.loss;
    for (double v : row.params.v) csv << "," << v;
    for (size_t v = 0; v < record.views.size(); ++v) {
      if (record.exposure_fitted[v]) csv << "," << row.exposure[v];
    }
    csv << "\n";
  }
  return csv.str();
}

std::vector<HistoryRow> ParseHistoryCsv(const std::string& text, const std::string& source, const RunRecord& record) {
  std::vector<HistoryRow> history;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  // The views of the exposure columns, in order.
  std::vector<int> columns;
  for (size_t v = 0; v < record.views.size(); ++v) {
    if (record.exposure_fitted[v]) columns.push_back(int(v));
  }
  while (std::getline(in, line)) {
    std::vector<double> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(std::strtod(cell.c_str(), nullptr));
    if (cells.size() != 2 + kNumFurParams + columns.size()) throw std::runtime_error(source + ": malformed row");
    HistoryRow row{cells[0], cells[1], FurParams<double>::FromArray(cells.data() + 2), record.exposure};
    for (size_t c = 0; c < columns.size(); ++c) row.exposure[columns[c]] = cells[2 + kNumFurParams + c];
    history.push_back(row);
  }
  return history;
}

void WriteRunRecord(const std::filesystem::path& folder, const RunRecord& record) {
  WriteFileAtomically((folder / "history.csv").string(), HistoryCsv(record));
  WriteFileAtomically((folder / "result.json").string(), RunRecordToJson(record).dump(2) + "\n");
}

RunRecord ReadRunRecord(const std::filesystem::path& folder) {
  const std::filesystem::path result_path = folder / "result.json";
  json j;
  try {
    j = json::parse(ReadFile(result_path));
  } catch (const json::exception& e) {
    throw std::runtime_error(result_path.string() + ": " + e.what());
  }
  RunRecord r = RunRecordFromJson(j, result_path.string());
  const std::filesystem::path history_path = folder / "history.csv";
  r.history = ParseHistoryCsv(ReadFile(history_path), history_path.string(), r);
  return r;
}

Solution LoadParamsOrResult(const std::string& path) {
  try {
    return {LoadFurParams(path), {}};
  } catch (const ParamError&) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    const json j = json::parse(text.str(), nullptr, false);
    if (!j.is_object() || !j.contains("solver") || !j.contains("params")) throw;
    try {
      const RunRecord r = RunRecordFromJson(j, path);
      return {r.params, r.exposure};
    } catch (const std::runtime_error& e) {
      throw ParamError(e.what());
    }
  }
}

}  // namespace hairceres
