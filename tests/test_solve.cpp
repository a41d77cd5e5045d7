// The solver library's pieces on known inputs: the stopping rule and the tail
// average, Adam's step, the probe loss, the Pareto front, trajectories, the
// run record's round trip and the target cache's key.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "cost/parameter_block.h"
#include "report/pareto.h"
#include "report/speedup.h"
#include "report/trajectory.h"
#include "solve/adam.h"
#include "solve/lm.h"
#include "solve/probe.h"
#include "solve/run_record.h"
#include "solve/target_cache.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;

// Iterates that step by `step` of each range per iterate from the seed's start.
std::vector<FurParams<double>> Drifting(int n, double step) {
  std::vector<FurParams<double>> iterates;
  FurParams<double> x = SeedInitial();
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < kNumFurParams; ++i) x[i] += step * kFurParamBounds[i].range();
    iterates.push_back(x);
  }
  return iterates;
}

TEST(StoppingRule, SettlesWhenTheLastTwoWindowsAgree) {
  // The windows' means differ by window * step of each range.
  EXPECT_TRUE(TailHasSettled(Drifting(12, 0.0008), {}, 6, 0.005));   // 0.0048 < 0.005
  EXPECT_FALSE(TailHasSettled(Drifting(12, 0.0009), {}, 6, 0.005));  // 0.0054 > 0.005
  EXPECT_FALSE(TailHasSettled(Drifting(11, 0.0), {}, 6, 0.005));     // not two windows yet
  EXPECT_FALSE(TailHasSettled(Drifting(12, 0.0), {}, 0, 0.005));     // window 0: never
}

TEST(StoppingRule, FixedParametersDoNotCount) {
  std::vector<FurParams<double>> iterates = Drifting(12, 0.0);
  for (size_t k = 0; k < iterates.size(); ++k) iterates[k][kKappa] = 0.01 * double(k);
  EXPECT_FALSE(TailHasSettled(iterates, {}, 6, 0.005));
  EXPECT_TRUE(TailHasSettled(iterates, {kKappa}, 6, 0.005));
}

// The norm test's subset: n Var(g) / |g|^2 / theta^2 pixels, never fewer
// than now, at most the maximum (also for an infinite or NaN noise).
TEST(SubsetGrowth, AsksForThePixelsThatBringTheGradientErrorBelowTheta) {
  const double theta2 = kNormTestTheta * kNormTestTheta;
  EXPECT_EQ(SubsetGrowth(16, 2.0 * theta2, 128), 32);
  EXPECT_EQ(SubsetGrowth(16, 2.01 * theta2, 128), 33);   // rounded up
  EXPECT_EQ(SubsetGrowth(40, 0.1 * theta2, 128), 40);    // never shrinks
  EXPECT_EQ(SubsetGrowth(16, 100.0 * theta2, 128), 128);  // at most the maximum
  EXPECT_EQ(SubsetGrowth(16, std::numeric_limits<double>::infinity(), 128), 128);
  EXPECT_EQ(SubsetGrowth(16, std::numeric_limits<double>::quiet_NaN(), 128), 128);
  EXPECT_EQ(SubsetGrowth(128, 0.5, 128), 128);
}

TEST(TailAverage, MeansTheLastThirdAndKeepsFixedParameters) {
  const FurParams<double> init = SeedInitial();
  std::vector<FurParams<double>> iterates(9, init);
  for (int k = 0; k < 9; ++k) {
    iterates[k][kEta] = 1.1 + 0.01 * k;
    iterates[k][kG] = 0.9;  // drifted, but fixed below
  }
  const FurParams<double> mean = TailAverage(iterates, init, {kG});
  EXPECT_DOUBLE_EQ(mean[kEta], 1.1 + 0.01 * 7);  // iterates 6, 7, 8
  EXPECT_EQ(mean[kG], init[kG]);
  EXPECT_EQ(TailAverage({}, init, {}).v, init.v);
  // Clamped to the bounds.
  std::vector<FurParams<double>> outside(1, init);
  outside[0][kAlpha] = 11.0;
  EXPECT_EQ(TailAverage(outside, init, {})[kAlpha], kFurParamBounds[kAlpha].upper);
}

