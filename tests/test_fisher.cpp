// The Fisher information's linear algebra on hand-made matrices (bounds,
// verdicts, a singular one, an exposure marginalised out, the box's prior,
// the jackknife of the bound's own noise), and on the tiny
// scene: the bound against the scatter of many independent estimates.
#include <cmath>
#include <fstream>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "cost/image_metric.h"
#include "cost/parameter_block.h"
#include "cost/pixel_residual.h"
#include "solve/experiment.h"
#include "solve/fisher.h"
#include "test_support.h"

namespace hairceres {
namespace {

Eigen::MatrixXd Diagonal(const std::array<double, kNumFurParams>& d, int exposures = 0) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(kNumFurParams + exposures, kNumFurParams + exposures);
  for (int i = 0; i < kNumFurParams; ++i) m(i, i) = d[i];
  for (int g = 0; g < exposures; ++g) m(kNumFurParams + g, kNumFurParams + g) = 1.0;
  return m;
}

TEST(FisherBounds, DiagonalInformationGivesOneOverItsRoot) {
  // Information 1 / sd^2 in range units: sd 1%, 5% and 20% of the range.
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  d[kEta] = 1.0 / (0.05 * 0.05);
  d[kKappa] = 1.0 / (0.2 * 0.2);
  const Eigen::MatrixXd f = Diagonal(d);
  const FisherBounds b = SandwichBounds(f, f, {kG}, 0.0);
  EXPECT_NEAR(*b.percent[kAlpha], 1.0, 1e-9);
  EXPECT_NEAR(*b.sd[kAlpha], 0.01 * kFurParamBounds[kAlpha].range(), 1e-9);
  EXPECT_NEAR(*b.percent[kEta], 5.0, 1e-9);
  EXPECT_NEAR(*b.percent[kKappa], 20.0, 1e-9);
  EXPECT_EQ(b.verdict[kAlpha], Verdict::kDetermined);
  EXPECT_EQ(b.verdict[kEta], Verdict::kWeak);
  EXPECT_EQ(b.verdict[kKappa], Verdict::kUndetermined);
  EXPECT_EQ(b.verdict[kG], Verdict::kFixed);
  EXPECT_FALSE(b.percent[kG]);
  EXPECT_FALSE(b.singular);
  // Nine free directions, the weakest (kappa) first.
  ASSERT_EQ(b.eigen.size(), 9u);
  EXPECT_NEAR(*b.eigen.front().bound_percent, 20.0, 1e-9);
  EXPECT_NEAR(std::abs(b.eigen.front().vector[kKappa]), 1.0, 1e-12);
  EXPECT_NEAR(b.eigen.front().value, 25.0, 1e-9);
}

TEST(FisherBounds, VerdictThresholds) {
  EXPECT_EQ(VerdictOf(2.0), Verdict::kDetermined);
  EXPECT_EQ(VerdictOf(2.0001), Verdict::kWeak);
  EXPECT_EQ(VerdictOf(10.0), Verdict::kWeak);
  EXPECT_EQ(VerdictOf(10.01), Verdict::kUndetermined);
  EXPECT_EQ(VerdictOf(std::nullopt), Verdict::kUndetermined);
  for (Verdict v : {Verdict::kDetermined, Verdict::kWeak, Verdict::kUndetermined, Verdict::kFixed}) {
    EXPECT_EQ(VerdictFromName(VerdictName(v)), v);
  }
}

TEST(FisherBounds, CorrelationWidensTheMarginalBound) {
  // Two parameters of unit information and correlation rho: the marginal
  // variance is 1 / (1 - rho^2), the directions' variances 1 / (1 -+ rho).
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  d[kAlpha] = d[kBetaM] = 100.0;
  Eigen::MatrixXd f = Diagonal(d);
  const double rho = 0.96;
  f(kAlpha, kBetaM) = f(kBetaM, kAlpha) = rho * 100.0;
  const FisherBounds b = SandwichBounds(f, f, {}, 0.0);
  EXPECT_NEAR(*b.percent[kAlpha], 10.0 / std::sqrt(1.0 - rho * rho), 1e-9);
  EXPECT_NEAR(*b.eigen.front().bound_percent, 10.0 / std::sqrt(1.0 - rho), 1e-9);
  EXPECT_NEAR(std::abs(b.eigen.front().vector[kAlpha]), std::sqrt(0.5), 1e-9);
}

TEST(FisherBounds, WithoutThePriorSingularInformationHasNoBoundWhereItIsBlind) {
  // kappa and sigma_m_s enter only through their sum: that direction is
  // determined, their difference not at all.
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  d[kKappa] = d[kSigmaMS] = 1e4;
  Eigen::MatrixXd f = Diagonal(d);
  f(kKappa, kSigmaMS) = f(kSigmaMS, kKappa) = 1e4;
  const FisherBounds b = SandwichBounds(f, f, {}, 0.0);
  EXPECT_TRUE(b.singular);
  EXPECT_FALSE(b.percent[kKappa]);
  EXPECT_FALSE(b.percent[kSigmaMS]);
  EXPECT_EQ(b.verdict[kKappa], Verdict::kUndetermined);
  EXPECT_EQ(b.verdict[kSigmaMS], Verdict::kUndetermined);
  EXPECT_NEAR(*b.percent[kAlpha], 1.0, 1e-9);  // the others keep theirs
  EXPECT_FALSE(b.eigen.front().bound_percent);  // the blind direction first
  EXPECT_NEAR(std::abs(b.eigen.front().vector[kKappa]), std::sqrt(0.5), 1e-9);
  // A negative eigenvalue (the cross estimator's noise) is no information either.
  f(kKappa, kSigmaMS) = f(kSigmaMS, kKappa) = 1.01e4;
  EXPECT_FALSE(SandwichBounds(f, f, {}, 0.0).percent[kKappa]);
}

TEST(FisherBounds, TheBoxBoundsABlindDirectionAndLeavesTheOthers) {
  // The singular case above with the box's prior (van Trees, F + 12 I): the
  // blind difference of kappa and sigma_m_s has the box's variance 1 / 12,
  // their determined sum 1 / (2e4 + 12); each has half of each.
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  Eigen::MatrixXd f = Diagonal(d);
  f(kKappa, kSigmaMS) = f(kSigmaMS, kKappa) = 1e4;
  const double p = kBoxPriorInformation;
  const FisherBounds b = SandwichBounds(f, f, {});
  EXPECT_TRUE(b.singular);
  ASSERT_TRUE(b.percent[kKappa]);
  EXPECT_NEAR(*b.percent[kKappa], 100.0 * std::sqrt(0.5 / p + 0.5 / (2e4 + p)), 1e-9);
  EXPECT_NEAR(*b.percent[kSigmaMS], *b.percent[kKappa], 1e-9);
  EXPECT_EQ(b.verdict[kKappa], Verdict::kUndetermined);
  EXPECT_NEAR(*b.percent[kAlpha], 100.0 / std::sqrt(1e4 + p), 1e-9);
  EXPECT_NEAR(*b.eigen.front().bound_percent, 100.0 / std::sqrt(p), 1e-9);
  // Noise that makes the difference's eigenvalue negative is clipped to none.
  f(kKappa, kSigmaMS) = f(kSigmaMS, kKappa) = 1.01e4;
  const FisherBounds noisy = SandwichBounds(f, f, {});
  EXPECT_NEAR(*noisy.percent[kKappa], 100.0 * std::sqrt(0.5 / p + 0.5 / (2.01e4 + p)), 1e-9);
}

TEST(FisherBounds, ThePriorOfAWellWeightedLossIsTheVanTreesBound) {
  // Weights proportional to 1 / v: H = F / c and M = F / c^2 for any scale c,
  // so the sandwich with the prior is (F + P)^-1 whatever c is.
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(kNumFurParams, kNumFurParams);
  for (int r = 0; r < kNumFurParams; ++r) {
    for (int c = 0; c < kNumFurParams; ++c) a(r, c) = normal(rng);
  }
  const Eigen::MatrixXd f = a * a.transpose() * 50.0;
  const Eigen::MatrixXd expected =
      (f + kBoxPriorInformation * Eigen::MatrixXd::Identity(kNumFurParams, kNumFurParams)).inverse();
  for (double c : {1.0, 0.01, 300.0}) {
    const FisherBounds b = SandwichBounds(f / c, f / (c * c), {});
    for (int i = 0; i < kNumFurParams; ++i) {
      ASSERT_TRUE(b.percent[i]) << kFurParamNames[i];
      EXPECT_NEAR(*b.percent[i] / (100.0 * std::sqrt(expected(i, i))), 1.0, 1e-8) << kFurParamNames[i] << " c " << c;
    }
  }
}

TEST(FisherBounds, TheJackknifeSdIsTheBoundsScatterOverIndependentSums) {
  // 16 independent groups of information along alpha, each F / 16 times
  // (1 + 0.4 z), the replicates the sums without one group: over 2000
  // independent sets, the mean jackknife sd of the bound against the sd of
  // the bound itself. Both are estimated: the tolerance is four times their
  // combined standard error (the jackknife's own bias is of second order
  // here, the bound nearly linear in the noise).
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  const int sets = 2000, k = kFisherGroups;
  std::vector<double> bounds, sds;
  for (int s = 0; s < sets; ++s) {
    std::vector<Eigen::MatrixXd> group, without;
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(kNumFurParams, kNumFurParams);
    for (int g = 0; g < k; ++g) {
      group.push_back(Diagonal(d) / k);
      group.back()(kAlpha, kAlpha) = 400.0 / k * (1.0 + 0.4 * normal(rng));
      sum += group.back();
    }
    for (int g = 0; g < k; ++g) without.push_back((sum - group[g]) * double(k) / double(k - 1));
    const FisherBounds b = JackknifedBounds(sum, sum, without, without, {});
    ASSERT_TRUE(b.percent[kAlpha] && b.percent_sd[kAlpha]);
    bounds.push_back(*b.percent[kAlpha]);
    sds.push_back(*b.percent_sd[kAlpha]);
    EXPECT_TRUE(b.resolved[kBetaM]);  // no noise: sd 0
    EXPECT_NEAR(*b.percent_sd[kBetaM], 0.0, 1e-9);
  }
  const auto mean = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x / double(v.size());
    return m;
  };
  const auto sd_of = [&](const std::vector<double>& v) {
    const double m = mean(v);
    double s = 0.0;
    for (double x : v) s += (x - m) * (x - m);
    return std::sqrt(s / double(v.size() - 1));
  };
  const double scatter = sd_of(bounds), jackknife = mean(sds);
  const double tolerance = 4.0 * std::hypot(scatter / std::sqrt(2.0 * (sets - 1)), sd_of(sds) / std::sqrt(sets));
  EXPECT_NEAR(jackknife, scatter, tolerance);
  // About 5% here (0.4 / sqrt(16) / 2 of the bound): resolved.
  EXPECT_LT(scatter / mean(bounds), kResolvedRelativeSd);
}

