// The Embree fiber scene: h convention and distribution, tangents, strand and
// segment indices, occlusion vs intersection, parallel tracing, errors.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "render/fiber_scene.h"
#include "render/groom.h"
#include "render/rng.h"

namespace hairceres {
namespace {


// Kolmogorov-Smirnov statistic of samples against U[-1, 1].
double KsUniform(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const double n = double(x.size());
  double d = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double f = std::clamp(0.5 * (x[i] + 1.0), 0.0, 1.0);
    d = std::max({d, double(i + 1) / n - f, f - double(i) / n});
  }
  return d;
}
// Asymptotic 1% critical value of the one-sample KS statistic.
double KsCritical1Percent(size_t n) { return 1.6276 / std::sqrt(double(n)); }

constexpr float kRadius = 0.01f;

// One straight fiber along +y, from y = -1 to 1, with `points` points (so
// there are joints inside the ray footprint).
Groom StraightFiber(int points = 5, bool reversed = false) {
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < points; ++i) p.emplace_back(0.0f, -1.0f + 2.0f * float(i) / float(points - 1), 0.0f);
  if (reversed) std::reverse(p.begin(), p.end());
  Groom g;
  g.default_radius = kRadius;
  g.AddStrand(p);
  return g;
}

FiberSceneOptions WithType(FiberCurveType type) {
  FiberSceneOptions o;
  o.curve_type = type;
  return o;
}

class FiberSceneCurveTest : public ::testing::TestWithParam<FiberCurveType> {};

// Face-on parallel rays (along -z, offsets uniform across the fiber) give h
// uniform on [-1, 1], equal to x / r with this file's convention
// (cross(dir, u) = cross(-z, y) = +x); the mirrored view (along +z) flips it.
TEST_P(FiberSceneCurveTest, FaceOnHIsUniformAndMirrorFlipsIt) {
  const FiberScene scene(StraightFiber(), WithType(GetParam()));
  Rng rng(20240611);
  const int kRays = 4000;
  std::vector<double> hs;
  int misses = 0;
  double max_error = 0.0;
  for (int i = 0; i < kRays; ++i) {
    const float x = float(rng.Uniform(-1.0, 1.0)) * kRadius;
    const float y = float(rng.Uniform(-0.9, 0.9));
    const auto front = scene.Intersect(Eigen::Vector3f(x, y, 2.0f), Eigen::Vector3f(0, 0, -1));
    const auto back = scene.Intersect(Eigen::Vector3f(x, y, -2.0f), Eigen::Vector3f(0, 0, 1));
    if (!front || !back) {
      // Only grazing rays at the very silhouette may miss.
      EXPECT_GT(std::abs(x), 0.999f * kRadius) << "x=" << x << " y=" << y;
      ++misses;
      continue;
    }
    hs.push_back(front->h);
    EXPECT_GE(front->h, -1.0f);
    EXPECT_LE(front->h, 1.0f);
    max_error = std::max(max_error, std::abs(double(front->h) - double(x) / kRadius));
    EXPECT_NEAR(back->h, -front->h, 2e-3f) << "x=" << x;
  }
  EXPECT_LT(misses, kRays / 200);
  EXPECT_LT(max_error, 2e-3) << FiberCurveTypeName(GetParam());
  const double ks = KsUniform(hs);
  EXPECT_LT(ks, KsCritical1Percent(hs.size())) << "n=" << hs.size();
  // Rays clearly outside the fiber miss.
  for (int i = 0; i < 200; ++i) {
    const float x = float(rng.Uniform(1.02, 3.0)) * kRadius * (i % 2 ? 1.0f : -1.0f);
    EXPECT_FALSE(scene.Intersect(Eigen::Vector3f(x, 0.1f, 2.0f), Eigen::Vector3f(0, 0, -1))) << x;
  }
}

