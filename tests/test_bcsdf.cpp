// Tests of the fur BCSDF: energy, sampling, exact derivatives, hard regions,
// symmetry. Monte Carlo tests use fixed seeds; their tolerances are a number
// of standard errors estimated from the samples themselves.
#include <cmath>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "render/bcsdf.h"
#include "test_support.h"

namespace hairceres {
namespace {

using testing::DefaultTestProfiles;
using testing::RandomParams;
using testing::TestRng;
using Jet10 = ceres::Jet<double, kNumFurParams>;

BcsdfConfig FullConfig() { return BcsdfConfig{&DefaultTestProfiles(), kAllLobes}; }

struct MeanAndError {
  double mean = 0.0;
  double std_error = 0.0;
};

MeanAndError Summarise(const std::vector<double>& x) {
  double sum = 0.0, sum2 = 0.0;
  for (double v : x) {
    sum += v;
    sum2 += v * v;
  }
  const double n = double(x.size());
  MeanAndError r;
  r.mean = sum / n;
  r.std_error = std::sqrt(std::max(0.0, sum2 / n - r.mean * r.mean) / (n - 1.0));
  return r;
}

std::array<double, 4> Uniforms(TestRng& rng) {
  return {rng.Uniform(), rng.Uniform(), rng.Uniform(), rng.Uniform()};
}

// Importance-sampled estimate of the albedo: the integral over directions
// toward the viewer of S cos(theta_i), at fixed (theta_i, h).
MeanAndError AlbedoEstimate(const FurParams<double>& p, const BcsdfConfig& config, double theta_i,
                            double h, int n, TestRng& rng) {
  std::vector<double> w;
  w.reserve(n);
  for (int k = 0; k < n; ++k) {
    BcsdfSample s;
    if (!SampleBcsdf(p, config, theta_i, h, Uniforms(rng), &s)) {
      w.push_back(0.0);
      continue;
    }
    const double value = EvaluateBcsdf(p, {theta_i, s.theta_o, s.phi, h}, config).total;
    w.push_back(value * std::max(std::cos(theta_i), kMinCosTheta) / s.pdf);
  }
  return Summarise(w);
}

// White furnace: with the three sigma at 0, over a grid of the other seven
// parameters, the albedo equals the sum of the lobe albedos (each lobe's
// attenuation times its normalised profiles) within 4 standard errors, and
// never exceeds 1.
TEST(BcsdfEnergy, WhiteFurnaceAlbedoIsSumOfAttenuations) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(7);
  const double alphas[] = {0.0, 8.0};
  const double beta_ms[] = {0.5, 12.0};
  const double beta_ns[] = {0.5, 40.0};
  const double etas[] = {1.01, 1.55};
  const double ls[] = {0.3, 6.0};
  const double kappas[] = {0.2, 0.85};
  const double gs[] = {-0.8, 0.9};
  int cases = 0;
  for (double alpha : alphas)
    for (double beta_m : beta_ms)
      for (double beta_n : beta_ns)
        for (double eta : etas)
          for (double l : ls)
            for (double kappa : kappas)
              for (double g : gs) {
                // sigma_m_s carries no absorption; it moves light between lobes.
                const double sigma_m_s = rng.Uniform(0.0, 20.0);
                const FurParams<double> p{{alpha, beta_m, beta_n, eta, l, kappa, 0.0, sigma_m_s,
                                           0.0, g}};
                const double theta_i = rng.Uniform(-1.3, 1.3);
                const double h = rng.Uniform(-1.0, 1.0);
                const std::array<double, kNumLobes> albedo = LobeAlbedos(p, config, theta_i, h);
                double expected = 0.0;
                for (double a : albedo) expected += a;
                const MeanAndError est = AlbedoEstimate(p, config, theta_i, h, 4000, rng);
                SCOPED_TRACE(::testing::Message() << "alpha " << alpha << " beta_m " << beta_m
                                                  << " beta_n " << beta_n << " eta " << eta
                                                  << " l " << l << " kappa " << kappa << " g "
                                                  << g << " theta_i " << theta_i << " h " << h);
                EXPECT_NEAR(est.mean, expected, 4.0 * est.std_error + 1e-9);
                EXPECT_LE(expected, 1.0 + 1e-6);
                EXPECT_LE(est.mean, 1.0 + 4.0 * est.std_error);
                ++cases;
              }
  EXPECT_EQ(cases, 128);
}

// A replay evaluates directions sampled at the tracing parameters with the
// BCSDF at others. At the seed truth (kappa 0.36) the vertex at theta_i 0.3,
// h 0.5 lies just outside the medulla (|h_m| 0.41); at kappa 0.46 it is
// inside, with broad scattered lobes. Directions sampled at 0.36, weighted by
// S_0.46 cos / pdf_0.36, must still estimate the albedo at 0.46: with the
// defensive share they do (within 4 standard errors); the lobe samplers alone
// reach less than half of the scattered lobes' albedo.
TEST(BcsdfSampling, DefensiveShareLetsReplaysReachNewScatteredLobes) {
  const double theta_i = 0.3, h = 0.5;
  const FurParams<double> traced = SeedTruth();
  FurParams<double> replayed = traced;
  replayed[kKappa] = 0.46;
  const auto estimate = [&](double defensive, double* scattered_share) {
    BcsdfConfig config = FullConfig();
    config.defensive_fraction = defensive;
    TestRng rng(31);
    std::vector<double> total, scattered;
    for (int k = 0; k < 200000; ++k) {
      BcsdfSample s;
      ASSERT_TRUE(SampleBcsdf(traced, config, theta_i, h, Uniforms(rng), &s));
      const BcsdfValue<double> v = EvaluateBcsdf(replayed, {theta_i, s.theta_o, s.phi, h}, config);
      const double weight = std::cos(theta_i) / s.pdf;
      total.push_back(v.total * weight);
      scattered.push_back((v.lobes[kLobeTTs] + v.lobes[kLobeTRTs]) * weight);
    }
    const std::array<double, kNumLobes> albedo = LobeAlbedos(replayed, config, theta_i, h);
    double expected = 0.0;
    for (double a : albedo) expected += a;
    const double expected_scattered = albedo[kLobeTTs] + albedo[kLobeTRTs];
    ASSERT_GT(expected_scattered, 0.05 * expected);  // the new lobes matter
    const MeanAndError est = Summarise(total);
    if (defensive > 0.0) {
      EXPECT_NEAR(est.mean, expected, 4.0 * est.std_error);
    }
    *scattered_share = Summarise(scattered).mean / expected_scattered;
  };
  double with_share = 0.0, without_share = 0.0;
  estimate(kDefaultDefensiveFraction, &with_share);
  estimate(0.0, &without_share);
  EXPECT_GT(with_share, 0.9);
  EXPECT_LT(without_share, 0.5);
}

// Every sample's pdf is the mixture pdf of its direction, so its weight
// S cos / pdf equals value / BcsdfPdf.
TEST(BcsdfSampling, SampleWeightIsValueOverPdf) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(11);
  for (int k = 0; k < 2000; ++k) {
    const FurParams<double> p = RandomParams(rng);
    const double theta_i = rng.Uniform(-1.5, 1.5);
    const double h = rng.Uniform(-1.0, 1.0);
    BcsdfSample s;
    if (!SampleBcsdf(p, config, theta_i, h, Uniforms(rng), &s)) continue;
    const BcsdfQuery q{theta_i, s.theta_o, s.phi, h};
    const double pdf = BcsdfPdf(p, config, q);
    ASSERT_GT(pdf, 0.0);
    EXPECT_NEAR(s.pdf, pdf, 1e-10 * pdf);
    const double value = EvaluateBcsdf(p, q, config).total;
    EXPECT_TRUE(std::isfinite(value));
    EXPECT_NEAR(value / s.pdf, value / pdf, 1e-9 * (value / pdf) + 1e-300);
  }
}

