// The estimator end to end, through the command line on the tiny scene
// (tests/scenes/tiny.json): recovery, bounds, frozen parameters, the schema of
// result.json, and both solvers lowering the error from the same start.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "render/image_io.h"
#include "cost/pixel_sampling.h"
#include "solve/experiment.h"
#include "solve/fisher.h"
#include "solve/lm.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

using testing::kTinyScene;

class EstimateTest : public testing::TempDirTest {
 protected:
  std::string WriteParams(const std::string& name, const FurParams<double>& p) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << FurParamsToJson(p).dump();
    return path.string();
  }

  // Runs an estimate on the tiny scene with a rendered target (cached in the
  // test cache folder) and returns result.json; the output folder is dir_/name.
  nlohmann::json Estimate(const std::string& name, const FurParams<double>& init,
                          const std::string& args, const FurParams<double>& truth = SeedTruth()) {
    const fs::path out = dir_ / name;
    const std::string cmd = "--scene " + kTinyScene + " --truth " + WriteParams(name + "_truth.json", truth) +
                            " --init " + WriteParams(name + "_init.json", init) + " --out " +
                            out.string() + " --threads 2 --eval-spp 256 " +
                            (args.find("--target-spp") == std::string::npos ? "--target-spp 512 " : "") +
                            args;
    last_ = testing::RunCli(cmd, dir_);
    EXPECT_EQ(last_.status, 0) << last_.err;
    std::ifstream in(out / "result.json");
    if (!in) {
      ADD_FAILURE() << "no result.json in " << out;
      return nlohmann::json::object();
    }
    return nlohmann::json::parse(in);
  }

  // history.csv as rows of numbers (seconds, loss, ten parameters).
  static std::vector<std::vector<double>> History(const fs::path& path) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    std::vector<std::vector<double>> rows;
    while (std::getline(in, line)) {
      std::vector<double> row;
      std::stringstream ss(line);
      std::string cell;
      while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
      rows.push_back(row);
    }
    return rows;
  }

  static FurParams<double> Params(const nlohmann::json& j) { return FurParamsFromJson(j, "result"); }

  // Each LM subset's residual blocks, from the last run's -v log.
  std::vector<int> SubsetSizes() const {
    std::vector<int> sizes;
    std::istringstream err(last_.err);
    for (std::string line; std::getline(err, line);) {
      const size_t at = line.find("solving ");
      if (at != std::string::npos && line.find("gradient noise") != std::string::npos) {
        sizes.push_back(std::stoi(line.substr(at + 8)));
      }
    }
    return sizes;
  }

  testing::CommandResult last_;
};

// The truth with some parameters changed: a start for the estimator.
FurParams<double> TruthExcept(const std::vector<std::pair<int, double>>& changes) {
  FurParams<double> p = SeedTruth();
  for (const auto& [index, value] : changes) p[index] = value;
  return p;
}

// The uncertainty's invariants: a reported sd is at least the scatter it
// is widened by; "undetermined" names exactly the free parameters left null.
void ExpectUncertaintyInvariants(const nlohmann::json& r) {
  std::vector<std::string> null;
  for (const std::string_view name_view : kFurParamNames) {
    const std::string name(name_view);
    if (r["verdict"][name] == "fixed") continue;
    if (r["uncertainty"][name].is_null()) {
      null.push_back(name);
      continue;
    }
    if (r["scatter"][name].is_number()) EXPECT_GE(r["uncertainty"][name], r["scatter"][name]) << name;
  }
  EXPECT_EQ(r["undetermined"], nlohmann::json(null));
}

std::string FixAllBut(const std::vector<int>& free) {
  std::string fix;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (std::find(free.begin(), free.end(), i) != free.end()) continue;
    fix += (fix.empty() ? "" : ",") + std::string(kFurParamNames[i]);
  }
  return fix;
}

// On the tiny scene's soft lights sigma_c_a, kappa and eta change the image
// most (relative error 0.04-0.15 for the starts below, against 0.008 of noise
// between 1024- and 4096-sample renders at the truth); beta_m and the other
// medulla parameters barely show.