// The h convention holds for oblique rays too: aim at a known offset b along
// cross(dir, u) from the axis and expect h = b / r.
TEST_P(FiberSceneCurveTest, ObliqueRaysRecoverTheirOffset) {
  const FiberScene scene(StraightFiber(9), WithType(GetParam()));
  const Eigen::Vector3f u(0, 1, 0);
  Rng rng(7);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const double theta = rng.Uniform(-1.0, 1.0);  // inclination from the normal plane, radians
    const double phi = rng.Uniform(0.0, 2.0 * M_PI);
    const Eigen::Vector3f dir(std::cos(theta) * std::cos(phi), std::sin(theta), std::cos(theta) * std::sin(phi));
    const Eigen::Vector3f side = dir.cross(u).normalized();
    const float b = float(rng.Uniform(-0.98, 0.98));
    const Eigen::Vector3f target = Eigen::Vector3f(0.0f, float(rng.Uniform(-0.5, 0.5)), 0.0f) + b * kRadius * side;
    const auto hit = scene.Intersect(target - 3.0f * dir, dir);
    ASSERT_TRUE(hit) << "b=" << b << " theta=" << theta;
    ++hits;
    EXPECT_NEAR(hit->h, b, 2e-3f);
    EXPECT_NEAR(hit->t, 3.0f, 1.01f * kRadius / std::cos(theta) + 1e-4f);
    EXPECT_NEAR(hit->tangent.dot(u), 1.0f, 1e-5f);
    EXPECT_NEAR(hit->normal.norm(), 1.0f, 1e-5f);
    EXPECT_LT(hit->normal.dot(dir), 1e-3f);  // faces the ray (front hit)
  }
  EXPECT_EQ(hits, 2000);
}

// The tangent at a hit is the strand direction, root to tip.
TEST_P(FiberSceneCurveTest, TangentIsStrandDirection) {
  for (bool reversed : {false, true}) {
    const FiberScene scene(StraightFiber(5, reversed), WithType(GetParam()));
    const auto hit = scene.Intersect(Eigen::Vector3f(0.003f, 0.3f, 2.0f), Eigen::Vector3f(0, 0, -1));
    ASSERT_TRUE(hit);
    EXPECT_TRUE(hit->tangent.isApprox(Eigen::Vector3f(0, reversed ? -1.0f : 1.0f, 0), 1e-5f)) << hit->tangent;
    // Reversing the tangent flips h, as a mirrored view does.
    EXPECT_NEAR(hit->h, reversed ? -0.3f : 0.3f, 2e-3f);
    EXPECT_EQ(hit->strand, 0);
    // y = 0.3 lies in segment 2 ([0, 0.5]) of the forward strand, 1 of the reversed one.
    EXPECT_EQ(hit->segment, reversed ? 1 : 2);
    EXPECT_NEAR(hit->radius, kRadius, 1e-6f);
  }
}

// Occluded() agrees with Intersect() on a fur ball, for full and clipped rays.
TEST_P(FiberSceneCurveTest, OcclusionAgreesWithIntersection) {
  FurBallOptions fo;
  fo.num_strands = 2000;
  const FiberScene scene(MakeFurBall(fo), WithType(GetParam()));
  Rng rng(3);
  int hits = 0, mismatches = 0;
  const int kRays = 4000;
  for (int i = 0; i < kRays; ++i) {
    Eigen::Vector3f target(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5));
    Eigen::Vector3f origin(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    origin = 2.0f * origin.normalized();
    const Eigen::Vector3f dir = (target - origin).normalized();
    const auto hit = scene.Intersect(origin, dir);
    EXPECT_EQ(scene.Occluded(origin, dir), hit.has_value());
    if (!hit) continue;
    ++hits;
    EXPECT_TRUE(scene.Occluded(origin, dir, 0.0f, hit->t * 1.0001f));
    // Nothing is closer than the closest hit.
    if (scene.Occluded(origin, dir, 0.0f, hit->t * 0.9999f)) ++mismatches;
    EXPECT_TRUE(hit->position.isApprox(origin + hit->t * dir, 1e-6f));
  }
  EXPECT_GT(hits, kRays / 10);
  EXPECT_LE(mismatches, hits / 1000);
}

// The reported strand and segment contain the hit point.
TEST_P(FiberSceneCurveTest, HitLiesOnReportedSegment) {
  FurBallOptions fo;
  fo.num_strands = 1000;
  fo.points_per_strand = 12;
  const Groom groom = MakeFurBall(fo);
  const FiberScene scene(groom, WithType(GetParam()));
  Rng rng(11);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3f origin(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    origin = 2.0f * origin.normalized();
    const Eigen::Vector3f dir = (Eigen::Vector3f(rng.Uniform(-.4, .4), rng.Uniform(-.4, .4), 0) - origin).normalized();
    const auto hit = scene.Intersect(origin, dir);
    if (!hit) continue;
    ++hits;
    ASSERT_GE(hit->strand, 0);
    ASSERT_LT(hit->strand, groom.num_strands());
    ASSERT_GE(hit->segment, 0);
    ASSERT_LT(hit->segment, groom.strand_size(hit->strand) - 1);
    // h and the tangent come from the axis point closest to the ray, which may
    // lie on a neighbour of the segment whose surface was hit; the hit point
    // is on the tube of one of the three.
    float distance = std::numeric_limits<float>::infinity(), chord = 0.0f;
    const int first = groom.strand_begin(hit->strand);
    for (int k = std::max(hit->segment - 1, 0); k <= std::min(hit->segment + 1, groom.strand_size(hit->strand) - 2);
         ++k) {
      const Eigen::Vector3f a = groom.point(first + k), b = groom.point(first + k + 1);
      const float s = std::clamp((hit->position - a).dot(b - a) / (b - a).squaredNorm(), 0.0f, 1.0f);
      distance = std::min(distance, (hit->position - (a + s * (b - a))).norm());
      chord = std::max(chord, (b - a).norm());
    }
    // Exact tubes for linear curves; cubic curves deviate from the chords.
    const float tolerance = 1.01f * fo.radius + (IsLinear(GetParam()) ? 0.0f : 0.25f * chord);
    EXPECT_LT(distance, tolerance) << FiberCurveTypeName(GetParam());
    if (IsLinear(GetParam())) {
      const Eigen::Vector3f a = groom.point(first + hit->segment), b = groom.point(first + hit->segment + 1);
      EXPECT_NEAR(hit->tangent.dot((b - a).normalized()), 1.0f, 1e-5f);
    }
  }
  EXPECT_GT(hits, 100);
}

