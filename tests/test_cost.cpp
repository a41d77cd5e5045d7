// The cost library: the pixel residual's Jacobian (central differences),
// bounds and frozen parameters on a problem, unbiased pixel sampling, and the
// medulla range that the bounds and fixed parameters reach.
#include <array>
#include <cmath>
#include <cstring>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "cost/fur_problem.h"
#include "cost/jacobian_noise.h"
#include "cost/medulla_range.h"
#include "cost/pixel_residual.h"
#include "cost/pixel_sampling.h"
#include "test_support.h"

namespace hairceres {
namespace {

using testing::DefaultTestProfiles;
using testing::TestRng;

// A record of a few synthetic paths: a light connection at the first vertex
// and a continuation with an emission, as the tracer writes them.
std::shared_ptr<PathRecord> SyntheticRecord(TestRng& rng, int paths) {
  auto record = std::make_shared<PathRecord>();
  for (int k = 0; k < paths; ++k) {
    const BcsdfQuery a{rng.Uniform(-1.2, 1.2), rng.Uniform(-1.2, 1.2), rng.Uniform(-kPi, kPi),
                       rng.Uniform(-1.0, 1.0)};
    const BcsdfQuery b{a.theta_i, rng.Uniform(-1.2, 1.2), rng.Uniform(-kPi, kPi), a.h};
    record->ops.push_back(PathOp::AtVertex(a.theta_i, a.h));
    const double connect_factor = rng.Uniform(0.5, 2.0);
    record->ops.push_back(PathOp::Connect(a.theta_o, a.phi, connect_factor));
    const double continue_factor = rng.Uniform(0.5, 2.0);
    record->ops.push_back(PathOp::Continue(b.theta_o, b.phi, continue_factor));
    record->ops.push_back(PathOp::Emit(rng.Uniform(0.1, 1.0)));
    record->ops.push_back(PathOp::PathEnd());
    ++record->num_paths;
  }
  return record;
}

// Ceres' LM with a dense QR solver, at most `iterations` iterations.
ceres::Solver::Summary SolveDense(ceres::Problem* problem, int iterations) {
  ceres::Solver::Options options;
  options.max_num_iterations = iterations;
  options.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  return summary;
}

// The residual's Jacobian against Richardson-extrapolated central differences
// of the residual itself, each partial times its parameter's range compared
// with the largest such product (per-component relative errors mean nothing
// for partials twelve orders below the others).
TEST(PixelResidual, JacobianMatchesCentralDifferences) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  TestRng rng(41);
  for (int trial = 0; trial < 20; ++trial) {
    const auto record = SyntheticRecord(rng, 4);
    const FurParams<double> p = testing::RandomParams(rng, 0.05);
    const PixelResidual cost(record, 0.3, 1.7, config);
    const auto residual = [&](int i, double delta) {
      FurParams<double> x = p;
      x[i] += delta;
      const double* blocks[] = {x.v.data()};
      double r = 0.0;
      EXPECT_TRUE(cost.Evaluate(blocks, &r, nullptr));
      return r;
    };
    const double* blocks[] = {p.v.data()};
    double r = 0.0, jacobian[kNumFurParams];
    double* jacobians[] = {jacobian};
    ASSERT_TRUE(cost.Evaluate(blocks, &r, jacobians));
    EXPECT_NEAR(r, residual(0, 0.0), 1e-12 * std::abs(r));  // Jet and double paths agree
    double scale = 0.0;
    for (int i = 0; i < kNumFurParams; ++i) {
      scale = std::max(scale, std::abs(jacobian[i]) * kFurParamBounds[i].range());
    }
    for (int i = 0; i < kNumFurParams; ++i) {
      const double range = kFurParamBounds[i].range();
      const double step = 1e-4 * range;
      const double fd = (8.0 * (residual(i, step) - residual(i, -step)) -
                         (residual(i, 2.0 * step) - residual(i, -2.0 * step))) /
                        (12.0 * step);
      // The floor is the differences' rounding limit, ~1e-16 |r| / 1e-4.
      EXPECT_LE(std::abs(jacobian[i] - fd) * range, 1e-5 * scale + 1e-10 * std::abs(r))
          << "trial " << trial << " " << kFurParamNames[i] << ": " << jacobian[i] << " vs " << fd;
    }
  }
}

// Asked for the Jacobian again at the same parameters (as Ceres does after
// every step its line search accepts), the block answers from its last Jet
// replay, bit for bit what a fresh block computes; other parameters, or a
// residual-only evaluation in between, do not disturb it.
TEST(PixelResidual, RepeatedJacobianIsTheLastReplay) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  TestRng rng(43);
  const auto record = SyntheticRecord(rng, 4);
  const FurParams<double> p = testing::RandomParams(rng, 0.05);
  FurParams<double> q = p;
  q[3] = std::nextafter(q[3], 2.0);  // one ulp away: a new point
  const PixelResidual cost(record, 0.3, 1.7, config);
  const auto evaluate = [&](const PixelResidual& c, const FurParams<double>& x, bool with_jacobian,
                            std::array<double, kNumFurParams + 1>* out) {
    const double* blocks[] = {x.v.data()};
    double* jacobians[] = {out->data() + 1};
    ASSERT_TRUE(c.Evaluate(blocks, out->data(), with_jacobian ? jacobians : nullptr));
  };
  std::array<double, kNumFurParams + 1> first{}, again{}, at_q{}, fresh_q{}, back{}, residual_only{};
  evaluate(cost, p, true, &first);
  EXPECT_EQ(cost.jacobian_replays(), 1);
  evaluate(cost, p, false, &residual_only);
  evaluate(cost, p, true, &again);
  EXPECT_EQ(cost.jacobian_replays(), 1);
  EXPECT_EQ(std::memcmp(first.data(), again.data(), sizeof(first)), 0);
  evaluate(cost, q, true, &at_q);
  EXPECT_EQ(cost.jacobian_replays(), 2);
  const PixelResidual fresh(record, 0.3, 1.7, config);
  evaluate(fresh, q, true, &fresh_q);
  EXPECT_EQ(std::memcmp(at_q.data(), fresh_q.data(), sizeof(at_q)), 0);
  evaluate(cost, p, true, &back);
  EXPECT_EQ(cost.jacobian_replays(), 3);
  EXPECT_EQ(std::memcmp(first.data(), back.data(), sizeof(first)), 0);
}