// The scatter is the sample sd over the same iterates: null for fixed
// parameters and below two of them.
TEST(TailScatter, IsTheSdOfTheAveragedIteratesAndNullBelowTwo) {
  const FurParams<double> init = SeedInitial();
  std::vector<FurParams<double>> iterates(9, init);
  for (int k = 0; k < 9; ++k) iterates[k][kEta] = 1.1 + 0.01 * k;
  const auto sd = TailScatter(iterates, {kG});
  ASSERT_TRUE(sd[kEta]);
  EXPECT_NEAR(*sd[kEta], 0.01, 1e-12);  // 1.16, 1.17, 1.18
  ASSERT_TRUE(sd[kAlpha]);
  EXPECT_EQ(*sd[kAlpha], 0.0);
  EXPECT_FALSE(sd[kG]);
  EXPECT_FALSE(TailScatter(std::vector<FurParams<double>>(5, init), {})[kEta]);  // a tail of one
  EXPECT_TRUE(TailScatter(std::vector<FurParams<double>>(6, init), {})[kEta]);
}

TEST(LmStarts, TheStartTheCentreThenRandomPointsInsideTheBoundsWithFixedParametersKept) {
  const FurParams<double> init = SeedInitial();
  const std::vector<FurParams<double>> starts = LmStarts(init, {kG}, 5, 7);
  ASSERT_EQ(starts.size(), 5u);
  EXPECT_EQ(starts[0].v, init.v);
  for (int i = 0; i < kNumFurParams; ++i) {
    const ParamBounds& b = kFurParamBounds[i];
    if (i != kG) EXPECT_DOUBLE_EQ(starts[1][i], 0.5 * (b.lower + b.upper));
    for (const FurParams<double>& s : starts) {
      EXPECT_GE(s[i], b.lower);
      EXPECT_LE(s[i], b.upper);
    }
  }
  for (const FurParams<double>& s : starts) EXPECT_EQ(s[kG], init[kG]);
  // The random ones differ from each other and from the start, and repeat for a seed.
  EXPECT_NE(starts[2][kAlpha], starts[3][kAlpha]);
  EXPECT_NE(starts[2][kEta], init[kEta]);
  EXPECT_EQ(LmStarts(init, {kG}, 5, 7)[4].v, starts[4].v);
  EXPECT_NE(LmStarts(init, {kG}, 5, 8)[4].v, starts[4].v);
  EXPECT_EQ(LmStarts(init, {}, 1, 7).size(), 1u);
}

// The broad-lobe floor falls linearly from broad_floor of each roughness's
// range to its lower bound, and holds only beta_m and beta_n.
TEST(LobeWidthFloor, FallsLinearlyToTheBoundsOverTheBroadIterations) {
  LmOptions o;
  o.broad_outer = 10;
  o.broad_floor = 0.3;
  for (int k : {0, 5, 9, 10, 40}) {
    const FurParams<double> floor = LobeWidthFloor(o, k);
    const double left = k < 10 ? 1.0 - k / 10.0 : 0.0;
    for (int i = 0; i < kNumFurParams; ++i) {
      const ParamBounds& b = kFurParamBounds[i];
      const double expected = (i == kBetaM || i == kBetaN) ? b.lower + 0.3 * b.range() * left : b.lower;
      EXPECT_NEAR(floor[i], expected, 1e-12) << kFurParamNames[i] << " at " << k;
    }
  }
  EXPECT_NEAR(LobeWidthFloor(o, 0)[kBetaN], 0.5 + 0.3 * 59.5, 1e-12);
  o.broad_outer = 0;  // off: the spec's bounds from the first iteration
  EXPECT_EQ(LobeWidthFloor(o, 0)[kBetaM], kFurParamBounds[kBetaM].lower);
}