TEST(FisherPixel, TheMeanOuterProductCountsOnlyDistinctPaths) {
  using Jet = ceres::Jet<double, kNumFurParams>;
  // Every path alike (no noise): exactly c c^T, with or without a group.
  std::vector<Jet> a(40), b(40);
  for (Jet& j : a) j.a = 2.0, j.v.setConstant(0.5);
  for (Jet& j : b) j.a = 2.0, j.v.setConstant(0.5);
  FisherPixel px = FisherPixel::FromSets(0, a, b);
  const double ra = kFurParamBounds[kAlpha].range(), rg = kFurParamBounds[kG].range();
  for (int without : {-1, 3}) {
    const Eigen::MatrixXd m = UnbiasedMeanOuter(px, without, 3.0, kNumFurParams, kNumFurParams + 1);
    EXPECT_NEAR(m(kAlpha, kG), 1.5 * ra * 1.5 * rg, 1e-9);
    EXPECT_NEAR(m(kNumFurParams, kNumFurParams), 36.0, 1e-9);
  }
  // Two paths, values 1 and 3, one per set: their product 3, never 1^2 or 3^2.
  px = FisherPixel::FromSets(0, std::vector<Jet>{Jet(1.0)}, std::vector<Jet>{Jet(3.0)});
  EXPECT_NEAR(UnbiasedMeanOuter(px, -1, 1.0, kNumFurParams, kNumFurParams + 1)(kNumFurParams, kNumFurParams), 3.0, 1e-12);
  // Without group 0 (both paths) nothing is left.
  EXPECT_TRUE(std::isnan(UnbiasedMeanOuter(px, 0, 1.0, -1, kNumFurParams)(0, 0)));
}