// The exposed pixel: r = scale (t - s (I(x) + offset)), s = exp(log_s). Its
// ten partials are s times the plain pixel's (checked above against central
// differences); its log-exposure partial against a central difference, and
// the residual against the plain pixel's at the same scale.
TEST(ExposedPixelResidual, ScalesThePixelAndDifferentiatesTheLogExposure) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  TestRng rng(43);
  for (int trial = 0; trial < 10; ++trial) {
    const auto record = SyntheticRecord(rng, 4);
    const FurParams<double> p = testing::RandomParams(rng, 0.05);
    const double t = rng.Uniform(0.0, 2.0), offset = rng.Uniform(-0.2, 0.2), scale = rng.Uniform(0.5, 2.0);
    double log_s = rng.Uniform(-2.0, 2.0);
    const ExposedPixelResidual exposed(record, t, offset, scale, config);
    const PixelResidual plain(record, 0.0, 1.0, config);  // -I(x)
    const double* blocks[] = {p.v.data(), &log_s};
    double r = 0.0, jx[kNumFurParams], js = 0.0;
    double* jacobians[] = {jx, &js};
    ASSERT_TRUE(exposed.Evaluate(blocks, &r, jacobians));
    double minus_i = 0.0, jp[kNumFurParams];
    double* plain_jacobians[] = {jp};
    ASSERT_TRUE(plain.Evaluate(blocks, &minus_i, plain_jacobians));
    const double s = std::exp(log_s);
    EXPECT_NEAR(r, scale * (t / s - (-minus_i + offset)), 1e-12 * (1.0 + std::abs(r)));
    for (int i = 0; i < kNumFurParams; ++i) EXPECT_NEAR(jx[i], scale * jp[i], 1e-12 * (1.0 + std::abs(jx[i])));
    const auto at = [&](double ls) {
      const double* b[] = {p.v.data(), &ls};
      double value = 0.0;
      EXPECT_TRUE(exposed.Evaluate(b, &value, nullptr));
      return value;
    };
    const double h = 1e-4;
    const double fd = (8.0 * (at(log_s + h) - at(log_s - h)) - (at(log_s + 2 * h) - at(log_s - 2 * h))) / (12.0 * h);
    EXPECT_NEAR(js, fd, 1e-8 * (1.0 + std::abs(js))) << "trial " << trial;
    // Only the exposure's Jacobian asked for (the parameters held constant).
    double* only_exposure[] = {nullptr, &js};
    double r2 = 0.0;
    ASSERT_TRUE(exposed.Evaluate(blocks, &r2, only_exposure));
    EXPECT_EQ(r2, r);
  }
}