// By default broad lobes first takes 30% of the outer iterations, whatever
// their number; an explicit count (0 included) wins.
TEST(LobeWidthFloor, TakesItsShareOfTheOuterIterationsByDefault) {
  LmOptions o;
  EXPECT_EQ(o.BroadOuter(), 15);  // of the default 50
  o.max_outer = 16;
  EXPECT_EQ(o.BroadOuter(), 5);
  EXPECT_GT(LobeWidthFloor(o, 4)[kBetaN], kFurParamBounds[kBetaN].lower);
  EXPECT_EQ(LobeWidthFloor(o, 5)[kBetaN], kFurParamBounds[kBetaN].lower);
  o.max_outer = 1;
  EXPECT_EQ(o.BroadOuter(), 0);
  o.broad_outer = 0;
  o.max_outer = 50;
  EXPECT_EQ(o.BroadOuter(), 0);
  EXPECT_EQ(LobeWidthFloor(o, 0)[kBetaM], kFurParamBounds[kBetaM].lower);
}

// The ten parameters as Adam's vector, with their bounds.
std::vector<AdamBounds> FurBounds() {
  std::vector<AdamBounds> bounds;
  for (const ParamBounds& b : kFurParamBounds) bounds.push_back({b.lower, b.upper});
  return bounds;
}

TEST(AdamStep, FirstStepMovesEachFreeParameterByTheRateOfItsRange) {
  // Bias-corrected, the first step is -lr * range * sign(g) (to 1e-8).
  const FurParams<double> start = SeedInitial();
  std::vector<double> x(start.v.begin(), start.v.end());
  std::vector<double> grad(kNumFurParams);
  for (int i = 0; i < kNumFurParams; ++i) grad[i] = (i % 2 ? 1.0 : -1.0) * (1.0 + i);
  AdamMoments moments(kNumFurParams);
  moments.Step(grad, 0, 0.01, FurBounds(), FreeParameters({kKappa}), &x);
  for (int i = 0; i < kNumFurParams; ++i) {
    const double expected = i == kKappa ? 0.0 : -0.01 * kFurParamBounds[i].range() * (grad[i] > 0 ? 1.0 : -1.0);
    const double moved = std::clamp(start[i] + expected, kFurParamBounds[i].lower, kFurParamBounds[i].upper);
    EXPECT_NEAR(x[i], moved, 1e-8 * kFurParamBounds[i].range()) << kFurParamNames[i];
  }
  EXPECT_EQ(x[kKappa], start[kKappa]);
}

TEST(AdamStep, ASteadyGradientKeepsTheStepAndASignFlipShrinksIt) {
  const double eta = SeedInitial()[kEta];
  std::vector<double> x(kNumFurParams, 0.0), y(kNumFurParams, 0.0);
  x[kEta] = y[kEta] = eta;
  AdamMoments steady(kNumFurParams), flipping(kNumFurParams);
  const std::vector<int> free = {kEta};
  for (int t = 0; t < 3; ++t) steady.Step(std::vector<double>(kNumFurParams, 1.0), t, 0.001, FurBounds(), free, &x);
  EXPECT_NEAR(eta - x[kEta], 3 * 0.001 * kFurParamBounds[kEta].range(), 1e-9);
  for (int t = 0; t < 3; ++t) {
    flipping.Step(std::vector<double>(kNumFurParams, t % 2 ? -1.0 : 1.0), t, 0.001, FurBounds(), free, &y);
  }
  EXPECT_LT(std::abs(eta - y[kEta]), 1.5 * 0.001 * kFurParamBounds[kEta].range());
}

TEST(AdamStep, TheRateDecaysAsConfigured) {
  AdamOptions o;
  o.lr = 0.02;
  o.lr_decay_steps = 25;
  EXPECT_DOUBLE_EQ(AdamLearningRate(o, 0), 0.02);
  EXPECT_DOUBLE_EQ(AdamLearningRate(o, 25), 0.01);
  o.lr_decay_steps = 0;
  EXPECT_DOUBLE_EQ(AdamLearningRate(o, 1000), 0.02);
}