// IntersectMany (TBB) answers exactly as sequential Intersect calls.
TEST_P(FiberSceneCurveTest, ParallelMatchesSequential) {
  const FiberScene scene(MakeFurBall(), WithType(GetParam()));
  Rng rng(5);
  std::vector<FiberRay> rays(20000);
  for (FiberRay& r : rays) {
    r.origin = Eigen::Vector3f(rng.Uniform(-1, 1), rng.Uniform(-1, 1), 2.0f);
    r.dir = Eigen::Vector3f(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.2, 0.2), -1.0f);
  }
  std::vector<std::optional<FiberHit>> hits;
  std::vector<char> occluded;
  scene.IntersectMany(rays, &hits);
  scene.OccludedMany(rays, &occluded);
  ASSERT_EQ(hits.size(), rays.size());
  ASSERT_EQ(occluded.size(), rays.size());
  int num_hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const auto expected = scene.Intersect(rays[i]);
    ASSERT_EQ(hits[i].has_value(), expected.has_value()) << i;
    EXPECT_EQ(bool(occluded[i]), expected.has_value()) << i;
    if (!expected) continue;
    ++num_hits;
    EXPECT_EQ(hits[i]->t, expected->t);
    EXPECT_EQ(hits[i]->h, expected->h);
    EXPECT_EQ(hits[i]->strand, expected->strand);
    EXPECT_EQ(hits[i]->segment, expected->segment);
  }
  EXPECT_GT(num_hits, 1000);
}

INSTANTIATE_TEST_SUITE_P(FiberScene, FiberSceneCurveTest,
                         ::testing::Values(FiberCurveType::kRoundLinear, FiberCurveType::kConeLinear,
                                           FiberCurveType::kFlatLinear, FiberCurveType::kRoundCatmullRom,
                                           FiberCurveType::kFlatCatmullRom, FiberCurveType::kRoundBSpline,
                                           FiberCurveType::kFlatBSpline),
                         [](const ::testing::TestParamInfo<FiberCurveType>& info) {
                           return std::string(FiberCurveTypeName(info.param));
                         });

TEST(FiberScene, DefaultIsRoundLinear) {
  EXPECT_EQ(FiberSceneOptions{}.curve_type, FiberCurveType::kRoundLinear);
}

TEST(FiberScene, SwatchStrandIndices) {
  StraightSwatchOptions so;
  so.num_strands = 32;
  so.jitter = 0.0f;
  so.radius = 0.004f;  // spacing 1/32 > 2 r: strands do not overlap in x
  const Groom groom = MakeStraightSwatch(so);
  const FiberScene scene(groom);
  for (int s = 0; s < groom.num_strands(); ++s) {
    const Eigen::Vector3f root = groom.point(groom.strand_begin(s));
    const auto hit = scene.Intersect(Eigen::Vector3f(root.x(), 0.5f, 1.0f), Eigen::Vector3f(0, 0, -1));
    ASSERT_TRUE(hit) << s;
    EXPECT_EQ(hit->strand, s);
    EXPECT_NEAR(hit->h, 0.0f, 1e-3f);
    EXPECT_NEAR(hit->t, 1.0f - root.z() - so.radius, 1e-4f);
  }
  // Between strands: no hit.
  EXPECT_FALSE(scene.Intersect(Eigen::Vector3f(groom.point(0).x() + 0.5f / 32, 0.5f, 1.0f),
                               Eigen::Vector3f(0, 0, -1)));
  EXPECT_TRUE(scene.bounds().contains(groom.Bounds(false)));
}

