// Light sampling: irradiance estimates against closed forms (within 4
// standard errors, fixed seeds), LightPdf against SampleLight's pdf, sphere
// light hits, the MIS combination the integrator is told to use, and light
// selection.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "render/bcsdf_math.h"
#include "render/lights.h"
#include "render/scene.h"
#include "render/rng.h"

namespace hairceres {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSamples = 400000;


struct Estimate {
  double mean = 0.0;
  double std_error = 0.0;
};

class Accumulator {
 public:
  void Add(double x) {
    sum_ += x;
    sum2_ += x * x;
    ++n_;
  }
  Estimate Get() const {
    const double mean = sum_ / n_;
    const double var = std::max(0.0, sum2_ / n_ - mean * mean);
    return {mean, std::sqrt(var / (n_ - 1))};
  }

 private:
  double sum_ = 0.0, sum2_ = 0.0;
  long n_ = 0;
};

// Expects |estimate - expected| <= 4 standard errors (plus 1e-9 relative
// slack for estimators whose variance is zero).
void ExpectWithin4Se(const Estimate& e, double expected) {
  EXPECT_NEAR(e.mean, expected, 4.0 * e.std_error + 1e-9 * std::abs(expected))
      << "std error " << e.std_error;
}

// E = integral over the hemisphere around n of L cos, by light sampling.
Estimate IrradianceByLightSampling(const Light& light, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                                   uint64_t seed, int samples = kSamples) {
  Rng rng(seed);
  Accumulator acc;
  for (int i = 0; i < samples; ++i) {
    const double u1 = rng.Uniform(), u2 = rng.Uniform();
    LightSample s;
    if (!SampleLight(light, p, u1, u2, &s)) {
      acc.Add(0.0);
      continue;
    }
    EXPECT_NEAR(s.wi.norm(), 1.0, 1e-12);
    acc.Add(s.radiance * std::max(0.0, n.dot(s.wi)) / s.pdf);
  }
  return acc.Get();
}

// Cosine-weighted hemisphere direction around n.
Eigen::Vector3d CosineHemisphere(const Eigen::Vector3d& n, double u1, double u2) {
  const double r = std::sqrt(u1), phi = 2 * kPi * u2;
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d t = n.cross(a).normalized(), b = n.cross(t);
  return (r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1 - u1)) * n).normalized();
}

// The same integral by cosine sampling and LightRadiance (a "BSDF" strategy).
Estimate IrradianceByCosineSampling(const Light& light, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                                    uint64_t seed) {
  Rng rng(seed);
  Accumulator acc;
  for (int i = 0; i < kSamples; ++i) {
    const double u1 = rng.Uniform(), u2 = rng.Uniform();
    const Eigen::Vector3d wi = CosineHemisphere(n, u1, u2);
    acc.Add(kPi * LightRadiance(light, p, wi, kInf, nullptr));  // cos / pdf = pi
  }
  return acc.Get();
}

const Eigen::Vector3d kZ(0, 0, 1);

TEST(LightSampling, DirectionalIrradiance) {
  const Light light = Light::Directional(Eigen::Vector3d(1, 1, 1), 2.0);
  LightSample s;
  ASSERT_TRUE(SampleLight(light, Eigen::Vector3d(5, 6, 7), 0.3, 0.7, &s));
  EXPECT_TRUE(s.is_delta);
  EXPECT_EQ(s.pdf, 1.0);
  EXPECT_EQ(s.distance, kInf);
  EXPECT_LT((s.wi - Eigen::Vector3d(1, 1, 1).normalized()).norm(), 1e-15);
  EXPECT_NEAR(s.radiance * kZ.dot(s.wi), 2.0 / std::sqrt(3.0), 1e-14);
  EXPECT_EQ(LightPdf(light, Eigen::Vector3d::Zero(), s.wi), 0.0);
}