TEST(PixelResidual, NonFiniteValuesAreRejected) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  TestRng rng(43);
  auto record = SyntheticRecord(rng, 1);
  // The light connection's factor.
  ASSERT_EQ(record->ops[1].kind, PathOp::kConnect);
  record->ops[1].factor = std::numeric_limits<double>::infinity();
  const PixelResidual cost(record, 0.3, 1.0, config);
  FurParams<double> p = SeedTruth();
  const double* blocks[] = {p.v.data()};
  double r = 0.0, j[kNumFurParams];
  double* jacobians[] = {j};
  EXPECT_FALSE(cost.Evaluate(blocks, &r, nullptr));
  EXPECT_FALSE(cost.Evaluate(blocks, &r, jacobians));

  // With a log, each failure is recorded under the pixel's coordinates.
  NonFiniteLog log;
  const PixelResidual logged(record, 0.3, 1.0, config, PixelRef{1, 12, 30}, &log);
  EXPECT_FALSE(logged.Evaluate(blocks, &r, nullptr));
  EXPECT_FALSE(logged.Evaluate(blocks, &r, jacobians));
  ASSERT_EQ(log.count(), 2);
  EXPECT_EQ(log.entries()[0].pixel.x, 12);
  EXPECT_EQ(log.entries()[0].pixel.y, 30);
  EXPECT_EQ(log.Summary({"front", "side"}),
            "2 non-finite evaluations: view 'side' pixel (12, 30) residual, "
            "view 'side' pixel (12, 30) residual");
}

// A trial step whose residual overflows is rejected, logged and never taken.
// The pixel is one path through eight fibres by transmission (TT) through an
// absorbing cortex, so its value falls like exp(-c sigma_c_a) with a large c:
// toward a target far above it, the linearised step overshoots toward
// sigma_c_a = 0, where the value overflows.
TEST(PixelResidual, OverflowingTrialStepsAreRejectedAndLogged) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  FurParams<double> x = SeedInitial();
  x[kKappa] = 0.1;  // the path misses the medulla (|h| = 0.5)
  x[kSigmaCA] = 6.0;
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  const auto jets = [](const FurParams<double>& p) {
    FurParams<Jet10> j;
    for (int i = 0; i < kNumFurParams; ++i) j[i] = Jet10(p[i], i);
    return j;
  };
  // The TT direction: where a single fibre's value is most sensitive to
  // absorption.
  PathRecord one;
  one.num_paths = 1;
  one.ops = {PathOp::AtVertex(0.2, 0.5), PathOp::Connect(-0.2, 0.0, 1.0), PathOp::PathEnd()};
  double phi_tt = 0.0, s_tt = 0.0, sensitivity = 0.0;
  for (int k = 0; k < 720; ++k) {
    const double phi = -kPi + (k + 0.5) * kPi / 360.0;
    one.ops[1] = PathOp::Connect(-0.2, phi, 1.0);
    const Jet10 v = ReplayPath(one, jets(x), config);
    if (v.a > 1e-200 && -v.v[kSigmaCA] / v.a > sensitivity) {
      sensitivity = -v.v[kSigmaCA] / v.a;
      phi_tt = phi;
      s_tt = v.a;
    }
  }
  ASSERT_GT(sensitivity, 1.0);
  // Each continuation's factor cancels its fibre's value at the start.
  constexpr int kFibres = 8;
  auto record = std::make_shared<PathRecord>();
  record->num_paths = 1;
  for (int k = 0; k < kFibres; ++k) {
    record->ops.push_back(PathOp::AtVertex(0.2, 0.5));
    record->ops.push_back(k + 1 < kFibres ? PathOp::Continue(-0.2, phi_tt, 1.0 / s_tt)
                                          : PathOp::Connect(-0.2, phi_tt, 1e290 / s_tt));
  }
  record->ops.push_back(PathOp::PathEnd());
  const Jet10 value = ReplayPath(*record, jets(x), config);
  ASSERT_NEAR(value.a, 1e290, 1e280);
  // At sigma_c_a = 0 the value would be e^(6 * 8) = 7e20 times larger or
  // more, beyond the largest double.
  ASSERT_LT(value.v[kSigmaCA] / value.a, -kFibres * 1.0);

  NonFiniteLog log;
  const FurParams<double> start = x;
  ceres::Problem problem;
  // Scaled so that residuals and cost stay finite until the value overflows.
  problem.AddResidualBlock(
      new PixelResidual(record, 1.7e308, 1e-290, config, PixelRef{0, 5, 7}, &log), nullptr,
      x.v.data());
  std::vector<int> fixed;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (i != kSigmaCA) fixed.push_back(i);
  }
  ConfigureFurParameterBlock(&problem, x.v.data(), fixed);
  const ceres::Solver::Summary summary = SolveDense(&problem, 20);
  EXPECT_GT(log.count(), 0) << summary.FullReport();
  ASSERT_FALSE(log.entries().empty());
  EXPECT_EQ(log.entries()[0].pixel.x, 5);
  EXPECT_EQ(log.entries()[0].pixel.y, 7);
  EXPECT_GT(summary.num_unsuccessful_steps, 0);
  // What was taken is finite and lowers the cost.
  EXPECT_TRUE(std::isfinite(x[kSigmaCA]));
  EXPECT_TRUE(std::isfinite(summary.final_cost));
  EXPECT_LE(summary.final_cost, summary.initial_cost);
  EXPECT_LT(x[kSigmaCA], start[kSigmaCA]);
  EXPECT_GE(x[kSigmaCA], 0.0);
  const double* blocks[] = {x.v.data()};
  double r = 0.0;
  EXPECT_TRUE(PixelResidual(record, 1.7e308, 1e-290, config).Evaluate(blocks, &r, nullptr));
}