TEST_F(EstimateTest, LmRecoversThreeParameters) {
  const FurParams<double> init = TruthExcept({{kEta, 1.4}, {kKappa, 0.6}, {kSigmaCA, 2.0}});
  const nlohmann::json r =
      Estimate("lm", init,
               "--solver lm --fix " + FixAllBut({kEta, kKappa, kSigmaCA}) +
                   " --lm-outer 16 --lm-pixels 100 --lm-spp 64 --lm-deriv-spp 128 --seed 2");
  const FurParams<double> truth = SeedTruth(), est = Params(r["params"]);
  for (int i : {kEta, kKappa, kSigmaCA}) {
    const std::string name(kFurParamNames[i]);
    ASSERT_TRUE(r["uncertainty"][name].is_number()) << name;
    // The images' sd widened by the tail's scatter (5 of 16 iterates).
    ASSERT_TRUE(r["scatter"][name].is_number()) << name;
    EXPECT_GE(r["uncertainty"][name].get<double>(), r["scatter"][name].get<double>()) << name;
    // Within 8% of the bound range and three times closer than the start:
    // with seeds 1 and 3 the errors were 5.2% and 0.4% (eta), 2.0% and 0.6%
    // (kappa), 0.1% and 0.3% (sigma_c_a) of the range, at least 3.8 times
    // closer than the start.
    EXPECT_NEAR(est[i], truth[i], 0.08 * kFurParamBounds[i].range()) << kFurParamNames[i];
    EXPECT_LT(std::abs(est[i] - truth[i]), 0.35 * std::abs(init[i] - truth[i])) << kFurParamNames[i];
  }
  EXPECT_LT(r["image_rel_mse"].get<double>(), r["init_image_rel_mse"].get<double>());
}

// Fibres without medulla (kappa = 0 in the truth and the start): the medulla
// is not simulated and its four parameters are frozen, said so in
// result.json; the other six are estimated and recovered.
TEST_F(EstimateTest, LmWithoutMedullaEstimatesAndRecoversSixParameters) {
  FurParams<double> truth = SeedTruth();
  truth[kKappa] = 0.0;
  FurParams<double> init = truth;
  const std::vector<std::pair<int, double>> starts = {
      {0, 2.0}, {kBetaM, 4.5}, {2, 9.0}, {kEta, 1.4}, {4, 2.8}, {kSigmaCA, 2.0}};
  for (const auto& [i, v] : starts) init[i] = v;
  const nlohmann::json r =
      Estimate("no_medulla", init,
               "--solver lm --lm-outer 20 --lm-pixels 150 --lm-spp 256 --lm-deriv-spp 256 --seed 2 "
               "--lm-sampling balanced --lm-step-limit 0.05 --target-spp 1024",
               truth);
  EXPECT_EQ(r["frozen_by_effects"], nlohmann::json({"kappa", "sigma_m_s", "sigma_m_a", "g"}));
  EXPECT_EQ(r["settings"]["fixed"], nlohmann::json::array());
  EXPECT_EQ(r["effects"]["medulla"]["on"], false);
  EXPECT_EQ(r["effects"]["lobes"]["TTs"]["on"], false);
  EXPECT_EQ(r["effects"]["lobes"]["TRTs"]["share"], 0.0);
  EXPECT_NE(last_.err.find("not estimated (no simulated effect shows them): kappa, sigma_m_s, sigma_m_a, g"),
            std::string::npos) << last_.err;
  const FurParams<double> est = Params(r["params"]);
  for (int i : {kKappa, kSigmaMS, kSigmaMA, kG}) {
    EXPECT_EQ(est[i], i == kKappa ? 0.0 : init[i]) << kFurParamNames[i];  // bit-identical
    EXPECT_TRUE(r["uncertainty"][std::string(kFurParamNames[i])].is_null()) << kFurParamNames[i];
  }
  // The tiny scene's soft lights show eta, sigma_c_a, beta_n and l well, and
  // alpha and beta_m (the highlights' tilt and width) only faintly: over seeds
  // 1-4 alpha ended 1-14% and beta_m 1-13% of their ranges off, sometimes
  // further than they started, while the four below ended within 5.4% and at
  // most 0.57 of their start's error (docs/experiments/2026-12-17-tiny-scene-recovery.md).
  // alpha and beta_m are estimated (they move) but not asserted close.
  for (const auto& [i, v] : starts) {
    EXPECT_NE(est[i], init[i]) << kFurParamNames[i];
    if (i == 0 || i == kBetaM) continue;
    EXPECT_NEAR(est[i], truth[i], 0.08 * kFurParamBounds[i].range()) << kFurParamNames[i];
    EXPECT_LT(std::abs(est[i] - truth[i]), 0.7 * std::abs(init[i] - truth[i])) << kFurParamNames[i];
  }
  EXPECT_LT(r["image_rel_mse"].get<double>(), r["init_image_rel_mse"].get<double>());
  ExpectUncertaintyInvariants(r);
}