// The pdf integrates to 1 over the sphere (midpoint quadrature in
// (sin theta_o, phi), for lobes wide enough that the grid resolves them).
TEST(BcsdfSampling, PdfIntegratesToOne) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(13);
  for (int k = 0; k < 6; ++k) {
    FurParams<double> p = RandomParams(rng);
    p[kBetaM] = rng.Uniform(6.0, 30.0);
    p[kBetaN] = rng.Uniform(10.0, 60.0);
    const double theta_i = rng.Uniform(-1.2, 1.2);
    const double h = rng.Uniform(-1.0, 1.0);
    constexpr int kZ = 200, kPhi = 360;
    double integral = 0.0;
    for (int i = 0; i < kZ; ++i) {
      const double z = -1.0 + (i + 0.5) * 2.0 / kZ;
      for (int j = 0; j < kPhi; ++j) {
        const double phi = -kPi + (j + 0.5) * kTwoPi / kPhi;
        integral += BcsdfPdf(p, config, {theta_i, std::asin(z), phi, h});
      }
    }
    integral *= (2.0 / kZ) * (kTwoPi / kPhi);
    EXPECT_NEAR(integral, 1.0, 2e-3) << "case " << k;
  }
}

// As pbrt-v4's hair sampling-consistency test: the importance-sampled and the
// uniformly sampled estimates of the integral of S cos * q(omega_o), q smooth,
// agree within 4 combined standard errors.
TEST(BcsdfSampling, ImportanceAndUniformEstimatesAgree) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(17);
  const auto q = [](double theta_o, double phi) {
    return 1.0 + 0.5 * std::sin(theta_o) + 0.3 * std::cos(phi) * std::cos(theta_o);
  };
  for (int k = 0; k < 10; ++k) {
    FurParams<double> p = RandomParams(rng);
    p[kBetaM] = rng.Uniform(5.0, 30.0);
    p[kBetaN] = rng.Uniform(10.0, 60.0);
    const double theta_i = rng.Uniform(-1.2, 1.2);
    const double h = rng.Uniform(-1.0, 1.0);
    const double cos_i = std::cos(theta_i);
    std::vector<double> importance, uniform;
    for (int n = 0; n < 40000; ++n) {
      BcsdfSample s;
      if (SampleBcsdf(p, config, theta_i, h, Uniforms(rng), &s)) {
        const double f = EvaluateBcsdf(p, {theta_i, s.theta_o, s.phi, h}, config).total;
        importance.push_back(f * cos_i * q(s.theta_o, s.phi) / s.pdf);
      } else {
        importance.push_back(0.0);
      }
      const double theta_o = std::asin(rng.Uniform(-1.0, 1.0));
      const double phi = rng.Uniform(-kPi, kPi);
      const double f = EvaluateBcsdf(p, {theta_i, theta_o, phi, h}, config).total;
      uniform.push_back(f * cos_i * q(theta_o, phi) * 4.0 * kPi);
    }
    const MeanAndError a = Summarise(importance);
    const MeanAndError b = Summarise(uniform);
    EXPECT_NEAR(a.mean, b.mean, 4.0 * std::hypot(a.std_error, b.std_error)) << "case " << k;
  }
}

