#include "render/lights.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glog/logging.h>

namespace hairceres {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

// An orthonormal basis (t, b) completing unit n (Duff et al. 2017).
void OrthonormalBasis(const Eigen::Vector3d& n, Eigen::Vector3d* t, Eigen::Vector3d* b) {
  const double sign = std::copysign(1.0, n.z());
  const double a = -1.0 / (sign + n.z());
  const double c = n.x() * n.y() * a;
  *t = Eigen::Vector3d(1.0 + sign * n.x() * n.x() * a, sign * c, -sign * n.x());
  *b = Eigen::Vector3d(c, sign + n.y() * n.y() * a, -n.y());
}

Eigen::Vector3d UniformSphere(double u1, double u2) {
  const double z = 1.0 - 2.0 * u1;
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = 2.0 * kPi * u2;
  return Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z);
}

// The roots t0 <= t1 of |o + t d - c| = r for unit d; false if the line
// misses. The closest-approach form keeps precision for distant spheres
// (Haines et al., "Precision improvements for ray/sphere intersection").
bool IntersectSphereLine(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                         double* t0, double* t1) {
  const Eigen::Vector3d f = o - c;
  const double b = -f.dot(d);
  const double perp2 = (f + b * d).squaredNorm();
  const double disc = r * r - perp2;
  if (disc < 0.0) return false;
  const double q = b + std::copysign(std::sqrt(disc), b);
  const double c_coef = f.squaredNorm() - r * r;
  if (q == 0.0) {  // the origin is at the centre of a zero-radius sphere
    *t0 = *t1 = 0.0;
    return true;
  }
  *t0 = c_coef / q;
  *t1 = q;
  if (*t0 > *t1) std::swap(*t0, *t1);
  return true;
}

// 1 - cos(theta_max) of the cone a sphere subtends from distance dc > r,
// without the cancellation of 1 - sqrt(1 - sin^2) for small spheres.
double OneMinusCosThetaMax(double r, double dc) {
  const double sin2_max = (r / dc) * (r / dc);
  const double cos_max = std::sqrt(std::max(0.0, 1.0 - sin2_max));
  return sin2_max / (1.0 + cos_max);
}

bool SampleSphereCone(const Light& light, const Eigen::Vector3d& p, double u1, double u2, LightSample* s) {
  const Eigen::Vector3d to_center = light.position - p;
  const double dc = to_center.norm();
  const Eigen::Vector3d w = to_center / dc;
  const double r = light.radius;
  const double sin2_max = (r / dc) * (r / dc);
  const double one_minus_cos_max = OneMinusCosThetaMax(r, dc);
  // Uniform in solid angle: 1 - cos(theta) is uniform in [0, 1 - cos_max].
  const double one_minus_cos = u1 * one_minus_cos_max;
  const double cos_theta = 1.0 - one_minus_cos;
  const double sin2_theta = one_minus_cos * (2.0 - one_minus_cos);
  const double sin_theta = std::sqrt(std::max(0.0, sin2_theta));
  const double phi = 2.0 * kPi * u2;
  Eigen::Vector3d t, b;
  OrthonormalBasis(w, &t, &b);
  s->wi = (cos_theta * w + sin_theta * (std::cos(phi) * t + std::sin(phi) * b)).normalized();
  // Near intersection along wi: dc cos - sqrt(r^2 - dc^2 sin^2), with the
  // difference of the two small squares taken before scaling by dc.
  s->distance = dc * (cos_theta - std::sqrt(std::max(0.0, sin2_max - sin2_theta)));
  s->radiance = light.radiance;
  s->pdf = 1.0 / (2.0 * kPi * one_minus_cos_max);
  s->is_delta = false;
  return std::isfinite(s->pdf) && s->distance > 0.0;
}

bool SampleSphereArea(const Light& light, const Eigen::Vector3d& p, double u1, double u2, LightSample* s) {
  const Eigen::Vector3d n = UniformSphere(u1, u2);
  const Eigen::Vector3d q = light.position + light.radius * n;
  const Eigen::Vector3d d = q - p;
  const double dist = d.norm();
  if (!(dist > 0.0)) return false;
  s->wi = d / dist;
  const double cos_light = std::abs(n.dot(s->wi));
  if (!(cos_light > 0.0)) return false;
  s->distance = dist;
  s->radiance = light.radiance;
  s->pdf = dist * dist / (4.0 * kPi * light.radius * light.radius * cos_light);
  s->is_delta = false;
  return std::isfinite(s->pdf);
}

bool InsideSphere(const Light& light, const Eigen::Vector3d& p) {
  return (p - light.position).norm() <= light.radius;
}

double SpherePdf(const Light& light, const Eigen::Vector3d& p, const Eigen::Vector3d& wi) {
  double t0, t1;
  if (!IntersectSphereLine(light.position, light.radius, p, wi, &t0, &t1)) return 0.0;
  if (!InsideSphere(light, p)) {
    if (t0 <= 0.0) return 0.0;  // the sphere is behind
    return 1.0 / (2.0 * kPi * OneMinusCosThetaMax(light.radius, (light.position - p).norm()));
  }
  // Area sampling: the point is where the ray leaves the sphere.
  const double t = t1;
  if (!(t > 0.0)) return 0.0;
  const Eigen::Vector3d n = (p + t * wi - light.position) / light.radius;
  const double cos_light = std::abs(n.dot(wi));
  if (!(cos_light > 0.0)) return 0.0;
  return t * t / (4.0 * kPi * light.radius * light.radius * cos_light);
}

}  // namespace