// LM on a problem with bounds keeps every parameter inside them, and frozen
// parameters bit-identical, also with a target whose truth sits on a bound.
TEST(FurProblem, BoundsHoldAndFixedParametersStayBitIdentical) {
  const BcsdfConfig config{&DefaultTestProfiles(), kAllLobes};
  TestRng rng(47);
  FurParams<double> truth = SeedTruth();  // sigma_m_a = 0: on its lower bound
  std::vector<std::shared_ptr<PathRecord>> records;
  for (int k = 0; k < 60; ++k) records.push_back(SyntheticRecord(rng, 3));
  FurParams<double> x = SeedInitial();
  const FurParams<double> start = x;
  ceres::Problem problem;
  for (const auto& r : records) {
    const double target = ReplayPath(*r, truth, config);
    problem.AddResidualBlock(new PixelResidual(r, target, 1.0, config), nullptr, x.v.data());
  }
  const std::vector<int> fixed = ParseFixedParameters("kappa, g");
  ASSERT_EQ(fixed, (std::vector<int>{kKappa, kG}));
  ConfigureFurParameterBlock(&problem, x.v.data(), fixed);
  const ceres::Solver::Summary summary = SolveDense(&problem, 30);
  EXPECT_LT(summary.final_cost, summary.initial_cost);
  for (int i = 0; i < kNumFurParams; ++i) {
    EXPECT_GE(x[i], kFurParamBounds[i].lower) << kFurParamNames[i];
    EXPECT_LE(x[i], kFurParamBounds[i].upper) << kFurParamNames[i];
  }
  EXPECT_EQ(std::memcmp(&x[kKappa], &start[kKappa], sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&x[kG], &start[kG], sizeof(double)), 0);
  EXPECT_THROW(ParseFixedParameters("kappa,gamma"), ParamError);
}

// A step limit is a box around the current values, inside the spec's bounds.
TEST(FurProblem, StepLimitIsABoxInsideTheBounds) {
  FurParams<double> x = SeedTruth();  // sigma_m_a = 0: the box is clipped there
  ceres::Problem problem;
  ConfigureFurParameterBlock(&problem, x.v.data(), {kKappa}, 0.05);
  for (int i = 0; i < kNumFurParams; ++i) {
    if (i == kKappa) continue;
    const ParamBounds& b = kFurParamBounds[i];
    EXPECT_DOUBLE_EQ(problem.GetParameterLowerBound(x.v.data(), i),
                     std::max(b.lower, x[i] - 0.05 * b.range()))
        << kFurParamNames[i];
    EXPECT_DOUBLE_EQ(problem.GetParameterUpperBound(x.v.data(), i),
                     std::min(b.upper, x[i] + 0.05 * b.range()))
        << kFurParamNames[i];
  }
  EXPECT_EQ(problem.GetParameterLowerBound(x.v.data(), 8), 0.0);  // sigma_m_a on its bound
}