TEST(ProbeLoss, IsTheCoveredFractionOfTheMeanCrossTerm) {
  const std::vector<double> t = {0.0, 1.0, 2.0};
  const std::vector<double> a = {0.1, 1.5, 2.0}, b = {0.3, 0.5, 1.0};
  // (t - a)(t - b) / (t^2 + 0.01): 0.03 / 0.01, -0.25 / 1.01, 0.
  const double expected = 0.5 * (3.0 - 0.25 / 1.01 + 0.0) / 3.0;
  EXPECT_NEAR(ProbeLoss(t, a, b, 0.5), expected, 1e-12);
  // Identical estimates give the squared error; a non-finite pixel is left out.
  EXPECT_NEAR(ProbeLoss({1.0}, {1.1}, {1.1}, 1.0), 0.01 / 1.01, 1e-12);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NEAR(ProbeLoss({1.0, 1.0}, {1.1, nan}, {1.1, 1.0}, 1.0), 0.01 / 1.01, 1e-12);
  EXPECT_TRUE(std::isnan(ProbeLoss({1.0}, {nan}, {1.0}, 1.0)));
}

TEST(ParetoFront, KeepsThePointsNoOtherBeatsInBoth) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> cost = {3, 1, 2, 4, 2, nan, 5};
  const std::vector<double> error = {0.5, 1.0, 0.8, 0.5, 0.9, 0.1, 0.2};
  EXPECT_EQ(ParetoFront(cost, error), (std::vector<size_t>{1, 2, 0, 6}));
  EXPECT_TRUE(ParetoFront({}, {}).empty());
}

TEST(Trajectory, StartsAtTheInitialValuesAndEndsAtTheResult) {
  RunRecord run;
  run.init = SeedInitial();
  run.params = SeedTruth();
  run.wall_seconds = 9.0;
  for (int k = 0; k < 3; ++k) {
    FurParams<double> p = SeedInitial();
    p[kEta] = 1.3 + 0.1 * k;
    run.history.push_back({2.0 * (k + 1), 0.0, p});
  }
  const Trajectory t = TrajectoryOf(run);
  EXPECT_EQ(t.seconds, (std::vector<double>{0.0, 2.0, 4.0, 9.0}));
  ASSERT_EQ(t.params.size(), 4u);
  EXPECT_EQ(t.params[0].v, run.init.v);
  EXPECT_DOUBLE_EQ(t.params[1][kEta], 1.4);  // the iterate logged by the next row
  EXPECT_EQ(t.params[3].v, run.params.v);
  Trajectory probed = t;
  probed.loss = {0.5, 0.2, 0.05, 0.1};
  EXPECT_EQ(TimeToReach(LossOf(probed), 0.2), 2.0);
  EXPECT_EQ(TimeToReach(LossOf(probed), 0.1), 4.0);
  EXPECT_FALSE(TimeToReach(LossOf(probed), 0.01));
  const MeasuredTrajectory errors = ParamErrorOf(t, SeedTruth(), {});
  EXPECT_DOUBLE_EQ(errors.value.back(), 0.0);  // the result is the truth
  EXPECT_GT(errors.value.front(), 0.0);
  EXPECT_EQ(Thinned(t, 40).seconds, t.seconds);
}

// Hand-made trajectories of a measure: (seconds, value) pairs.
MeasuredTrajectory Measured(std::vector<std::pair<double, double>> points) {
  MeasuredTrajectory m;
  for (const auto& [t, v] : points) {
    m.seconds.push_back(t);
    m.value.push_back(v);
  }
  return m;
}

