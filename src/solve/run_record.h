// The record of one estimate: result.json and history.csv in its output
// folder. This is their one writer and one reader; docs/schemas.md lists the
// keys. Every number a reader may meet is finite or null, never NaN.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/fur_params.h"
#include "solve/fisher.h"
#include "solve/options.h"
#include "solve/solve_result.h"

namespace hairceres {

// The RMS over the free parameters (all but `not_estimated`, by name) of
// |p - truth| / range.
double ParamRmsError(const FurParams<double>& p, const FurParams<double>& truth,
                     const std::vector<std::string>& not_estimated);

struct RunRecord {
  Solver solver = Solver::kLm;
  FurParams<double> params, init;
  std::optional<FurParams<double>> truth;
  // The images' sd at the estimate widened by the estimator's own scatter,
  // sqrt(sd^2 + scatter^2); null: fixed or undetermined.
  std::array<std::optional<double>, kNumFurParams> uncertainty;
  std::array<std::optional<double>, kNumFurParams> scatter;      // SolveResult::scatter
  std::optional<double> image_rel_mse, init_image_rel_mse;      // null: not evaluated
  std::optional<double> error_map_max;                          // the top of error.png's scale
  std::vector<std::string> views;                               // the scene's view names
  Exposures exposure;                          // per view: the estimate's (a fixed one as given)
  std::vector<bool> exposure_fitted;           // per view
  std::vector<std::optional<double>> exposure_uncertainty;  // per view: null where fixed
  double wall_seconds = 0.0;
  int iterations = 0;
  bool interrupted = false;
  // The settings as run (SettingsJson); "fixed" is the user's --fix.
  nlohmann::json settings = nlohmann::json::object();
  std::vector<std::string> fixed;              // --fix, by name
  nlohmann::json effects;                      // what was simulated (EffectsToJson)
  std::vector<std::string> frozen_by_effects;  // shown by no simulated effect
  std::vector<std::string> undetermined;       // free, but the images do not determine them (verdict undetermined)
  // The Fisher information's verdict at the estimate; null: not computed.
  std::array<std::optional<Verdict>, kNumFurParams> verdict;
  std::array<bool, kNumFurParams> verdict_resolved{};  // its bound's own sd at most a quarter of it
  std::vector<std::string> notes;
  std::vector<HistoryRow> history;

  // --fix and frozen_by_effects together.
  std::vector<std::string> NotEstimated() const;
  // The RMS over the free parameters of |estimate - truth| / range; null
  // without a truth.
  std::optional<double> ParamRmsError() const;
  std::string scene() const;
};

nlohmann::json RunRecordToJson(const RunRecord& record);
// Throws std::runtime_error naming `source` when a key is missing or malformed.
RunRecord RunRecordFromJson(const nlohmann::json& j, const std::string& source);

// history.csv: seconds, loss, the ten parameters, and exposure_<view> for
// each fitted view. Parsing fills each row's exposures from the columns, and
// the fixed ones from the record.
std::string HistoryCsv(const RunRecord& record);
std::vector<HistoryRow> ParseHistoryCsv(const std::string& text, const std::string& source, const RunRecord& record);

// result.json and history.csv in `folder`, each written atomically.
void WriteRunRecord(const std::filesystem::path& folder, const RunRecord& record);
// Throws std::runtime_error naming the file when either is missing or malformed.
RunRecord ReadRunRecord(const std::filesystem::path& folder);

// A parameter file (exposures empty: the start's), or a result.json (its
// estimate "params" and "exposure"). Throws ParamError naming the file.
Solution LoadParamsOrResult(const std::string& path);

}  // namespace hairceres
