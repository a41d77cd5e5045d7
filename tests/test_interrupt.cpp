// Ctrl-C (SIGINT sent to the CLI process): `render` keeps the views it
// finished and leaves no partial file; the estimate saves its best result so
// far with "interrupted": true and exits 130, also when interrupted during
// the final evaluation; interrupted during the target render it leaves
// nothing (no result, no cached target).
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "render/image_io.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::Listing;
using testing::ReadText;
using testing::TinyScene;

using testing::kInterrupted;

class Interrupt : public testing::TinySceneCliTest {
 protected:
  fs::path Out(const std::string& name) const { return dir_ / "out" / name; }
  // The tiny scene at 64x64: with 65536 paths per pixel a render takes
  // minutes, each pixel a fraction of a second (the latency of Ctrl-C).
  std::string LargerScene() {
    json doc = TinyScene();
    doc["views"][0]["camera"]["width"] = 64;
    doc["views"][0]["camera"]["height"] = 64;
    return Write("in/larger.json", doc.dump());
  }

  json ExpectInterruptedResult(const fs::path& folder) { return testing::ExpectInterruptedResult(folder); }
};

TEST_F(Interrupt, RenderKeepsFinishedViewsAndLeavesNoPartialFile) {
  // View "a" takes a second or two, view "b" minutes: Ctrl-C once "a" is done.
  json doc = TinyScene();
  doc["views"][0]["camera"]["width"] = 4;
  doc["views"][0]["camera"]["height"] = 4;
  doc["views"].push_back(doc["views"][0]);
  doc["views"][1]["name"] = "b";
  doc["views"][1]["camera"]["width"] = 64;
  doc["views"][1]["camera"]["height"] = 64;
  const std::string scene = Write("in/two.json", doc.dump());
  const testing::CommandResult r =
      InterruptAt({"render", "--scene", scene, "--params", truth_, "--spp", "65536", "-o",
                   Out("img.exr").string(), "--stats", Out("stats.json").string()},
                  "render a: done");
  EXPECT_EQ(r.status, kInterrupted) << r.err;
  EXPECT_NE(r.err.find("render b: interrupted; 1 of 2 view(s) written"), std::string::npos) << r.err;
  // The finished view is whole; the interrupted one and the statistics are absent.
  EXPECT_EQ(Listing(dir_ / "out"), std::vector<std::string>{"img_a.exr"});
  const Image a = ReadLuminanceImage(Out("img_a.exr").string(), 4, 4);
  double sum = 0.0;
  for (float v : a.pixels) sum += v;
  EXPECT_GT(sum, 0.0);
}

TEST_F(Interrupt, LmSavesTheBestEstimateSoFar) {
  const testing::CommandResult r =
      InterruptAt({"--scene", scene_, "--truth", truth_, "--out", Out("est").string(), "--lm-outer", "100000",
                   "--lm-pixels", "16", "--lm-spp", "4", "--target-spp", "16", "--eval-spp", "16"},
                  "lm iteration    2");
  EXPECT_EQ(r.status, kInterrupted) << r.err;
  const json result = ExpectInterruptedResult(Out("est"));
  EXPECT_GE(result["iterations"].get<int>(), 3);
  EXPECT_TRUE(result["image_rel_mse"].is_null());  // no final evaluation
  // One history row per finished iteration, plus the header.
  const std::string history = ReadText(Out("est") / "history.csv");
  EXPECT_GE(std::count(history.begin(), history.end(), '\n'), 4);
  EXPECT_EQ(history.find("nan"), std::string::npos);
  EXPECT_TRUE(fs::exists(Out("est") / "target.exr"));
  EXPECT_FALSE(fs::exists(Out("est") / "estimate.exr"));
}

TEST_F(Interrupt, AdamSavesTheBestEstimateSoFar) {
  const testing::CommandResult r =
      InterruptAt({"--solver", "adam", "--scene", scene_, "--truth", truth_, "--out", Out("est").string(),
                   "--adam-batch", "4", "--adam-spp", "16", "--adam-deriv-spp", "4", "--target-spp", "16", "--eval-spp", "16"},
                  "adam iteration   10");
  EXPECT_EQ(r.status, kInterrupted) << r.err;
  const json result = ExpectInterruptedResult(Out("est"));
  EXPECT_GE(result["iterations"].get<int>(), 10);
  EXPECT_NE(result["params"], result["init"]);  // the steps taken are kept
}

TEST_F(Interrupt, DuringTheFinalEvaluationTheEstimateIsKept) {
  const testing::CommandResult r =
      InterruptAt({"--scene", LargerScene(), "--truth", truth_, "--out", Out("est").string(), "--lm-outer",
                   "2", "--lm-pixels", "16", "--lm-spp", "4", "--target-spp", "4", "--eval-spp", "65536",
                   "--initial-spp", "4"},
                  "estimate a (65536 spp):   0%");
  EXPECT_EQ(r.status, kInterrupted) << r.err;
  const json result = ExpectInterruptedResult(Out("est"));
  EXPECT_EQ(result["iterations"].get<int>(), 2);
  EXPECT_TRUE(result["image_rel_mse"].is_null());
  // Interrupted while rendering the estimate's image (the initial values'
  // comes first, here with 4 paths): that image is not written.
  EXPECT_TRUE(fs::exists(Out("est") / "initial.exr"));
  EXPECT_FALSE(fs::exists(Out("est") / "estimate.exr"));
  EXPECT_TRUE(fs::exists(Out("est") / "target.exr"));
}

TEST_F(Interrupt, DuringTheTargetRenderNothingIsWritten) {
  // A private cache (with the suite's medulla profiles) to see that no
  // partial target is cached.
  testing::DefaultTestProfiles();  // built and cached, if they were not yet
  const fs::path cache = dir_ / "cache";
  fs::create_directories(cache);
  for (const auto& entry : fs::directory_iterator(testing::TestCacheDir())) {
    if (entry.path().filename().string().rfind("medulla_profiles_", 0) == 0) {
      fs::copy_file(entry.path(), cache / entry.path().filename());
    }
  }
  const testing::CommandResult r =
      InterruptAt({"--scene", LargerScene(), "--truth", truth_, "--out", Out("est").string(), "--target-spp",
                   "65536"},
                  "target a (65536 spp):   0%", {"HAIRCERES_CACHE_DIR=" + cache.string()});
  EXPECT_EQ(r.status, kInterrupted) << r.err;
  EXPECT_NE(r.err.find("interrupted; nothing written"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(Out("est")));
  EXPECT_EQ(Listing(cache / "targets"), std::vector<std::string>{});
}

}  // namespace
}  // namespace hairceres