// A photograph as a user would fit it: the tiny scene rendered at a truth
// without medulla, scaled by an exposure the estimator is not told (0.3),
// with shot and read noise, 8-bit sRGB, and a corner replaced by clutter and
// masked out. With "exposure": "fit" the estimate recovers the exposure and
// the parameters this image shows (as LmWithoutMedulla... does for a render).
TEST_F(EstimateTest, PhotoWithUnknownExposureNoiseAndClutterIsFitted) {
  FurParams<double> truth = SeedTruth();
  truth[kKappa] = 0.0;
  const fs::path render = dir_ / "render.exr", photo = dir_ / "photo.png", mask = dir_ / "mask.png";
  ASSERT_EQ(testing::RunCli("render --scene " + kTinyScene + " --params " + WriteParams("truth.json", truth) +
                                " --spp 1024 --seed 7 --threads 2 -o " + render.string(), dir_).status, 0);
  constexpr double kExposure = 0.3;
  const std::string make_photo = std::string(HAIRCERES_MAKE_PHOTO) + " --in " + render.string() +
                                 " --exposure " + std::to_string(kExposure) + " --out " + photo.string() +
                                 " --mask " + mask.string() + " --clutter 0,28,16,40 --seed 3 > /dev/null";
  ASSERT_EQ(std::system(make_photo.c_str()), 0);
  nlohmann::json scene = nlohmann::json::parse(std::ifstream(kTinyScene));
  scene["views"][0]["target"] = photo.string();
  scene["views"][0]["mask"] = mask.string();
  scene["views"][0]["exposure"] = "fit";
  const fs::path scene_path = dir_ / "photo.json";
  std::ofstream(scene_path) << scene.dump();

  FurParams<double> init = truth;
  const std::vector<std::pair<int, double>> starts = {{2, 6.0}, {kEta, 1.35}, {4, 2.4}, {kSigmaCA, 1.0}};
  for (const auto& [i, v] : starts) init[i] = v;
  const fs::path out = dir_ / "photo_fit";
  last_ = testing::RunCli("--scene " + scene_path.string() + " --init " + WriteParams("init.json", init) +
                              " --out " + out.string() + " --fix alpha,beta_m --threads 2 --eval-spp 256"
                              " --lm-outer 20 --lm-pixels 200 --lm-spp 256 --lm-deriv-spp 256 --seed 2"
                              " --lm-step-limit 0.05",
                          dir_);
  ASSERT_EQ(last_.status, 0) << last_.err;
  const nlohmann::json r = nlohmann::json::parse(std::ifstream(out / "result.json"));
  EXPECT_TRUE(r["truth"].is_null());
  EXPECT_EQ(r["exposure_fitted"], nlohmann::json({"front"}));
  ASSERT_TRUE(r["exposure_uncertainty"]["front"].is_number());
  // This image determines the exposure to 4.7% (one sd of its log, the
  // Fisher bound at the truth with beta_n, eta, l and sigma_c_a free:
  // `hairceres fisher`); seeds 2 and 5 ended 6.7% and 8.9% high (0.320,
  // 0.327). 12% is 2.5 bounds (docs/experiments/2026-12-17-photo-fitting.md).
  // Without the fit the exposure stays at 1, 3.3 times off.
  const double exposure = r["exposure"]["front"].get<double>();
  EXPECT_NEAR(exposure, kExposure, 0.12 * kExposure);
  const FurParams<double> est = Params(r["params"]);
  for (const auto& [i, v] : starts) {
    EXPECT_NEAR(est[i], truth[i], 0.10 * kFurParamBounds[i].range()) << kFurParamNames[i];
  }
  EXPECT_LT(r["image_rel_mse"].get<double>(), r["init_image_rel_mse"].get<double>());
  // The fitted exposure is in the history and the printed summary.
  EXPECT_NE(testing::ReadText(out / "history.csv").find(",exposure_front"), std::string::npos);
  EXPECT_NE(last_.err.find("exposure of view 'front'"), std::string::npos) << last_.err;
}