TEST(LightSampling, PointIrradiance) {
  const Eigen::Vector3d pos(1, 2, 3), p(0, 0, 0.5);
  const Light light = Light::Point(pos, 5.0);
  LightSample s;
  ASSERT_TRUE(SampleLight(light, p, 0.1, 0.9, &s));
  EXPECT_TRUE(s.is_delta);
  EXPECT_EQ(s.pdf, 1.0);
  const Eigen::Vector3d d = pos - p;
  EXPECT_NEAR(s.distance, d.norm(), 1e-14);
  EXPECT_NEAR(s.radiance * kZ.dot(s.wi), 5.0 * d.normalized().z() / d.squaredNorm(), 1e-14);
  EXPECT_EQ(LightPdf(light, p, s.wi), 0.0);
  EXPECT_FALSE(SampleLight(light, pos, 0.1, 0.9, &s));  // at the light
}

TEST(LightSampling, SphereFacingIrradiance) {
  const Light light = Light::Sphere(Eigen::Vector3d(0, 0, 3), 1.0, 2.0);
  ExpectWithin4Se(IrradianceByLightSampling(light, Eigen::Vector3d::Zero(), kZ, 1), kPi * 2.0 / 9.0);
}

TEST(LightSampling, SphereTiltedIrradiance) {
  // theta_max = asin(1/3) = 19.5 degrees, tilted 40 degrees: fully above the horizon,
  // where E = pi L sin^2(theta_max) cos(tilt).
  const double tilt = 40.0 * kPi / 180.0;
  const Eigen::Vector3d c = 3.0 * Eigen::Vector3d(std::sin(tilt), 0, std::cos(tilt)) + Eigen::Vector3d(1, 2, 3);
  const Light light = Light::Sphere(c, 1.0, 2.0);
  ExpectWithin4Se(IrradianceByLightSampling(light, Eigen::Vector3d(1, 2, 3), kZ, 2),
                  kPi * 2.0 / 9.0 * std::cos(tilt));
}

TEST(LightSampling, TinyDistantSphereIsStable) {
  // 1 - cos(theta_max) ~ 5e-13 here: naive 1 - sqrt(1 - s^2) would lose most digits.
  const Light light = Light::Sphere(Eigen::Vector3d(0, 0, 100), 1e-4, 3.0);
  const Estimate e = IrradianceByLightSampling(light, Eigen::Vector3d::Zero(), kZ, 3, 1000);
  EXPECT_NEAR(e.mean, kPi * 3.0 * 1e-12, 1e-9 * kPi * 3.0 * 1e-12);
}

TEST(LightSampling, InsideSphereIrradiance) {
  // Every direction sees the sphere: E = pi L.
  const Light light = Light::Sphere(Eigen::Vector3d(0.1, 0.2, 0.0), 1.0, 2.0);
  ExpectWithin4Se(IrradianceByLightSampling(light, Eigen::Vector3d::Zero(), kZ, 4), kPi * 2.0);
  ExpectWithin4Se(IrradianceByCosineSampling(light, Eigen::Vector3d::Zero(), kZ, 5), kPi * 2.0);
}

TEST(LightSampling, EnvironmentIrradiance) {
  const Light light = Light::Environment(0.7);
  ExpectWithin4Se(IrradianceByLightSampling(light, Eigen::Vector3d(3, 2, 1), kZ, 6), kPi * 0.7);
  ExpectWithin4Se(IrradianceByCosineSampling(light, Eigen::Vector3d(3, 2, 1), kZ, 7), kPi * 0.7);
}

TEST(LightSampling, SphereAcrossTheHorizonAgreesWithCosineSampling) {
  // No simple closed form: two independent strategies must agree.
  const Light light = Light::Sphere(Eigen::Vector3d(2, 0, 0.3), 1.0, 1.5);
  const Estimate a = IrradianceByLightSampling(light, Eigen::Vector3d::Zero(), kZ, 8);
  const Estimate b = IrradianceByCosineSampling(light, Eigen::Vector3d::Zero(), kZ, 9);
  EXPECT_GT(a.mean, 0.0);
  EXPECT_NEAR(a.mean, b.mean, 4.0 * std::hypot(a.std_error, b.std_error));
}