// A floor raises the lower bounds, never above the current value nor below the box.
TEST(FurProblem, AFloorRaisesTheLowerBoundsUpToTheCurrentValue) {
  FurParams<double> x = SeedTruth();  // beta_m 2.05, beta_n 3.75
  FurParams<double> floor;
  for (int i = 0; i < kNumFurParams; ++i) floor[i] = kFurParamBounds[i].lower;
  floor[kBetaM] = 1.5;   // below beta_m, above its box's lower end
  floor[kBetaN] = 10.0;  // above beta_n: the bound stops at beta_n
  ceres::Problem problem;
  ConfigureFurParameterBlock(&problem, x.v.data(), {}, 0.05, floor.v.data());
  EXPECT_DOUBLE_EQ(problem.GetParameterLowerBound(x.v.data(), kBetaM), 1.5);
  EXPECT_DOUBLE_EQ(problem.GetParameterLowerBound(x.v.data(), kBetaN), x[kBetaN]);
  EXPECT_DOUBLE_EQ(problem.GetParameterUpperBound(x.v.data(), kBetaN), x[kBetaN] + 0.05 * kFurParamBounds[kBetaN].range());
  const ParamBounds& eta = kFurParamBounds[kEta];
  EXPECT_DOUBLE_EQ(problem.GetParameterLowerBound(x.v.data(), kEta), std::max(eta.lower, x[kEta] - 0.05 * eta.range()));
}

// The balanced sampler's weights make the subset mean an unbiased estimate of
// the pool mean: over many draws the weighted mean of a pixel function agrees
// with its pool mean within 4 standard errors.
TEST(PixelSampler, BalancedWeightsAreUnbiased) {
  TestRng values(53);
  std::vector<PixelRef> pool;
  for (int k = 0; k < 1000; ++k) {
    const double t = values.Uniform() < 0.1 ? values.Uniform(1.0, 5.0) : values.Uniform(0.0, 0.2);
    pool.push_back({0, k % 40, k / 40, t, t});
  }
  double pool_mean = 0.0;
  for (const PixelRef& p : pool) pool_mean += p.target * p.target / pool.size();
  for (PixelSampling strategy : {PixelSampling::kUniform, PixelSampling::kBalanced}) {
    const PixelSampler sampler(pool, strategy);
    Rng rng(7);
    std::vector<double> estimates;
    for (int rep = 0; rep < 400; ++rep) {
      double sum = 0.0;
      const auto drawn = sampler.Draw(63, rng);
      for (const SampledPixel& s : drawn) sum += s.weight * std::pow(sampler.pixel(s.index).target, 2);
      estimates.push_back(sum / drawn.size());
    }
    double mean = 0.0, var = 0.0;
    for (double e : estimates) mean += e / estimates.size();
    for (double e : estimates) var += (e - mean) * (e - mean) / (estimates.size() - 1);
    EXPECT_NEAR(mean, pool_mean, 4.0 * std::sqrt(var / estimates.size()))
        << (strategy == PixelSampling::kBalanced ? "balanced" : "uniform");
  }
}

TEST(MedullaRange, FollowsBoundsAndFixedParameters) {
  const FurParams<double> p = SeedTruth();
  const MedullaRange all = ReachableMedullaRange(p, {});
  const MedullaRange def = DefaultMedullaRange();
  EXPECT_EQ(all.s_cn_max, def.s_cn_max);
  EXPECT_EQ(all.g_lo, def.g_lo);
  const MedullaRange fixed = ReachableMedullaRange(p, {kKappa, kSigmaMS, kEta, kG});
  EXPECT_NEAR(fixed.s_cm_max, p.sigma_m_s() * p.kappa(), 1e-12);
  EXPECT_NEAR(fixed.s_cn_max, p.sigma_m_s() * p.kappa() / std::sqrt(1.0 - 1.0 / (1.2 * 1.2)), 1e-12);
  EXPECT_NEAR(fixed.ze_max, 1.0 / 1.2, 1e-12);
  EXPECT_EQ(fixed.g_lo, p.g());
  EXPECT_EQ(fixed.g_hi, p.g());
  // Every s the BCSDF can ask for lies inside: the largest projected radius.
  TestRng rng(59);
  for (int k = 0; k < 1000; ++k) {
    FurParams<double> q = testing::RandomParams(rng);
    q[kKappa] = p.kappa();
    q[kSigmaMS] = p.sigma_m_s();
    q[kEta] = p.eta();
    const double sin_i = std::sin(rng.Uniform(-1.57, 1.57));
    const double cos_t = std::sqrt(1.0 - sin_i * sin_i / (q.eta() * q.eta()));
    EXPECT_LE(q.sigma_m_s() / cos_t * q.kappa(), fixed.s_cn_max * (1.0 + 1e-12));
  }
}