// Central differences with Richardson extrapolation (fourth order).
double CentralDifference(const FurParams<double>& p, int i, double step, const BcsdfQuery& q,
                         const BcsdfConfig& config) {
  const auto f = [&](double delta) {
    FurParams<double> x = p;
    x[i] += delta;
    return EvaluateBcsdf(x, q, config).total;
  };
  const double d1 = f(step) - f(-step);
  const double d2 = f(2.0 * step) - f(-2.0 * step);
  return (8.0 * d1 - d2) / (12.0 * step);
}

BcsdfValue<Jet10> EvaluateWithGradient(const FurParams<double>& p, const BcsdfQuery& q,
                                       const BcsdfConfig& config) {
  FurParams<Jet10> pj;
  for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
  return EvaluateBcsdf(pj, q, config);
}

// All ten partials of the Jet evaluation against central differences at 240
// random points inside the bounds, away from the medulla tangent, with
// relative error <= 1e-5. Partials so small that moving the parameter over its
// whole range changes the value by less than 1e-5 of itself are compared
// against that floor instead: there the differences' round-off (~1e-16 of the
// value over a step of 3e-5 of the range) is as large as the partial.
TEST(BcsdfDerivatives, JetMatchesCentralDifferences) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(19);
  int points = 0;
  while (points < 240) {
    const FurParams<double> p = RandomParams(rng, 0.01);
    const BcsdfQuery q{rng.Uniform(-1.4, 1.4), rng.Uniform(-1.4, 1.4), rng.Uniform(-kPi, kPi),
                       rng.Uniform(-1.0, 1.0)};
    // Away from the medulla tangent |h_m| = kappa, where d d2 / d kappa is unbounded.
    const double sin_i = std::sin(q.theta_i);
    const double eta_p = std::sqrt(p.eta() * p.eta() - sin_i * sin_i) / std::cos(q.theta_i);
    if (std::abs(std::abs(q.h / eta_p) - p.kappa()) < 0.02) continue;
    const BcsdfValue<Jet10> v = EvaluateWithGradient(p, q, config);
    if (!(v.total.a > 1e-12)) continue;  // nothing to compare where the value vanishes
    ++points;
    for (int i = 0; i < kNumFurParams; ++i) {
      const double range = kFurParamBounds[i].range();
      const double fd = CentralDifference(p, i, 3e-5 * range, q, config);
      const double jet = v.total.v[i];
      const double floor = 1e-5 * v.total.a / range;
      EXPECT_LE(std::abs(jet - fd), 1e-5 * std::max(std::abs(jet), floor))
          << kFurParamNames[i] << " jet " << jet << " fd " << fd << " value " << v.total.a
          << " at theta_i " << q.theta_i << " theta_o " << q.theta_o << " phi " << q.phi
          << " h " << q.h;
    }
  }
}