TEST_F(EstimateTest, BoundsHoldWithTheTruthOnABoundAndFrozenParametersStayBitIdentical) {
  // sigma_m_a's truth is 0, its lower bound; start it at the bound as well as
  // inside it, with kappa and g frozen at values that are not the truth's.
  for (double start : {0.0, 1.0}) {
    SCOPED_TRACE(start);
    FurParams<double> init = TruthExcept({{kSigmaMA, start}, {kBetaM, 3.0}});
    init[kKappa] = 0.4123456789012345;
    init[9] = 0.2987654321098765;  // g
    const std::string name = start == 0.0 ? "on_bound" : "inside";
    const nlohmann::json r = Estimate(
        name, init, "--solver lm --fix kappa,g --lm-outer 4 --lm-pixels 200 --lm-spp 32 --lm-deriv-spp 8");
    const auto history = History(dir_ / name / "history.csv");
    ASSERT_FALSE(history.empty());
    std::vector<FurParams<double>> visited;
    for (const auto& row : history) {
      ASSERT_EQ(row.size(), 2u + kNumFurParams);
      visited.push_back(FurParams<double>::FromArray(row.data() + 2));
    }
    visited.push_back(Params(r["params"]));
    for (const FurParams<double>& p : visited) {
      for (int i = 0; i < kNumFurParams; ++i) {
        EXPECT_GE(p[i], kFurParamBounds[i].lower) << kFurParamNames[i];
        EXPECT_LE(p[i], kFurParamBounds[i].upper) << kFurParamNames[i];
      }
      EXPECT_EQ(p[kKappa], init[kKappa]);  // bit-identical
      EXPECT_EQ(p[9], init[9]);
    }
    EXPECT_EQ(r["uncertainty"]["kappa"], nullptr);
    EXPECT_EQ(r["uncertainty"]["g"], nullptr);
  }
}

TEST_F(EstimateTest, ResultJsonHasTheDocumentedSchema) {
  const nlohmann::json r =
      Estimate("schema", TruthExcept({{kSigmaCA, 1.0}}),
               "--solver lm --fix " + FixAllBut({kSigmaCA}) + " --lm-outer 2 --lm-pixels 100 --lm-spp 16");
  EXPECT_EQ(r["solver"], "lm");
  for (const char* key : {"params", "init", "truth", "uncertainty"}) {
    ASSERT_TRUE(r[key].is_object()) << key;
    EXPECT_EQ(r[key].size(), size_t(kNumFurParams)) << key;
    for (const std::string_view name_view : kFurParamNames) {
      const std::string name(name_view);
      ASSERT_TRUE(r[key].contains(name)) << key << "." << name;
      EXPECT_TRUE(r[key][name].is_number() || (std::string(key) == "uncertainty" && r[key][name].is_null()))
          << key << "." << name;
    }
  }
  EXPECT_TRUE(r["uncertainty"]["sigma_c_a"].is_number());
  EXPECT_TRUE(r["uncertainty"]["beta_m"].is_null());  // fixed
  // Two outer iterations leave a tail of one: no scatter to widen by.
  ASSERT_TRUE(r["scatter"].is_object());
  EXPECT_EQ(r["scatter"].size(), size_t(kNumFurParams));
  EXPECT_TRUE(r["scatter"]["sigma_c_a"].is_null());
  // The Fisher verdict at the estimate, one per parameter; "undetermined"
  // lists the parameters whose uncertainty is null.
  ASSERT_TRUE(r["verdict"].is_object());
  EXPECT_EQ(r["verdict"]["beta_m"], "fixed");
  for (const std::string_view name_view : kFurParamNames) {
    const std::string name(name_view);
    ASSERT_TRUE(r["verdict"][name].is_string()) << name;
    ASSERT_TRUE(VerdictFromName(r["verdict"][name].get<std::string>())) << name;
    ASSERT_TRUE(r["verdict_resolved"][name].is_boolean()) << name;
    // A resolved "undetermined" verdict is reported undetermined.
    if (r["verdict"][name] == "undetermined" && r["verdict_resolved"][name] == true) {
      EXPECT_TRUE(r["uncertainty"][name].is_null()) << name;
    }
  }
  ExpectUncertaintyInvariants(r);
  EXPECT_TRUE(r["image_rel_mse"].is_number());
  EXPECT_GE(r["image_rel_mse"].get<double>(), 0.0);
  EXPECT_TRUE(r["wall_seconds"].is_number());
  EXPECT_GT(r["wall_seconds"].get<double>(), 0.0);
  EXPECT_EQ(r["iterations"], 2);
  EXPECT_EQ(r["interrupted"], false);
  EXPECT_EQ(r["history"], "history.csv");
  for (const char* file : {"history.csv", "target.exr", "target.png", "estimate.exr", "estimate.png", "error.png"}) {
    EXPECT_GT(fs::file_size(dir_ / "schema" / file), 0u) << file;
  }
  EXPECT_GT(r["error_map_max"].get<double>(), 0.0);
  // The settings' keys follow the flags (Adam's and LM's prefixed).
  for (const char* key : {"lm_pixels", "lm_spp", "lm_deriv_spp", "lm_sampling", "adam_batch", "adam_spp",
                          "adam_deriv_spp", "adam_lr", "adam_lr_decay_steps", "adam_steps", "eval_spp", "fixed"}) {
    EXPECT_TRUE(r["settings"].contains(key)) << key;
  }
  for (const char* key : {"batch", "spp", "deriv_spp", "lr", "sampling"}) EXPECT_FALSE(r["settings"].contains(key)) << key;
  EXPECT_EQ(r["settings"]["fixed"].size(), size_t(kNumFurParams - 1));
  EXPECT_EQ(r["settings"]["uncertainty_spp"], r["settings"]["lm_deriv_spp"]);  // by default the LM's
  EXPECT_EQ(History(dir_ / "schema" / "history.csv").size(), 2u);
}