TEST(LightSampling, ZeroStrengthLightsGiveNoSample) {
  LightSample s;
  const Eigen::Vector3d p = Eigen::Vector3d::Zero();
  EXPECT_FALSE(SampleLight(Light::Directional(kZ, 0.0), p, 0.5, 0.5, &s));
  EXPECT_FALSE(SampleLight(Light::Point(kZ, 0.0), p, 0.5, 0.5, &s));
  EXPECT_FALSE(SampleLight(Light::Sphere(3 * kZ, 1.0, 0.0), p, 0.5, 0.5, &s));
  EXPECT_FALSE(SampleLight(Light::Environment(0.0), p, 0.5, 0.5, &s));
}

// --- pdfs ------------------------------------------------------------------

struct PdfCase {
  const char* name;
  Light light;
  Eigen::Vector3d p;
};

std::vector<PdfCase> PdfCases() {
  return {{"sphere_outside", Light::Sphere(Eigen::Vector3d(0.5, -1, 2), 1.0, 1.0), Eigen::Vector3d::Zero()},
          {"sphere_near", Light::Sphere(Eigen::Vector3d(0, 0, 1.05), 1.0, 1.0), Eigen::Vector3d::Zero()},
          {"sphere_inside", Light::Sphere(Eigen::Vector3d(0.3, 0, 0), 1.0, 1.0), Eigen::Vector3d::Zero()},
          {"environment", Light::Environment(1.0), Eigen::Vector3d(1, 1, 1)}};
}

TEST(LightPdfs, MatchSampleLight) {
  for (const PdfCase& c : PdfCases()) {
    SCOPED_TRACE(c.name);
    Rng rng(11);
    for (int i = 0; i < 5000; ++i) {
      const double u1 = rng.Uniform(), u2 = rng.Uniform();
      LightSample s;
      ASSERT_TRUE(SampleLight(c.light, c.p, u1, u2, &s));
      EXPECT_FALSE(s.is_delta);
      EXPECT_NEAR(LightPdf(c.light, c.p, s.wi), s.pdf, 1e-8 * s.pdf) << u1 << " " << u2;
      if (c.light.type == LightType::kSphere) {
        // The sample is on the sphere and a ray along wi hits it there.
        const Eigen::Vector3d q = c.p + s.distance * s.wi;
        EXPECT_NEAR((q - c.light.position).norm(), c.light.radius, 1e-9);
        double t = 0.0;
        EXPECT_EQ(LightRadiance(c.light, c.p, s.wi, kInf, &t), c.light.radiance);
        EXPECT_NEAR(t, s.distance, 1e-9);
      }
    }
  }
}

TEST(LightPdfs, IntegrateToOne) {
  for (const PdfCase& c : PdfCases()) {
    SCOPED_TRACE(c.name);
    Rng rng(12);
    Accumulator acc;
    for (int i = 0; i < kSamples; ++i) {
      // Uniform direction on the sphere, density 1 / 4 pi.
      const double z = 1 - 2 * rng.Uniform(), phi = 2 * kPi * rng.Uniform();
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      acc.Add(4 * kPi * LightPdf(c.light, c.p, Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z)));
    }
    ExpectWithin4Se(acc.Get(), 1.0);
  }
}

TEST(LightPdfs, ZeroOutsideTheCone) {
  const Light light = Light::Sphere(Eigen::Vector3d(0, 0, 3), 1.0, 1.0);
  EXPECT_GT(LightPdf(light, Eigen::Vector3d::Zero(), kZ), 0.0);
  EXPECT_EQ(LightPdf(light, Eigen::Vector3d::Zero(), -kZ), 0.0);  // behind
  EXPECT_EQ(LightPdf(light, Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 1).normalized()), 0.0);
}