TEST(FisherBounds, AnExposureIsMarginalisedOut) {
  // A log-exposure row correlated with sigma_c_a (a darker cortex looks like
  // a lower exposure): sigma_c_a's bound is that of the full inverse.
  std::array<double, kNumFurParams> d;
  d.fill(1e4);
  d[kSigmaCA] = 400.0;
  Eigen::MatrixXd f = Diagonal(d, 1);
  f(kNumFurParams, kNumFurParams) = 400.0;
  f(kSigmaCA, kNumFurParams) = f(kNumFurParams, kSigmaCA) = -0.8 * 400.0;
  const FisherBounds b = SandwichBounds(f, f, {}, 0.0);
  EXPECT_NEAR(*b.percent[kSigmaCA], 5.0 / std::sqrt(1.0 - 0.64), 1e-9);
  ASSERT_EQ(b.log_exposure_sd.size(), 1u);
  EXPECT_NEAR(*b.log_exposure_sd[0], 0.05 / std::sqrt(1.0 - 0.64), 1e-9);
  // Without the exposure row sigma_c_a would seem four fifths better known.
  const FisherBounds fixed_exposure = SandwichBounds(f.topLeftCorner(kNumFurParams, kNumFurParams),
                                                     f.topLeftCorner(kNumFurParams, kNumFurParams), {}, 0.0);
  EXPECT_NEAR(*fixed_exposure.percent[kSigmaCA], 5.0, 1e-9);
}