// The cached target is keyed by the sampler's defensive share too: it
// changes the target's noise (not its expectation), and a run must render the
// same target on a fresh machine as on one with an older cache.
TEST_F(EstimateTest, TargetCacheKeepsSamplingsApart) {
  const std::string quick =
      "--solver lm --fix " + FixAllBut({kSigmaCA}) +
      " --lm-outer 1 --lm-pixels 4 --lm-spp 8 --lm-deriv-spp 4 --target-spp 64 ";
  const auto cached_path = [&]() -> std::string {
    for (const char* lead : {"target rendered and cached in ", "target loaded from "}) {
      const size_t at = last_.err.find(lead);
      if (at == std::string::npos) continue;
      const size_t begin = at + std::string(lead).size();
      return last_.err.substr(begin, last_.err.find('\n', begin) - begin);
    }
    ADD_FAILURE() << "no target cache note in: " << last_.err;
    return "";
  };
  const FurParams<double> init = TruthExcept({{kSigmaCA, 1.0}});
  Estimate("share_0", init, quick + "--defensive-sampling 0");
  const std::string without = cached_path();
  Estimate("share_0.1", init, quick + "--defensive-sampling 0.1");
  const std::string with = cached_path();
  Estimate("share_0_again", init, quick + "--defensive-sampling 0");
  EXPECT_NE(last_.err.find("target loaded from " + without), std::string::npos) << last_.err;
  ASSERT_NE(without, with);
  const Image a = ReadImage((dir_ / "share_0" / "target.exr").string());
  const Image b = ReadImage((dir_ / "share_0.1" / "target.exr").string());
  const Image c = ReadImage((dir_ / "share_0_again" / "target.exr").string());
  EXPECT_EQ(a.pixels, c.pixels);
  EXPECT_NE(a.pixels, b.pixels);
}

// Without Ceres' projected line search (damped by a small initial radius
// instead) LM still lowers the error, and result.json says how it ran.
TEST_F(EstimateTest, LmWithoutTheLineSearchLowersTheErrorAndRecordsItsSettings) {
  const FurParams<double> init = TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}});
  const nlohmann::json r =
      Estimate("no_line_search", init,
               "--solver lm --fix " + FixAllBut({kKappa, kSigmaCA}) +
                   " --lm-outer 4 --lm-pixels 200 --lm-spp 32 --lm-deriv-spp 8"
                   " --lm-line-search off --lm-initial-radius 10");
  EXPECT_LT(r["image_rel_mse"].get<double>(), r["init_image_rel_mse"].get<double>());
  EXPECT_EQ(r["settings"]["lm_line_search"], false);
  EXPECT_EQ(r["settings"]["lm_initial_radius"], 10.0);
}