// The (h, phi) -> (-h, -phi) symmetry, values and gradients.
TEST(BcsdfSymmetry, MirrorInHAndPhi) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(23);
  for (int k = 0; k < 500; ++k) {
    const FurParams<double> p = RandomParams(rng);
    const BcsdfQuery q{rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5), rng.Uniform(-kPi, kPi),
                       rng.Uniform(-1.0, 1.0)};
    const BcsdfValue<Jet10> a = EvaluateWithGradient(p, q, config);
    const BcsdfValue<Jet10> b = EvaluateWithGradient(p, {q.theta_i, q.theta_o, -q.phi, -q.h}, config);
    for (int l = 0; l < kNumLobes; ++l) {
      const double scale = 1e-12 * (std::abs(a.lobes[l].a) + 1e-300);
      EXPECT_NEAR(a.lobes[l].a, b.lobes[l].a, scale * 1e3) << kLobeNames[l];
      for (int i = 0; i < kNumFurParams; ++i) {
        EXPECT_NEAR(a.lobes[l].v[i], b.lobes[l].v[i], 1e-9 * (std::abs(a.lobes[l].v[i]) + 1e-12))
            << kLobeNames[l] << " d/d" << kFurParamNames[i];
      }
    }
  }
}

// A hard region of the spec: it moves a parameter or an angle to an edge.
using HardRegion = void (*)(TestRng&, FurParams<double>&, BcsdfQuery&);

const std::vector<std::pair<const char*, HardRegion>>& HardRegions() {
  static const std::vector<std::pair<const char*, HardRegion>> regions = {
      {"small beta_m", [](TestRng&, FurParams<double>& p, BcsdfQuery&) { p[kBetaM] = 0.5; }},
      {"small beta_n", [](TestRng&, FurParams<double>& p, BcsdfQuery&) { p[kBetaN] = 0.5; }},
      {"grazing theta_i",
       [](TestRng& r, FurParams<double>&, BcsdfQuery& q) {
         q.theta_i = (r.Uniform() < 0.5 ? -1.0 : 1.0) * (0.5 * kPi - r.Uniform(0.0, 1e-6));
       }},
      {"grazing theta_o",
       [](TestRng& r, FurParams<double>&, BcsdfQuery& q) {
         q.theta_o = (r.Uniform() < 0.5 ? -1.0 : 1.0) * (0.5 * kPi - r.Uniform(0.0, 1e-6));
       }},
      {"h at +-1", [](TestRng& r, FurParams<double>&,
                      BcsdfQuery& q) { q.h = r.Uniform() < 0.5 ? -1.0 : 1.0; }},
      {"eta near 1", [](TestRng&, FurParams<double>& p, BcsdfQuery&) { p[kEta] = 1.01; }},
      {"kappa near 0", [](TestRng&, FurParams<double>& p, BcsdfQuery&) { p[kKappa] = 1e-4; }},
      {"kappa near 1",
       [](TestRng&, FurParams<double>& p, BcsdfQuery&) { p[kKappa] = 1.0 - 1e-4; }},
      {"medulla tangent",
       [](TestRng& r, FurParams<double>& p, BcsdfQuery& q) {
         // h such that |h_m| = kappa (when reachable), to within rounding.
         const double s = std::sin(q.theta_i);
         const double eta_p = std::sqrt(p.eta() * p.eta() - s * s) /
                              std::max(std::cos(q.theta_i), kMinCosTheta);
         const double h = std::min(1.0, p.kappa() * eta_p * (1.0 + r.Uniform(-1e-12, 1e-12)));
         q.h = r.Uniform() < 0.5 ? -h : h;
       }},
      {"sigma at 0",
       [](TestRng&, FurParams<double>& p, BcsdfQuery&) {
         p[kSigmaCA] = p[kSigmaMS] = p[kSigmaMA] = 0.0;
       }},
      {"sigma at 20",
       [](TestRng&, FurParams<double>& p, BcsdfQuery&) {
         p[kSigmaCA] = p[kSigmaMS] = p[kSigmaMA] = 20.0;
       }},
      {"g at bounds",
       [](TestRng& r, FurParams<double>& p, BcsdfQuery&) {
         p[kG] = r.Uniform() < 0.5 ? -0.9 : 0.95;
       }},
  };
  return regions;
}