TEST(FisherBounds, SandwichOfAMisweightedLoss) {
  // One parameter, two pixels of derivative 1 and target variances 1 and 4,
  // weighted equally: Var = sum w^2 v / (sum w)^2 = 5 / 4, above the
  // Cramér–Rao bound 1 / (1 + 1/4) = 4 / 5.
  Eigen::MatrixXd h = Diagonal({}), m = Diagonal({}), f = Diagonal({});
  const double r2 = std::pow(kFurParamBounds[kEta].range(), 2);
  h(kEta, kEta) = 2.0 * r2;
  m(kEta, kEta) = 5.0 * r2;
  f(kEta, kEta) = 1.25 * r2;
  std::vector<int> fixed;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (i != kEta) fixed.push_back(i);
  }
  EXPECT_NEAR(*SandwichBounds(h, m, fixed, 0.0).sd[kEta], std::sqrt(1.25), 1e-9);
  EXPECT_NEAR(*SandwichBounds(f, f, fixed, 0.0).sd[kEta], std::sqrt(0.8), 1e-9);
}

// TinyScene() (36 covered pixels) with two free parameters, at broad lobes:
// at the seed truth (beta_m 2 degrees under a directional light) a pixel's
// path values are so heavy-tailed that neither the bound's variance estimate
// nor a sample's scatter settles in a test's budget.
FurParams<double> BroadLobes() { return {{3.0, 10.0, 20.0, 1.55, 2.0, 0.4, 1.0, 5.0, 1.0, 0.3}}; }

class FisherScatter : public testing::TempDirTest {
 protected:
  Experiment SetUp2() {
    const std::string scene = (dir_ / "small.json").string(), truth = (dir_ / "truth.json").string();
    std::ofstream(scene) << testing::TinyScene().dump();
    std::ofstream(truth) << FurParamsToJson(BroadLobes()).dump();
    ExperimentOptions o;
    o.scene_path = scene;
    o.init_path = truth;
    o.fix = "alpha,beta_m,beta_n,l,kappa,sigma_m_s,sigma_m_a,g";
    o.load_targets = false;
    return SetUpExperiment(o);
  }
};

// Each pixel's value and Jacobian at the truth from `spp` paths, through
// PixelResidual (target 0, scale 1: residual -I, Jacobian -dI/dp).
void ModelAt(const Experiment& e, const FurParams<double>& p, int spp, uint64_t seed, std::vector<double>* value,
             std::vector<Eigen::Matrix<double, kNumFurParams, 1>>* jacobian) {
  const PathRecords records = TracePixels(e, e.pool, p, spp, seed);
  for (size_t j = 0; j < records.size(); ++j) {
    const PixelResidual residual(records[j], 0.0, 1.0, e.setup.config);
    double r = 0.0, jac[kNumFurParams];
    double* jacobians[1] = {jac};
    const double* params[1] = {p.v.data()};
    ASSERT_TRUE(residual.Evaluate(params, &r, jacobians));
    value->push_back(-r);
    jacobian->push_back(-Eigen::Map<Eigen::Matrix<double, kNumFurParams, 1>>(jac));
  }
}