// --lm-starts: from a start far off in eta (1.95, truth 1.2; the tiny scene's
// highlights change most with it), the global phase goes on from the start
// whose end the probe judges best, which is not the far one when the box's
// centre (eta 1.505) is among the starts; the note lists every start's probe
// loss, the history holds the chosen track only, and the estimate ends closer
// than LM from the far start alone with the same outer iterations.
TEST_F(EstimateTest, GlobalPhaseGoesOnFromTheStartWhoseEndTheProbeJudgesBest) {
  const FurParams<double> init = TruthExcept({{kEta, 1.95}});
  const std::string common = "--solver lm --fix " + FixAllBut({kEta}) +
                             " --lm-outer 5 --lm-settle-window 0 --lm-pixels 60 --lm-spp 32 --lm-deriv-spp 16";
  const nlohmann::json r = Estimate("starts", init, common + " --lm-starts 3 --lm-explore-outer 2");
  EXPECT_EQ(r["settings"]["lm_starts"], 3);
  EXPECT_EQ(r["settings"]["lm_explore_outer"], 2);
  std::string note;
  for (const auto& n : r["notes"]) {
    if (n.get<std::string>().find("starts' probe losses") != std::string::npos) note = n.get<std::string>();
  }
  ASSERT_FALSE(note.empty()) << r["notes"].dump();
  std::vector<double> losses;
  for (int i = 1; i <= 3; ++i) {
    const size_t at = note.find(" " + std::to_string(i) + ": ");
    ASSERT_NE(at, std::string::npos) << note;
    losses.push_back(std::stod(note.substr(at + 4)));
  }
  const size_t chosen_at = note.find("going on from start ");
  ASSERT_NE(chosen_at, std::string::npos) << note;
  const int chosen = std::stoi(note.substr(chosen_at + 20));
  EXPECT_EQ(chosen, 1 + int(std::min_element(losses.begin(), losses.end()) - losses.begin())) << note;
  EXPECT_NE(chosen, 1) << note;
  EXPECT_EQ(History(dir_ / "starts" / "history.csv").size(), 5u);

  const nlohmann::json alone = Estimate("one_start", init, common);
  const double truth = SeedTruth()[kEta];
  EXPECT_LT(std::abs(Params(r["params"])[kEta] - truth), std::abs(Params(alone["params"])[kEta] - truth));
}

// --lm-broad-outer: the first outer iterations start at or above the falling
// floor of beta_m and beta_n (the start's narrow lobes are lifted onto it),
// and the settings record it.
TEST_F(EstimateTest, BroadLobesFirstHoldTheRoughnessesAboveTheFallingFloor) {
  const FurParams<double> init = SeedInitial();  // beta_m 3, beta_n 5: below the first floor
  const nlohmann::json r =
      Estimate("broad", init,
               "--solver lm --fix " + FixAllBut({kBetaM, kBetaN, kEta}) +
                   " --lm-outer 4 --lm-settle-window 0 --lm-pixels 20 --lm-spp 32 --lm-deriv-spp 8"
                   " --lm-broad-outer 3 --lm-broad-floor 0.3");
  EXPECT_EQ(r["settings"]["lm_broad_outer"], 3);
  EXPECT_DOUBLE_EQ(r["settings"]["lm_broad_floor"].get<double>(), 0.3);
  const std::vector<std::vector<double>> rows = History(dir_ / "broad" / "history.csv");
  ASSERT_EQ(rows.size(), 4u);
  LmOptions o;
  o.broad_outer = 3;
  o.broad_floor = 0.3;
  for (int k = 0; k < 3; ++k) {
    for (int i : {kBetaM, kBetaN}) EXPECT_GE(rows[k][2 + i], LobeWidthFloor(o, k)[i]) << kFurParamNames[i] << " at " << k;
  }
  EXPECT_DOUBLE_EQ(rows[0][2 + kBetaM], LobeWidthFloor(o, 0)[kBetaM]);
  EXPECT_DOUBLE_EQ(rows[0][2 + kEta], init[kEta]);  // only the roughnesses are lifted
}