bool SampleLight(const Light& light, const Eigen::Vector3d& p, double u1, double u2, LightSample* sample) {
  CHECK(sample != nullptr);
  LightSample& s = *sample;
  switch (light.type) {
    case LightType::kDirectional:
      s = LightSample{light.direction, kInf, light.irradiance, 1.0, true};
      return light.irradiance > 0.0;
    case LightType::kPoint: {
      const Eigen::Vector3d d = light.position - p;
      const double dist2 = d.squaredNorm();
      if (!(dist2 > 0.0) || !(light.intensity > 0.0)) return false;
      const double dist = std::sqrt(dist2);
      s = LightSample{d / dist, dist, light.intensity / dist2, 1.0, true};
      return std::isfinite(s.radiance);
    }
    case LightType::kSphere:
      DCHECK_GT(light.radius, 0.0);
      if (!(light.radiance > 0.0)) return false;
      return InsideSphere(light, p) ? SampleSphereArea(light, p, u1, u2, &s)
                                    : SampleSphereCone(light, p, u1, u2, &s);
    case LightType::kEnvironment:
      s = LightSample{UniformSphere(u1, u2), kInf, light.radiance, 1.0 / (4.0 * kPi), false};
      return light.radiance > 0.0;
  }
  LOG(FATAL) << "unknown light type";
  return false;
}

double LightPdf(const Light& light, const Eigen::Vector3d& p, const Eigen::Vector3d& wi) {
  DCHECK_LT(std::abs(wi.norm() - 1.0), 1e-9);
  switch (light.type) {
    case LightType::kDirectional:
    case LightType::kPoint:
      return 0.0;
    case LightType::kSphere:
      return SpherePdf(light, p, wi);
    case LightType::kEnvironment:
      return 1.0 / (4.0 * kPi);
  }
  LOG(FATAL) << "unknown light type";
  return 0.0;
}

double LightRadiance(const Light& light, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double tmax,
                     double* t_hit) {
  DCHECK_LT(std::abs(dir.norm() - 1.0), 1e-9);
  if (t_hit) *t_hit = kInf;
  switch (light.type) {
    case LightType::kDirectional:
    case LightType::kPoint:
      return 0.0;
    case LightType::kSphere: {
      double t0, t1;
      if (!IntersectSphereLine(light.position, light.radius, origin, dir, &t0, &t1)) return 0.0;
      const double t = t0 > 0.0 ? t0 : t1;
      if (!(t > 0.0) || !(t < tmax)) return 0.0;
      if (t_hit) *t_hit = t;
      return light.radiance;
    }
    case LightType::kEnvironment:
      return tmax == kInf ? light.radiance : 0.0;
  }
  LOG(FATAL) << "unknown light type";
  return 0.0;
}

double LightPowerEstimate(const Light& light, const Eigen::Vector3d& center, double radius) {
  switch (light.type) {
    case LightType::kDirectional:
      return light.irradiance;
    case LightType::kPoint:
      return light.intensity / std::max((light.position - center).squaredNorm(), radius * radius);
    case LightType::kSphere: {
      const double dc = (light.position - center).norm();
      if (dc <= light.radius) return 4.0 * kPi * light.radiance;
      return 2.0 * kPi * OneMinusCosThetaMax(light.radius, dc) * light.radiance;
    }
    case LightType::kEnvironment:
      return 4.0 * kPi * light.radiance;
  }
  LOG(FATAL) << "unknown light type";
  return 0.0;
}

namespace {
std::vector<double> PowerWeights(const std::vector<Light>& lights, const Eigen::Vector3d& center, double radius) {
  std::vector<double> weights;
  weights.reserve(lights.size());
  for (const Light& light : lights) weights.push_back(LightPowerEstimate(light, center, radius));
  return weights;
}
}  // namespace

LightSelector::LightSelector(const std::vector<Light>& lights, const Eigen::Vector3d& center, double radius)
    : LightSelector(PowerWeights(lights, center, radius)) {}

LightSelector::LightSelector(const std::vector<double>& weights) {
  CHECK(!weights.empty()) << "a light selector needs at least one light";
  double total = 0.0;
  for (double w : weights) {
    CHECK(std::isfinite(w) && w >= 0.0) << "invalid light weight " << w;
    total += w;
  }
  const int n = static_cast<int>(weights.size());
  pmf_.resize(n);
  for (int i = 0; i < n; ++i) pmf_[i] = total > 0.0 ? weights[i] / total : 1.0 / n;
  cdf_.resize(n);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) cdf_[i] = (sum += pmf_[i]);
  // Exactly 1 at the end (and after the last non-zero entry), so that every
  // u in [0, 1) lands on a light with non-zero probability.
  for (int i = n - 1; i >= 0 && (i == n - 1 || pmf_[i + 1] == 0.0); --i) cdf_[i] = 1.0;
}

int LightSelector::Pick(double u, double* pmf) const {
  DCHECK_GE(u, 0.0);
  int i = static_cast<int>(std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin());
  if (i >= size()) i = size() - 1;  // u >= 1
  while (pmf_[i] == 0.0) --i;       // only reachable for u >= 1: the last non-zero light
  if (pmf) *pmf = pmf_[i];
  return i;
}

}  // namespace hairceres