TEST_F(FisherScatter, TheBoundIsTheScatterOfEstimatesFromNoisyTargets) {
  const Experiment e = SetUp2();
  const FurParams<double> truth = BroadLobes();
  const std::array<int, 2> free = {kEta, kSigmaCA};
  ASSERT_EQ(FreeParameters(e.fixed), std::vector<int>(free.begin(), free.end()));
  constexpr int kTargetSpp = 256, kEstimates = 200;
  // The bound, twice with independent paths: their difference shows its own noise.
  FisherOptions fo;
  fo.spp = 1024;
  fo.target_spp = kTargetSpp;
  fo.progress = false;
  const FisherResult bound = ComputeFisher(e, truth, e.StartExposures(), fo);
  fo.seed = 77;
  const FisherResult again = ComputeFisher(e, truth, e.StartExposures(), fo);
  // The estimator of our loss, linearised at the truth (the bound is a
  // first-order one): a Gauss-Newton step from the truth onto each noisy
  // target, with the metric's weights, on a model of many independent paths
  // common to all targets (its noise then moves every estimate alike).
  std::vector<double> model;
  std::vector<Eigen::Matrix<double, kNumFurParams, 1>> jacobian;
  ModelAt(e, truth, 8192, 0x5eed, &model, &jacobian);
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  for (size_t j = 0; j < model.size(); ++j) {
    const Eigen::Vector2d g(jacobian[j](free[0]), jacobian[j](free[1]));
    normal += RelativeWeight(model[j]) * g * g.transpose();
  }
  std::array<std::vector<double>, 2> estimates;
  for (int k = 0; k < kEstimates; ++k) {
    // A target of kTargetSpp paths per pixel, as a render has.
    const PathRecords target = TracePixels(e, e.pool, truth, kTargetSpp, HashSeed(0x7a, {uint64_t(k)}));
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (size_t j = 0; j < model.size(); ++j) {
      const double t = ReplayPath(*target[j], truth, e.setup.config);
      rhs += RelativeWeight(model[j]) * (t - model[j]) * Eigen::Vector2d(jacobian[j](free[0]), jacobian[j](free[1]));
    }
    const Eigen::Vector2d step = normal.ldlt().solve(rhs);
    for (int a = 0; a < 2; ++a) estimates[a].push_back(truth[free[a]] + step(a));
  }
  for (int a = 0; a < 2; ++a) {
    double mean = 0.0, m2 = 0.0;
    for (double x : estimates[a]) mean += x / kEstimates;
    for (double x : estimates[a]) m2 += (x - mean) * (x - mean);
    const double scatter = std::sqrt(m2 / (kEstimates - 1));
    const int i = free[a];
    ASSERT_TRUE(bound.bounds.sd[i] && again.bounds.sd[i]) << kFurParamNames[i];
    // The sd of a sample sd of n normal draws is sd / sqrt(2 (n - 1)); the
    // bound's own relative noise is about |b1 - b2| / (b1 + b2) * sqrt(2).
    const double b1 = *bound.bounds.sd[i], b2 = *again.bounds.sd[i];
    const double bound_noise = std::abs(b1 - b2) / (b1 + b2) * std::sqrt(2.0);
    const double relative = std::sqrt(1.0 / (2.0 * (kEstimates - 1)) + bound_noise * bound_noise);
    EXPECT_NEAR(b1 / scatter, 1.0, 3.0 * relative)
        << kFurParamNames[i] << ": bound " << b1 << " (again " << b2 << "), scatter " << scatter;
    std::printf("%s: bound %.4g / %.4g, scatter %.4g, tolerance %.3g\n", std::string(kFurParamNames[i]).c_str(), b1,
                b2, scatter, 3.0 * relative);
  }
}