TEST(Speedup, PerSeedAndTheMedianWithLowerBounds) {
  // Seed 1: Adam reaches 0.1 at 100 s, LM at 5 s (20x). Seed 2: 300 s and
  // 10 s (30x). Seed 3: Adam never does within its 600 s, LM at 12 s: at least 50x.
  const std::vector<MeasuredTrajectory> adam = {Measured({{0, 1.0}, {100, 0.1}, {600, 0.08}}),
                                                Measured({{0, 1.0}, {300, 0.09}}),
                                                Measured({{0, 1.0}, {599, 0.2}})};
  const std::vector<MeasuredTrajectory> lm = {Measured({{0, 1.0}, {5, 0.1}}), Measured({{0, 1.0}, {10, 0.05}}),
                                              Measured({{0, 1.0}, {12, 0.1}})};
  const Speedup s = SpeedupAt(0.1, {1, 2, 3}, adam, lm, 600.0);
  ASSERT_EQ(s.per_seed.size(), 3u);
  EXPECT_DOUBLE_EQ(*s.per_seed[0].speedup, 20.0);
  EXPECT_DOUBLE_EQ(*s.per_seed[1].speedup, 30.0);
  EXPECT_DOUBLE_EQ(*s.per_seed[2].speedup, 50.0);
  EXPECT_FALSE(s.per_seed[1].lower_bound);
  EXPECT_TRUE(s.per_seed[2].lower_bound);
  EXPECT_FALSE(s.per_seed[2].adam_seconds);
  EXPECT_DOUBLE_EQ(*s.median, 30.0);
  // The lower bound sits above the median: the median stands as it is.
  EXPECT_FALSE(s.lower_bound);
  // At 0.085 only seed 1's Adam gets there (at 600 s) and only seed 2's LM
  // (at 10 s): 0 (LM bought nothing), at least 60, and none for seed 3. The
  // median 30 of 0 and 60 is a lower bound, since 60 is.
  const Speedup low = SpeedupAt(0.085, {1, 2, 3}, adam, lm, 600.0);
  EXPECT_FALSE(low.per_seed[0].lm_seconds);   // LM seed 1 stops at 0.1
  EXPECT_DOUBLE_EQ(*low.per_seed[0].speedup, 0.0);  // LM never got there: it bought nothing
  EXPECT_DOUBLE_EQ(*low.per_seed[1].speedup, 60.0);
  EXPECT_TRUE(low.per_seed[1].lower_bound);
  EXPECT_FALSE(low.per_seed[2].speedup);      // neither got there
  EXPECT_DOUBLE_EQ(*low.median, 30.0);        // of 0 and 60
  EXPECT_TRUE(low.lower_bound);
  EXPECT_FALSE(low.at_start);
}

// A level the start is already at (Adam ended no better than where both
// began, as the parameter error of the default compare did): no speed-up,
// rather than a ratio of zeros.
TEST(Speedup, ALevelTheStartIsAtHasNoSpeedup) {
  const std::vector<MeasuredTrajectory> adam = {Measured({{0, 0.143}, {600, 0.147}}),
                                                Measured({{0, 0.143}, {600, 0.150}})};
  const std::vector<MeasuredTrajectory> lm = {Measured({{0, 0.143}, {5, 0.15}, {100, 0.05}}),
                                              Measured({{0, 0.143}, {100, 0.04}})};
  const Speedup s = SpeedupAt(0.147, {1, 2}, adam, lm, 600.0);
  EXPECT_TRUE(s.at_start);
  EXPECT_FALSE(s.median);
  for (const SeedSpeedup& one : s.per_seed) {
    EXPECT_DOUBLE_EQ(*one.lm_seconds, 0.0);
    EXPECT_FALSE(one.speedup);
  }
  // Below the start the ratio is back.
  const Speedup below = SpeedupAt(0.1, {1, 2}, adam, lm, 600.0);
  EXPECT_FALSE(below.at_start);
  EXPECT_DOUBLE_EQ(*below.median, 6.0);  // 600 / 100 for both, lower bounds
  EXPECT_TRUE(below.per_seed[0].lower_bound);
}