// --- radiance along rays ------------------------------------------------------

TEST(LightRadiances, SphereHitByARay) {
  const Light light = Light::Sphere(Eigen::Vector3d(0, 0, 0), 1.0, 4.0);
  double t = 0.0;
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0, 0, 5), -kZ, kInf, &t), 4.0);
  EXPECT_NEAR(t, 4.0, 1e-14);
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0, 0, 5), -kZ, 3.9, &t), 0.0);  // a fibre is in front
  EXPECT_EQ(t, kInf);
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0, 0, 5), kZ, kInf, &t), 0.0);  // away from it
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(1.01, 0, 5), -kZ, kInf, &t), 0.0);  // just misses
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0.99, 0, 5), -kZ, kInf, &t), 4.0);  // just hits
  EXPECT_NEAR(t, 5.0 - std::sqrt(1 - 0.99 * 0.99), 1e-12);
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0, 0, 0.5), kZ, kInf, &t), 4.0);  // from inside
  EXPECT_NEAR(t, 0.5, 1e-14);
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d(0, 0, 5), -kZ, kInf, nullptr), 4.0);
}

TEST(LightRadiances, EnvironmentOnlyForEscapingRays) {
  const Light light = Light::Environment(0.3);
  double t = 0.0;
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d::Zero(), kZ, kInf, &t), 0.3);
  EXPECT_EQ(t, kInf);
  EXPECT_EQ(LightRadiance(light, Eigen::Vector3d::Zero(), kZ, 10.0, &t), 0.0);
}

TEST(LightRadiances, DeltaLightsAreNeverHit) {
  EXPECT_EQ(LightRadiance(Light::Directional(kZ, 1.0), Eigen::Vector3d::Zero(), kZ, kInf, nullptr), 0.0);
  EXPECT_EQ(LightRadiance(Light::Point(kZ, 1.0), Eigen::Vector3d::Zero(), kZ, kInf, nullptr), 0.0);
}

// --- MIS as documented in lights.h ----------------------------------------

TEST(LightMis, NextEventPlusBsdfSamplingIsUnbiased) {
  // A sphere fully above the horizon (closed form), the environment and a directional
  // light; the "BCSDF" is a cosine lobe: f * cos = cos, pdf_bcsdf = cos / pi.
  const double tilt = 30.0 * kPi / 180.0;
  const Eigen::Vector3d p(0.2, 0.1, 0.0);
  const std::vector<Light> lights = {
      Light::Sphere(p + 2.0 * Eigen::Vector3d(std::sin(tilt), 0, std::cos(tilt)), 0.5, 3.0),
      Light::Environment(0.2), Light::Directional(Eigen::Vector3d(0, 1, 1), 0.5)};
  const double expected = kPi * 3.0 * 0.0625 * std::cos(tilt) + kPi * 0.2 + 0.5 * std::sqrt(0.5);
  const LightSelector selector(lights, Eigen::Vector3d::Zero(), 1.0);

  Rng rng(13);
  Accumulator acc;
  for (int i = 0; i < kSamples; ++i) {
    double contribution = 0.0;
    // Next-event estimation.
    double pmf = 0.0;
    const int j = selector.Pick(rng.Uniform(), &pmf);
    LightSample s;
    const double u1 = rng.Uniform(), u2 = rng.Uniform();
    if (SampleLight(lights[j], p, u1, u2, &s)) {
      const double cos = std::max(0.0, kZ.dot(s.wi));
      if (s.is_delta) {
        contribution += cos * s.radiance / pmf;
      } else {
        const double w = PowerHeuristic(pmf * s.pdf, cos / kPi);
        contribution += cos * s.radiance * w / (pmf * s.pdf);
      }
    }
    // BCSDF sampling, against every light.
    const Eigen::Vector3d wi = CosineHemisphere(kZ, rng.Uniform(), rng.Uniform());
    const double pdf_b = kZ.dot(wi) / kPi;
    for (int k = 0; k < static_cast<int>(lights.size()); ++k) {
      const double le = LightRadiance(lights[k], p, wi, kInf, nullptr);
      if (le > 0.0) {
        const double w = PowerHeuristic(pdf_b, selector.Pmf(k) * LightPdf(lights[k], p, wi));
        contribution += kZ.dot(wi) / pdf_b * le * w;
      }
    }
    acc.Add(contribution);
  }
  ExpectWithin4Se(acc.Get(), expected);
}