// Distance from the line (o, unit d) to segment [a, b], in double.
double LineSegmentDistance(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                           const Eigen::Vector3d& b) {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 4000; ++i) {  // brute force: this is the reference
    const Eigen::Vector3d w = a + (b - a) * (i / 4000.0) - o;
    best = std::min(best, (w - w.dot(d) * d).norm());
  }
  return best;
}

// Regression: Embree's round linear curves use absolute epsilons, so a
// metre-scale groom of 30 um fibers used to get hits up to 1.3 radii from
// the axis at every joint. FiberScene rescales internally; check the
// silhouette and |h| against the exact tube around the polyline.
TEST(FiberScene, ThinBentFiberHasExactSilhouette) {
  const float r = 3e-5f, length = 1e-3f, bend = 6.0f * float(M_PI) / 180.0f;
  const Eigen::Vector3f p0(-length, 1.5f, 0.0f), p1(0.0f, 1.5f, 0.0f),
      p2 = p1 + length * Eigen::Vector3f(std::cos(bend), std::sin(bend), 0.0f);
  Groom g;
  g.default_radius = r;
  g.AddStrand({p0, p1, p2});
  const FiberScene scene(g);
  const Eigen::Vector3f dir = Eigen::Vector3f(0.7f, 0.7f, -1.0f).normalized();
  int hits = 0;
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 60; ++j) {
      const Eigen::Vector3f target = p1 + Eigen::Vector3f(-3 * r + 6 * r * i / 59.0f, -3 * r + 6 * r * j / 59.0f, 0);
      const Eigen::Vector3f origin = target - 0.5f * dir;
      const Eigen::Vector3d o = origin.cast<double>(), d = dir.cast<double>().normalized();
      const double distance = std::min(LineSegmentDistance(o, d, p0.cast<double>(), p1.cast<double>()),
                                       LineSegmentDistance(o, d, p1.cast<double>(), p2.cast<double>())) /
                              r;
      const auto hit = scene.Intersect(origin, dir);
      if (distance < 0.99) {
        EXPECT_TRUE(hit) << "distance/r = " << distance;
      } else if (distance > 1.01) {
        EXPECT_FALSE(hit) << "distance/r = " << distance;
      }
      if (hit) {
        ++hits;
        EXPECT_NEAR(std::abs(hit->h), distance, 0.01);
      }
    }
  }
  EXPECT_GT(hits, 500);
}

TEST(FiberScene, TnearTfarClipHits) {
  const FiberScene scene(StraightFiber());
  const Eigen::Vector3f o(0, 0.2f, 2.0f), d(0, 0, -1);
  ASSERT_TRUE(scene.Intersect(o, d));
  EXPECT_FALSE(scene.Intersect(o, d, 0.0f, 1.5f));
  EXPECT_FALSE(scene.Occluded(o, d, 0.0f, 1.5f));
  EXPECT_FALSE(scene.Intersect(o, d, 2.5f));
  EXPECT_FALSE(scene.Occluded(o, d, 2.5f));
}

TEST(FiberScene, ZeroLengthSegmentGetsStrandTangent) {
  Groom g;
  g.default_radius = kRadius;
  g.AddStrand({{0, -1, 0}, {0, 0, 0}, {0, 0, 0}, {0, 1, 0}});
  const FiberScene scene(g);
  // Hit the sphere at the duplicated joint from the side.
  const auto hit = scene.Intersect(Eigen::Vector3f(0, 0, 2), Eigen::Vector3f(0, 0, -1));
  ASSERT_TRUE(hit);
  EXPECT_TRUE(hit->tangent.allFinite());
  EXPECT_NEAR(hit->tangent.norm(), 1.0f, 1e-5f);
  EXPECT_TRUE(std::isfinite(hit->h));
}

TEST(FiberScene, InvalidGroomThrows) {
  EXPECT_THROW(FiberScene{Groom{}}, FiberSceneError);
  Groom nan = StraightFiber();
  nan.positions[4] = std::nanf("");
  EXPECT_THROW(FiberScene{nan}, FiberSceneError);
}

TEST(FiberScene, EmbreeErrorsBecomeExceptions) {
  FiberSceneOptions o;
  o.device_config = "threads=abc";  // rtcNewDevice rejects this
  try {
    FiberScene scene(StraightFiber(), o);
    ADD_FAILURE() << "no FiberSceneError";
  } catch (const FiberSceneError& e) {
    EXPECT_NE(std::string(e.what()).find("Embree error"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hairceres