// --lm-start-pixels: the first subset has that many pixels, later ones grow
// (never shrink) as the norm test asks, up to --lm-pixels; -v logs each
// subset's size and gradient noise.
TEST_F(EstimateTest, GrowingSubsetsStartSmallNeverShrinkAndLowerTheError) {
  const FurParams<double> init = TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}});
  const nlohmann::json r =
      Estimate("growing", init,
               "-v --solver lm --fix " + FixAllBut({kKappa, kSigmaCA}) +
                   " --lm-outer 6 --lm-settle-window 0 --lm-start-pixels 4 --lm-pixels 30 --lm-spp 32"
                   " --lm-deriv-spp 8");
  EXPECT_LT(r["image_rel_mse"].get<double>(), r["init_image_rel_mse"].get<double>());
  EXPECT_EQ(r["settings"]["lm_start_pixels"], 4);
  const std::vector<int> sizes = SubsetSizes();
  ASSERT_EQ(sizes.size(), 6u) << last_.err;
  EXPECT_EQ(sizes.front(), 4);
  EXPECT_TRUE(std::is_sorted(sizes.begin(), sizes.end()));
  EXPECT_LE(sizes.back(), 30);
}

// --lm-refine-pixels: after the outer iterations, one more on every covered
// pixel (more than the pool asked), with its own paths, from the tail
// average; the estimate is where it ends. The history's last row is the
// refinement's start (the tail average), and the refined estimate is closer
// to the truth than that start.
TEST_F(EstimateTest, RefinementSolvesOnEveryPixelFromTheTailAverageAndEndsCloser) {
  const FurParams<double> init = TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}});
  const nlohmann::json r =
      Estimate("refine", init,
               "-v --solver lm --fix " + FixAllBut({kKappa, kSigmaCA}) +
                   " --lm-outer 4 --lm-settle-window 0 --lm-pixels 20 --lm-spp 32 --lm-deriv-spp 8"
                   " --lm-refine-pixels 1000000 --lm-refine-spp 64 --lm-refine-deriv-spp 32 --lm-refine-inner 5");
  EXPECT_EQ(r["settings"]["lm_refine_pixels"], 1000000);
  EXPECT_EQ(r["settings"]["lm_refine_spp"], 64);
  EXPECT_EQ(r["iterations"], 5);
  const size_t covered_at = last_.err.find(" covered pixels");
  ASSERT_NE(covered_at, std::string::npos) << last_.err;
  const size_t from = last_.err.rfind(' ', covered_at - 1);
  const int covered = std::stoi(last_.err.substr(from + 1, covered_at - from - 1));
  const std::vector<int> sizes = SubsetSizes();
  ASSERT_EQ(sizes.size(), 5u) << last_.err;
  EXPECT_EQ(sizes.back(), covered);
  EXPECT_GT(covered, 20);
  const std::vector<std::vector<double>> rows = History(dir_ / "refine" / "history.csv");
  ASSERT_EQ(rows.size(), 5u);
  const FurParams<double> truth = SeedTruth(), refined = Params(r["params"]);
  double start_error = 0.0, refined_error = 0.0;
  for (int i : {kKappa, kSigmaCA}) {
    const double range = kFurParamBounds[i].range();
    start_error += std::pow((rows.back()[2 + i] - truth[i]) / range, 2);
    refined_error += std::pow((refined[i] - truth[i]) / range, 2);
  }
  EXPECT_LT(refined_error, start_error);
}

// The norm test's statistic Var(g) / |g|^2 estimates the squared relative
// error of a subset's gradient, which falls as 1 / pixels: its mean times the
// pixels agrees between subsets of 6 and 24 pixels (within a factor 2.5 over
// 12 draws each; a statistic off by its 1 / pixels would differ by 4).
TEST_F(EstimateTest, GradientNoiseFallsAsOneOverThePixels) {
  const fs::path scene = dir_ / "scene.json";
  std::ofstream(scene) << std::ifstream(kTinyScene).rdbuf();
  ExperimentOptions o;
  o.scene_path = scene.string();
  o.truth_path = WriteParams("noise_truth.json", SeedTruth());
  o.init_path = WriteParams("noise_init.json", TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}}));
  o.fix = FixAllBut({kKappa, kSigmaCA});
  o.target_spp = 256;
  o.threads = 2;
  const Experiment e = SetUpExperiment(o);
  LmOptions lm;
  lm.spp = 32;
  lm.deriv_spp = 16;
  const PixelSampler sampler(e.pool, lm.sampling);
  std::vector<std::string> notes;
  double scaled[2] = {0.0, 0.0};
  const int sizes[2] = {6, 24};
  for (int s = 0; s < 2; ++s) {
    Rng rng(HashSeed(7, {uint64_t(s)}));
    for (int k = 0; k < 12; ++k) {
      const LmOuterStep step =
          LmOuterIteration(e, lm, sizes[s], sampler, rng, 7, k, e.init, e.StartExposures(), &notes);
      ASSERT_EQ(step.pixels, sizes[s]);
      ASSERT_TRUE(std::isfinite(step.gradient_noise) && step.gradient_noise > 0.0);
      scaled[s] += step.gradient_noise * sizes[s] / 12.0;
    }
  }
  RecordProperty("ratio", std::to_string(scaled[0] / scaled[1]));
  EXPECT_LT(scaled[0] / scaled[1], 2.5) << scaled[0] << " " << scaled[1];
  EXPECT_GT(scaled[0] / scaled[1], 1.0 / 2.5) << scaled[0] << " " << scaled[1];
}