// The paths' spread estimates the noise of a pixel's mean Jacobian without
// bias, and JacobianNoiseFactors widens each standard deviation by what that
// noise added to J^T J. Synthetic pixels: each path's derivative (in units of
// each parameter's range) is the pixel's signal, N(0, 1) per parameter but 0
// for g, plus noise N(0, 4^2), so that the mean of 32 paths carries noise of
// variance 0.5 against a signal of 1.
TEST(JacobianNoise, PathSpreadEstimatesTheNoiseAndWidensTheUncertainty) {
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  TestRng rng(11);
  const auto gaussian = [&] {  // Box-Muller
    return std::sqrt(-2.0 * std::log(1.0 - rng.Uniform())) * std::cos(2.0 * kPi * rng.Uniform());
  };
  const int pixels = 400, paths = 32;
  const double noise_sd = 4.0;
  PixelInformation information;
  FurMatrix signal = FurMatrix::Zero();  // in range units
  for (int j = 0; j < pixels; ++j) {
    Eigen::Matrix<double, kNumFurParams, 1> g;
    for (int i = 0; i < kNumFurParams; ++i) g(i) = i == kG ? 0.0 : gaussian();
    signal += g * g.transpose();
    std::vector<Jet10> path_values(paths);
    for (Jet10& v : path_values) {
      v.a = 1.0;
      for (int i = 0; i < kNumFurParams; ++i) {
        v.v[i] = (g(i) + noise_sd * gaussian()) / kFurParamBounds[i].range();
      }
    }
    information.AddPixel(path_values, 1.0);
  }
  EXPECT_EQ(information.pixels, pixels);
  // The noise's diagonal, in range units: pixels * 16 / 32 = 200, with a
  // relative standard error of sqrt(2 / 31 / 400) = 1.3% (4 of them: 5%).
  const double expected_noise = pixels * noise_sd * noise_sd / paths;
  for (int i = 0; i < kNumFurParams; ++i) {
    const double r2 = kFurParamBounds[i].range() * kFurParamBounds[i].range();
    EXPECT_NEAR(information.noise(i, i) * r2, expected_noise, 0.05 * expected_noise)
        << kFurParamNames[i];
  }
  // Without --fix: g, which has no signal, is determined by noise alone.
  const std::vector<int> fixed = {kBetaN};
  const auto factors = JacobianNoiseFactors(information, fixed);
  EXPECT_FALSE(factors[kBetaN].has_value());  // fixed
  EXPECT_TRUE(!factors[kG].has_value() || *factors[kG] > 5.0);
  // The others: sqrt of [signal^-1]_ii / [(signal + noise)^-1]_ii on the free
  // parameters but g, about sqrt(1.5). The noise estimate's 1.3% and the
  // signal-noise cross terms' sqrt(0.5 / 400) = 3.5% of J^T J put it within
  // 4%, 8% allowed.
  std::vector<int> kept;
  for (int i = 0; i < kNumFurParams; ++i) {
    if (i != kBetaN && i != kG) kept.push_back(i);
  }
  Eigen::MatrixXd s(kept.size(), kept.size());
  for (size_t a = 0; a < kept.size(); ++a) {
    for (size_t b = 0; b < kept.size(); ++b) s(a, b) = signal(kept[a], kept[b]);
  }
  const Eigen::MatrixXd noisy = s + expected_noise * Eigen::MatrixXd::Identity(s.rows(), s.cols());
  const Eigen::MatrixXd s_inverse = s.inverse(), noisy_inverse = noisy.inverse();
  for (size_t a = 0; a < kept.size(); ++a) {
    const int i = kept[a];
    ASSERT_TRUE(factors[i].has_value()) << kFurParamNames[i];
    const double expected = std::sqrt(s_inverse(a, a) / noisy_inverse(a, a));
    EXPECT_GT(expected, 1.15);
    EXPECT_NEAR(*factors[i], expected, 0.08 * expected) << kFurParamNames[i];
  }
}

}  // namespace
}  // namespace hairceres