// --- light selection --------------------------------------------------------

TEST(LightSelection, ProportionalToWeights) {
  const LightSelector selector(std::vector<double>{1.0, 0.0, 3.0});
  EXPECT_EQ(selector.size(), 3);
  EXPECT_DOUBLE_EQ(selector.Pmf(0), 0.25);
  EXPECT_EQ(selector.Pmf(1), 0.0);
  EXPECT_DOUBLE_EQ(selector.Pmf(2), 0.75);
  std::vector<int> counts(3, 0);
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    double pmf = 0.0;
    const int k = selector.Pick((i + 0.5) / n, &pmf);
    ++counts[k];
    EXPECT_EQ(pmf, selector.Pmf(k));
  }
  EXPECT_EQ(counts[0], 25000);
  EXPECT_EQ(counts[1], 0);
  EXPECT_EQ(counts[2], 75000);
  EXPECT_EQ(selector.Pick(0.0, nullptr), 0);
  EXPECT_EQ(selector.Pick(std::nextafter(1.0, 0.0), nullptr), 2);
  EXPECT_EQ(selector.Pick(1.0, nullptr), 2);
}

TEST(LightSelection, TrailingAndLeadingZeroWeightsAreNeverPicked) {
  const LightSelector selector(std::vector<double>{0.0, 2.0, 0.0, 0.0});
  for (double u : {0.0, 0.3, 0.999999, std::nextafter(1.0, 0.0), 1.0}) EXPECT_EQ(selector.Pick(u, nullptr), 1);
}

TEST(LightSelection, UniformWhenAllWeightsAreZero) {
  const LightSelector selector(std::vector<double>{0.0, 0.0});
  EXPECT_EQ(selector.Pmf(0), 0.5);
  EXPECT_EQ(selector.Pick(0.25, nullptr), 0);
  EXPECT_EQ(selector.Pick(0.75, nullptr), 1);
}

TEST(LightSelection, PowerEstimatesAreFluenceAtTheCentre) {
  const Eigen::Vector3d c(1, 0, 0);
  EXPECT_EQ(LightPowerEstimate(Light::Directional(kZ, 2.0), c, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(LightPowerEstimate(Light::Point(Eigen::Vector3d(1, 0, 2), 8.0), c, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(LightPowerEstimate(Light::Point(c, 8.0), c, 0.5), 32.0);  // clamped distance
  EXPECT_DOUBLE_EQ(LightPowerEstimate(Light::Environment(1.0), c, 0.5), 4 * kPi);
  EXPECT_DOUBLE_EQ(LightPowerEstimate(Light::Sphere(c, 1.0, 1.0), c, 0.5), 4 * kPi);
  // Cone of half-angle 30 degrees: 2 pi (1 - cos 30).
  EXPECT_NEAR(LightPowerEstimate(Light::Sphere(Eigen::Vector3d(1, 0, 2), 1.0, 1.0), c, 0.5),
              2 * kPi * (1 - std::sqrt(3.0) / 2), 1e-14);

  const std::vector<Light> lights = {Light::Directional(kZ, 1.0), Light::Environment(1.0 / (4 * kPi)),
                                     Light::Point(Eigen::Vector3d(1, 0, 2), 4.0)};
  const LightSelector selector(lights, c, 0.5);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(selector.Pmf(i), 1.0 / 3.0, 1e-15);
}

}  // namespace
}  // namespace hairceres
