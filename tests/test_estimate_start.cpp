// Hard starts for both solvers, through the CLI on the tiny scene with a few
// iterations: starting with every parameter on a bound, or exactly at the
// truth, gives a finite estimate inside the bounds, no rejected step, and an
// image that fits the target.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cost/parameter_block.h"
#include "render/image_io.h"
#include "cost/image_metric.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::ReadText;
using testing::TinyScene;

// Few, cheap iterations of each solver.
const char* const kLm = "--solver lm --lm-outer 4 --lm-pixels 36 --lm-spp 8";
const char* const kAdam = "--solver adam --adam-steps 20 --adam-batch 8 --adam-spp 64 --adam-deriv-spp 16";
constexpr int kEvalSpp = 64;


class EstimateStart : public testing::TinySceneCliTest {
 protected:
  void UseTruth(const FurParams<double>& truth) {
    truth_ = Write("in/truth.json", FurParamsToJson(truth).dump());
  }

  void ExpectStartsOnTheBoundsWork() {
    FurParams<double> lower_corner, upper_corner;
    for (int i = 0; i < kNumFurParams; ++i) {
      // Alternate, so that each corner mixes lower and upper bounds.
      lower_corner[i] = i % 2 == 0 ? kFurParamBounds[i].lower : kFurParamBounds[i].upper;
      upper_corner[i] = i % 2 == 0 ? kFurParamBounds[i].upper : kFurParamBounds[i].lower;
    }
    const std::string a = Write("in/corner_a.json", FurParamsToJson(lower_corner).dump());
    const std::string b = Write("in/corner_b.json", FurParamsToJson(upper_corner).dump());
    for (const auto& [name, solver] : {std::pair{"lm", kLm}, std::pair{"adam", kAdam}}) {
      for (const std::string& init : {a, b}) {
        const std::string run = std::string(name) + "_" + fs::path(init).stem().string();
        const json result = Estimate(run, solver, init);
        // The fit improved on the start: the final image error is below the
        // loss at the start (the history's first row; image_rel_mse also
        // averages the uncovered, error-free pixels, which only lowers it).
        EXPECT_LT(result["image_rel_mse"].get<double>(), FirstLoss()) << run;
      }
    }
  }

  // Runs one estimate into out/<name> and checks what every start must give:
  // exit 0, finite parameters inside the bounds, finite losses, no rejected
  // step. Returns result.json.
  json Estimate(const std::string& name, const std::string& solver, const std::string& init,
                const std::string& extra = "") {
    out_ = dir_ / "out" / name;
    const testing::CommandResult r =
        Run(std::string(solver) + " --scene " + scene_ + " --truth " + truth_ + " --init " + init + " --out " +
            out_.string() + " --target-spp 256 --eval-spp " + std::to_string(kEvalSpp) + extra);
    EXPECT_EQ(r.status, 0) << r.err;
    const json result = json::parse(ReadText(out_ / "result.json"));
    for (int i = 0; i < kNumFurParams; ++i) {
      const std::string p(kFurParamNames[i]);
      const double v = result["params"][p].get<double>();
      EXPECT_TRUE(std::isfinite(v)) << name << " " << p;
      EXPECT_GE(v, kFurParamBounds[i].lower) << name << " " << p;
      EXPECT_LE(v, kFurParamBounds[i].upper) << name << " " << p;
    }
    EXPECT_FALSE(result.contains("notes")) << name << ": " << result["notes"].dump();
    EXPECT_TRUE(std::isfinite(result["image_rel_mse"].get<double>())) << name;
    const std::string history = ReadText(out_ / "history.csv");
    EXPECT_EQ(history.find("nan"), std::string::npos) << name;
    EXPECT_EQ(history.find("inf"), std::string::npos) << name;
    return result;
  }

  // The loss of the first history row: the subset's loss at the start.
  double FirstLoss() const {
    const std::string history = ReadText(out_ / "history.csv");
    const size_t row = history.find('\n') + 1;
    const size_t comma = history.find(',', row);
    return std::stod(history.substr(comma + 1, history.find(',', comma + 1) - comma - 1));
  }

  fs::path out_;
};

// Every parameter on a bound, at the two opposite corners of the box.
TEST_F(EstimateStart, OnTheBoundsWorks) { ExpectStartsOnTheBoundsWork(); }

// The same with a truth the project was not tuned for (LM from corner_b
// drifted to a 100x worse fit here before its value and variation paths
// were decorrelated).
TEST_F(EstimateStart, OnTheBoundsWorksForAnotherTruth) {
  FurParams<double> truth;
  truth.v = {2.0, 8.0, 15.0, 1.55, 1.0, 0.5, 1.0, 1.0, 1.0, 0.3};
  UseTruth(truth);
  ExpectStartsOnTheBoundsWork();
}

// At the truth, an estimator cannot fit the target better than the truth
// itself; a good one does not fit it much worse. The truth's own error m0
// (a render at the truth, another seed, the same samples) is a mean over the
// ~36 covered pixels of squared noise: relative spread ~ sqrt(2 / 36) ~ 0.24,
// so 2 m0 is four of its standard deviations above its mean. Each run also
// wanders from the truth by its own noise: of single Adam runs (seeds 1-20),
// 3 ended above 2 m0 without defensive sampling and 4 with it (its normalised
// steps do not shrink at the optimum), of single LM runs 1 in 10 (seeds 1-10).
// So the median of five seeds must stay below it (a seed's 20% gives the
// median a 6% chance of failing).
TEST_F(EstimateStart, AtTheTruthWorks) {
  for (const auto& [name, solver] : {std::pair{"lm", kLm}, std::pair{"adam", kAdam}}) {
    std::vector<double> errors;
    for (int seed = 1; seed <= 5; ++seed) {
      const json result = Estimate(std::string(name) + "_truth_" + std::to_string(seed), solver,
                                   truth_, " --seed " + std::to_string(seed));
      errors.push_back(result["image_rel_mse"].get<double>());
    }
    std::nth_element(errors.begin(), errors.begin() + 2, errors.end());
    const std::string truth_image = (out_ / "truth_render.exr").string();
    const testing::CommandResult r = Run("render --scene " + scene_ + " --params " + truth_ + " --spp " +
                                         std::to_string(kEvalSpp) + " --seed 77 -o " + truth_image);
    ASSERT_EQ(r.status, 0) << r.err;
    const Image target = ReadLuminanceImage((out_ / "target.exr").string(), 8, 8);
    const double m0 = ImageRelMse(ReadLuminanceImage(truth_image, 8, 8), target);
    EXPECT_LT(errors[2], 2.0 * m0) << name << ": median of five seeds; truth's own error " << m0;
  }
}

}  // namespace
}  // namespace hairceres