void ExpectFiniteAndNonNegative(const FurParams<double>& p, const BcsdfQuery& q,
                                const BcsdfConfig& config, const std::string& what) {
  const BcsdfValue<Jet10> v = EvaluateWithGradient(p, q, config);
  for (int l = 0; l < kNumLobes; ++l) {
    ASSERT_TRUE(std::isfinite(v.lobes[l].a)) << what << " lobe " << kLobeNames[l];
    ASSERT_GE(v.lobes[l].a, 0.0) << what << " lobe " << kLobeNames[l];
    for (int i = 0; i < kNumFurParams; ++i) {
      ASSERT_TRUE(std::isfinite(v.lobes[l].v[i]))
          << what << " lobe " << kLobeNames[l] << " d/d" << kFurParamNames[i] << " at theta_i "
          << q.theta_i << " theta_o " << q.theta_o << " phi " << q.phi << " h " << q.h;
    }
  }
  BcsdfSample s;
  TestRng rng(1);
  if (SampleBcsdf(p, config, q.theta_i, q.h, {0.3, 0.6, 0.2, 0.9}, &s)) {
    ASSERT_TRUE(std::isfinite(s.pdf) && s.pdf > 0.0) << what;
  }
}

// Each hard region alone (120 points each) and all combined at random
// (1200 points): values finite and >= 0, derivatives finite.
TEST(BcsdfHardCases, FiniteValuesAndDerivatives) {
  const BcsdfConfig config = FullConfig();
  TestRng rng(29);
  const auto base_point = [&](FurParams<double>* p, BcsdfQuery* q) {
    *p = RandomParams(rng);
    *q = {rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5), rng.Uniform(-kPi, kPi),
          rng.Uniform(-1.0, 1.0)};
  };
  for (const auto& [name, apply] : HardRegions()) {
    for (int k = 0; k < 120; ++k) {
      FurParams<double> p;
      BcsdfQuery q;
      base_point(&p, &q);
      apply(rng, p, q);
      ExpectFiniteAndNonNegative(p, q, config, name);
    }
  }
  for (int k = 0; k < 1200; ++k) {
    FurParams<double> p;
    BcsdfQuery q;
    base_point(&p, &q);
    std::string what = "combined:";
    for (const auto& [name, apply] : HardRegions()) {
      if (rng.Uniform() < 0.35) {
        apply(rng, p, q);
        what += std::string(" ") + name + ";";
      }
    }
    ExpectFiniteAndNonNegative(p, q, config, what);
  }
}

// Without the medulla (kappa = 0 as a scene effect) the scattered lobes vanish
// and the medulla parameters have no effect.
TEST(BcsdfEffects, NoMedullaIgnoresMedullaParameters) {
  TestRng rng(31);
  const BcsdfConfig no_medulla{nullptr, kAllLobes};
  for (int k = 0; k < 200; ++k) {
    const FurParams<double> p = RandomParams(rng);
    const BcsdfQuery q{rng.Uniform(-1.5, 1.5), rng.Uniform(-1.5, 1.5), rng.Uniform(-kPi, kPi),
                       rng.Uniform(-1.0, 1.0)};
    const BcsdfValue<Jet10> v = EvaluateWithGradient(p, q, no_medulla);
    EXPECT_EQ(v.lobes[kLobeTTs].a, 0.0);
    EXPECT_EQ(v.lobes[kLobeTRTs].a, 0.0);
    for (int i : {int(kKappa), int(kSigmaMS), int(kSigmaMA), int(kG)}) {
      EXPECT_EQ(v.total.v[i], 0.0) << kFurParamNames[i];
    }
  }
}

}  // namespace
}  // namespace hairceres