TEST_F(FisherScatter, TheBoundsOwnSdIsItsScatterOverIndependentPaths) {
  // The jackknife over path groups against the bound's scatter over 40
  // independent path seeds. With 2 x 128 paths (8 per group) they agree
  // within three times the combined standard error of the sample sd
  // (1 / sqrt(2 (n - 1))) and of the mean jackknife sd. With 2 x 16 (one path
  // per group) the product of the two sets' noises dominates and the
  // jackknife errs high (Efron-Stein): it must not fall below the scatter.
  const Experiment e = SetUp2();
  constexpr int kSeeds = 40;
  const auto mean_sd = [](const std::vector<double>& v) {
    double m = 0.0, s = 0.0;
    for (double x : v) m += x / double(v.size());
    for (double x : v) s += (x - m) * (x - m);
    return std::make_pair(m, std::sqrt(s / double(v.size() - 1)));
  };
  for (int spp : {128, 16}) {
    FisherOptions fo;
    fo.spp = spp;
    fo.target_spp = 256;
    fo.progress = false;
    std::array<std::vector<double>, kNumFurParams> bounds, sds;
    for (int k = 0; k < kSeeds; ++k) {
      fo.seed = HashSeed(0x9e, {uint64_t(k)});
      const FisherResult r = ComputeFisher(e, BroadLobes(), e.StartExposures(), fo);
      for (int i : {kEta, kSigmaCA}) {
        ASSERT_TRUE(r.bounds.percent[i] && r.bounds.percent_sd[i]) << kFurParamNames[i];
        bounds[i].push_back(*r.bounds.percent[i]);
        sds[i].push_back(*r.bounds.percent_sd[i]);
      }
    }
    for (int i : {kEta, kSigmaCA}) {
      const auto [bound, scatter] = mean_sd(bounds[i]);
      const auto [jackknife, jackknife_sd] = mean_sd(sds[i]);
      const double relative =
          std::hypot(1.0 / std::sqrt(2.0 * (kSeeds - 1)), jackknife_sd / jackknife / std::sqrt(kSeeds));
      if (spp == 128) {
        EXPECT_NEAR(jackknife / scatter, 1.0, 3.0 * relative) << kFurParamNames[i];
      } else {
        EXPECT_GT(jackknife / scatter, 1.0 - 3.0 * relative) << kFurParamNames[i];
      }
      std::printf("2 x %d paths, %s: bound %.4g%%, its scatter %.3g, mean jackknife sd %.3g, tolerance %.3g\n", spp,
                  std::string(kFurParamNames[i]).c_str(), bound, scatter, jackknife, 3.0 * relative);
    }
  }
}

}  // namespace
}  // namespace hairceres

namespace hairceres {
namespace {

class FisherCommand : public testing::TinySceneCliTest {};

TEST_F(FisherCommand, WritesTheBoundsVerdictsAndDirections) {
  const std::string out = (dir_ / "out" / "fisher.json").string();
  const testing::CommandResult r =
      Run("fisher --scene " + scene_ + " --params " + truth_ + " --spp 64 --target-spp 512 --fix g -o " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("fisher"), std::string::npos);  // progress on stderr
  const nlohmann::json j = nlohmann::json::parse(testing::ReadText(out));
  EXPECT_EQ(j.at("target_spp"), 512);
  EXPECT_EQ(j.at("params").at("eta"), SeedTruth().eta());
  EXPECT_EQ(j.at("verdict").at("g"), "fixed");
  EXPECT_TRUE(j.at("bound").at("g").is_null());
  for (int i = 0; i < kNumFurParams - 1; ++i) {
    const std::string name(kFurParamNames[i]);
    const nlohmann::json& bound = j.at("bound").at(name);
    const nlohmann::json& percent = j.at("bound_percent_of_range").at(name);
    const auto verdict = VerdictFromName(j.at("verdict").at(name).get<std::string>());
    ASSERT_TRUE(verdict) << name;
    // The verdict follows the bound in % of the range, which is the bound over the range.
    EXPECT_EQ(*verdict, VerdictOf(percent.is_null() ? std::nullopt : std::optional<double>(percent.get<double>())));
    if (!bound.is_null()) {
      EXPECT_NEAR(bound.get<double>() / kFurParamBounds[i].range() * 100.0, percent.get<double>(), 1e-9);
    }
  }
  EXPECT_EQ(j.at("eigen").size(), size_t(kNumFurParams - 1));
  EXPECT_TRUE(j.at("eigen").at(0).at("vector").contains("kappa"));
  EXPECT_FALSE(j.contains("exposure_bound"));  // no fitted exposure
}

TEST_F(FisherCommand, BadInputIsOneLineAndExitTwo) {
  const std::string out = (dir_ / "out" / "fisher.json").string();
  const std::string bad = Write("in/bad.json", R"({"alpha": 1})");
  for (const std::string& args : {"fisher --scene " + scene_ + " --params " + bad + " -o " + out,
                                  "fisher --scene " + scene_ + " --params " + truth_ + " --fix nosuch -o " + out,
                                  "fisher --scene " + scene_ + " --params " + truth_ + " -o /no/such/dir/f.json"}) {
    const testing::CommandResult r = Run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
}

}  // namespace
}  // namespace hairceres