TEST(Speedup, MedianAndMedianTrajectory) {
  EXPECT_FALSE(Median({}));
  EXPECT_DOUBLE_EQ(*Median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(*Median({4, 1, 3, 2}), 2.5);
  const std::vector<MeasuredTrajectory> t = {Measured({{0, 1.0}, {10, 0.5}}), Measured({{0, 2.0}, {5, 0.2}}),
                                             Measured({{0, 3.0}, {20, 0.1}})};
  const std::vector<double> m = MedianTrajectory(t, {0.0, 6.0, 15.0, 30.0});
  EXPECT_DOUBLE_EQ(m[0], 2.0);  // 1, 2, 3
  EXPECT_DOUBLE_EQ(m[1], 1.0);  // 1, 0.2, 3
  EXPECT_DOUBLE_EQ(m[2], 0.5);  // 0.5, 0.2, 3
  EXPECT_DOUBLE_EQ(m[3], 0.2);  // 0.5, 0.2, 0.1
  EXPECT_TRUE(std::isnan(MedianTrajectory(t, {-1.0})[0]));
}

class RunRecordTest : public testing::TempDirTest {};

TEST_F(RunRecordTest, WritesAndReadsBackEveryField) {
  RunRecord r;
  r.solver = Solver::kAdam;
  r.params = SeedTruth();
  r.init = SeedInitial();
  r.truth = SeedTruth();
  r.uncertainty[kEta] = 0.01;
  r.image_rel_mse = 0.004;
  r.wall_seconds = 12.5;
  r.iterations = 3;
  r.settings = {{"scene", "s.json"}, {"eval_spp", 16}};
  r.fixed = {"g"};
  r.frozen_by_effects = {"sigma_m_a"};
  r.undetermined = {"kappa"};
  r.verdict[kKappa] = Verdict::kUndetermined;
  r.verdict[kEta] = Verdict::kWeak;
  r.verdict[kG] = Verdict::kFixed;
  r.notes = {"a note"};
  r.history = {{1.0 / 3.0, 0.5, SeedInitial()}, {2.0, 0.25, SeedTruth()}};
  r.history[0].params[kEta] = 1.0 / 7.0 + 1.0;
  WriteRunRecord(dir_, r);
  const RunRecord back = ReadRunRecord(dir_);
  EXPECT_EQ(back.solver, Solver::kAdam);
  EXPECT_EQ(back.params.v, r.params.v);
  EXPECT_EQ(back.init.v, r.init.v);
  ASSERT_TRUE(back.truth);
  EXPECT_EQ(back.uncertainty[kEta], 0.01);
  EXPECT_FALSE(back.uncertainty[kAlpha]);
  EXPECT_EQ(back.image_rel_mse, 0.004);
  EXPECT_FALSE(back.init_image_rel_mse);
  EXPECT_EQ(back.scene(), "s.json");
  EXPECT_EQ(back.NotEstimated(), (std::vector<std::string>{"g", "sigma_m_a"}));
  EXPECT_EQ(back.undetermined, r.undetermined);
  EXPECT_EQ(back.verdict, r.verdict);
  EXPECT_EQ(back.notes, r.notes);
  ASSERT_EQ(back.history.size(), 2u);
  EXPECT_EQ(back.history[0].seconds, r.history[0].seconds);  // bit for bit
  EXPECT_EQ(back.history[0].params.v, r.history[0].params.v);
  EXPECT_EQ(back.ParamRmsError(), 0.0);
  // A result.json serves where a parameter file is asked for.
  EXPECT_EQ(LoadParamsOrResult((dir_ / "result.json").string()).params.v, r.params.v);
}

TEST_F(RunRecordTest, NonFiniteFiguresAreWrittenAsNullAndAMissingFileIsNamed) {
  RunRecord r;
  r.params = r.init = SeedInitial();
  r.image_rel_mse = std::numeric_limits<double>::quiet_NaN();
  WriteRunRecord(dir_, r);
  EXPECT_EQ(testing::ReadText((dir_ / "result.json").string()).find("NaN"), std::string::npos);
  EXPECT_FALSE(ReadRunRecord(dir_).image_rel_mse);
  fs::remove(dir_ / "history.csv");
  try {
    ReadRunRecord(dir_);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("history.csv"), std::string::npos) << e.what();
  }
}

TEST(TargetKey, ChangesWithEverythingThatChangesTheTarget) {
  TargetKey key;
  key.scene_text = "{}";
  key.spp = 64;
  key.seed = 7;
  key.effects = "R TT";
  key.defensive = 0.1;
  key.truth = SeedTruth();
  const TargetCache cache("/nonexistent");
  const fs::path path = cache.PathOf(key);
  EXPECT_EQ(cache.PathOf(key), path);
  EXPECT_EQ(key.Text().rfind(TargetKey::kVersion, 0), 0u);
  std::vector<TargetKey> changed(6, key);
  changed[0].scene_text = "{ }";
  changed[1].view = 1;
  changed[2].spp = 65;
  changed[3].effects = "R";
  changed[4].defensive = 0.0;
  changed[5].truth[kG] += 1e-12;
  for (const TargetKey& k : changed) EXPECT_NE(cache.PathOf(k), path) << k.Text();
  EXPECT_FALSE(cache.Load(key, 4, 4));
}

}  // namespace
}  // namespace hairceres