TEST_F(EstimateTest, AdamAndLmBothLowerTheErrorFromTheSameStart) {
  const FurParams<double> init = TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}});
  const std::string fix = " --fix " + FixAllBut({kKappa, kSigmaCA});
  const nlohmann::json lm =
      Estimate("lm", init, "--solver lm" + fix + " --lm-outer 4 --lm-pixels 200 --lm-spp 32 --lm-deriv-spp 8");
  // Adam with its default step decay, fewer samples so that it runs in
  // seconds. After 60 steps it had sigma_c_a right (0.42 against 0.41) but
  // kappa not yet (0.56 against 0.36), an image worse than the start's
  // (0.092 against 0.088); after 120 steps kappa is at 0.46 and the image at 0.044.
  const nlohmann::json adam =
      Estimate("adam", init, "--solver adam" + fix + " --adam-steps 120 --adam-batch 16 --adam-spp 256 --adam-deriv-spp 32 --adam-lr 0.02");
  for (const nlohmann::json* r : {&lm, &adam}) {
    EXPECT_LT((*r)["image_rel_mse"].get<double>(), (*r)["init_image_rel_mse"].get<double>())
        << (*r)["solver"];
  }
  EXPECT_DOUBLE_EQ(lm["init_image_rel_mse"].get<double>(), adam["init_image_rel_mse"].get<double>());
}

// --lr-decay-steps: step t moves a parameter by at most lr / (1 + t / tau)
// times its range times Adam's |m_hat| / sqrt(v_hat), which beta1 = 0.9 and
// beta2 = 0.999 bound by (1 - beta1) / sqrt(1 - beta2) = 3.17 (3.5 allowed
// for the bias corrections). The constant step breaks that bound, so the
// check can fail.
TEST_F(EstimateTest, AdamStepDecaysWithLrDecaySteps) {
  const FurParams<double> init = TruthExcept({{kKappa, 0.55}, {kSigmaCA, 1.5}});
  const std::string fix = " --fix " + FixAllBut({kKappa, kSigmaCA});
  constexpr double kLr = 0.02, kTau = 2.0, kRatioBound = 3.5;
  // The largest move of a free parameter at a step, over its decayed bound.
  const auto worst_ratio = [&](const std::string& name, double tau) {
    std::ostringstream args;
    args << "--solver adam" << fix << " --adam-steps 41 --adam-batch 16 --adam-spp 64 --adam-deriv-spp 16 --adam-lr " << kLr
         << " --adam-lr-decay-steps " << tau;
    Estimate(name, init, args.str());
    const auto rows = History(dir_ / name / "history.csv");
    EXPECT_EQ(rows.size(), 41u);
    double worst = 0.0;
    for (size_t t = 0; t + 1 < rows.size(); ++t) {
      for (int i : {kKappa, kSigmaCA}) {
        const double move = std::abs(rows[t + 1][2 + i] - rows[t][2 + i]) / kFurParamBounds[i].range();
        worst = std::max(worst, move / (kLr / (1.0 + double(t) / kTau)));
      }
    }
    return worst;
  };
  EXPECT_LE(worst_ratio("decayed", kTau), kRatioBound);
  EXPECT_GT(worst_ratio("constant", 0.0), kRatioBound);
}

}  // namespace
}  // namespace hairceres
