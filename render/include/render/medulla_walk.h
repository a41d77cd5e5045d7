// Random walks in the medulla cylinder, as fur-model.md defines them.
//
// A unit-radius cylinder (axis z) with optical radius s (scattering
// coefficient in 1/medulla-radius), no absorption, a 3D Henyey-Greenstein
// phase function of anisotropy g. A photon enters at (x, -sqrt(1-x^2), 0) with
// direction (0, cos t, sin t), z_e = sin t. Free flights -ln(u)/s; a flight
// that reaches the boundary (distance from the xy projection) exits. Tallied
// quantities of an exit direction d: phi_s = atan2(d_x, d_y) in (-pi, pi] (the
// clockwise angle from the entry direction (0, 1), seen from +z), z_s = d_z,
// and the 3D path length inside.
//
// Two estimators:
//  - AnalogMedullaWalk: the plain walk (also returns walks that never collide).
//  - EfficientMedullaWalk: forced first collision plus expected-value
//    (next-event) escape tallies. It returns P = 1 - exp(-s L0), the
//    probability that the walk scatters at all, and reports escapes whose
//    weights are conditional on scattering (the factor P is kept out, so s = 0
//    and x = +-1 are well defined). Without absorption every scattered photon
//    escapes, so the conditional weights of one walk sum to 1 in expectation.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "render/rng.h"

namespace hairceres {

// The project's generator (xoshiro256+ seeded by splitmix64, render/rng.h).
using MedullaRng = Rng;

// Seed of one tabulation node: a hash of (seed, table id, node index), so that
// results do not depend on the number of threads or the order of work.
inline uint64_t MedullaNodeSeed(uint64_t seed, uint64_t table, uint64_t node) {
  uint64_t h = seed;
  uint64_t a = SplitMix64(&h) ^ (table * 0xd1342543de82ef95ULL);
  a = SplitMix64(&a) ^ (node * 0x9e3779b97f4a7c15ULL);
  return SplitMix64(&a);
}

struct MedullaVec3 {
  double x, y, z;
};

struct MedullaEntry {
  double s = 0.0;    // optical radius, >= 0
  double g = 0.0;    // HG anisotropy, |g| < 1
  double x = 0.0;    // entry offset in [-1, 1]
  double z_e = 0.0;  // sin t, |z_e| < 1
};

// Henyey-Greenstein deflections of anisotropy g, constants hoisted out of the
// walk. The cosine comes from the standard inversion (isotropic for
// |g| < 1e-3, where the inversion is 0/0); g > 0 scatters forward.
class HgSampler {
 public:
  explicit HgSampler(double g)
      : isotropic_(std::abs(g) < 1e-3),
        num_(1.0 - g * g),
        den0_(1.0 - g),
        den1_(2.0 * g),
        sum_(1.0 + g * g),
        inv_2g_(isotropic_ ? 0.0 : 1.0 / (2.0 * g)) {}

  double Cos(double u) const {
    if (isotropic_) return 2.0 * u - 1.0;
    const double q = num_ / (den0_ + den1_ * u);
    const double c = (sum_ - q * q) * inv_2g_;
    return c < -1.0 ? -1.0 : (c > 1.0 ? 1.0 : c);
  }

  // A direction deflected from unit d by an HG angle with uniform azimuth. The
  // azimuth's (cos, sin) comes from a rejection-sampled point of the unit disk
  // (no trigonometry).
  MedullaVec3 Sample(const MedullaVec3& d, MedullaRng* rng) const {
    const double c = Cos(rng->Uniform());
    double a, b, r2;
    do {
      a = 2.0 * rng->Uniform() - 1.0;
      b = 2.0 * rng->Uniform() - 1.0;
      r2 = a * a + b * b;
    } while (r2 > 1.0);
    return Deflect(d, c, (a * a - b * b) / r2, 2.0 * a * b / r2);
  }
  // Rotates unit d by the polar angle acos(c) and azimuth (cp, sp) in Duff et
  // al.'s branchless orthonormal frame around d.
  static MedullaVec3 Deflect(const MedullaVec3& d, double c, double cp, double sp) {
    const double sn = std::sqrt(std::max(0.0, 1.0 - c * c));
    const double u = sn * cp, v = sn * sp;
    const double sign = std::copysign(1.0, d.z);
    const double ka = -1.0 / (sign + d.z);
    const double kb = d.x * d.y * ka;
    // e1 = (1 + sign x^2 ka, sign kb, -sign x), e2 = (kb, sign + y^2 ka, -y).
    return {u * (1.0 + sign * d.x * d.x * ka) + v * kb + c * d.x,
            u * sign * kb + v * (sign + d.y * d.y * ka) + c * d.y,
            -u * sign * d.x - v * d.y + c * d.z};
  }

 private:
  bool isotropic_;
  double num_, den0_, den1_, sum_, inv_2g_;
};

namespace medulla_internal {

// 3D distance from p (|p_xy| <= 1, rounding clamped) along unit d to the
// cylinder |p_xy + l d_xy| = 1; +inf if d is parallel to the axis.
inline double DistanceToBoundary(const MedullaVec3& p, const MedullaVec3& d) {
  const double a = d.x * d.x + d.y * d.y;
  if (a <= 0.0) return std::numeric_limits<double>::infinity();
  const double b = p.x * d.x + p.y * d.y;
  const double c = std::min(p.x * p.x + p.y * p.y - 1.0, 0.0);
  const double disc = std::sqrt(std::max(b * b - a * c, 0.0));
  // Two algebraically equal roots; pick the one without cancellation.
  return b <= 0.0 ? (disc - b) / a : -c / (b + disc);
}

inline double EntryChord(double x, double z_e) {
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - z_e * z_e));
  return 2.0 * std::sqrt(std::max(0.0, 1.0 - x * x)) / cos_t;
}

// Optical depth beyond which a collision's expected-value escape is skipped.
inline constexpr double kDeepCollision = 30.0;

// Cap on collisions of one walk: a safety net only (mean collisions ~ 2 s).
inline constexpr int kMaxCollisions = 1 << 22;

}  // namespace medulla_internal

// The tallied exit azimuth of a direction (see the file comment).
inline double MedullaExitAzimuth(const MedullaVec3& d) { return std::atan2(d.x, d.y); }

// The bin of MedullaExitAzimuth(d) among n equal bins [-pi + l 2pi/n, ...),
// l = 0..n-1 (phi = pi falls in bin 0), exactly as binning std::atan2 would:
// a polynomial arctangent (error < 2e-6 rad) decides, unless the angle is
// within 1e-5 rad of a bin edge, where std::atan2 does. About 3x cheaper.
inline int MedullaAzimuthBin(const MedullaVec3& d, int n) {
  const double ax = std::abs(d.x), ay = std::abs(d.y);
  const double hi = std::max(ax, ay), lo = std::min(ax, ay);
  const double bins_per_radian = n / (2.0 * M_PI);
  auto exact = [&]() {
    int l = static_cast<int>(std::floor((std::atan2(d.x, d.y) + M_PI) * bins_per_radian));
    if (l >= n) l -= n;
    return l < 0 ? 0 : l;
  };
  if (!(hi > 0.0)) return exact();
  const double z = lo / hi, z2 = z * z;
  double a = z * (0.99997726 +
                  z2 * (-0.33262347 +
                        z2 * (0.19354346 +
                              z2 * (-0.11643287 + z2 * (0.05265332 + z2 * (-0.01172120))))));
  if (ax > ay) a = 0.5 * M_PI - a;
  if (d.y < 0.0) a = M_PI - a;
  if (d.x < 0.0) a = -a;
  const double u = (a + M_PI) * bins_per_radian;
  const int l = static_cast<int>(std::floor(u));
  const double frac = u - l, margin = 1e-5 * bins_per_radian;
  if (frac < margin || frac > 1.0 - margin || l < 0 || l >= n) return exact();
  return l;
}

struct MedullaAnalogResult {
  bool scattered = false;  // at least one collision
  int collisions = 0;
  MedullaVec3 exit_dir{0, 0, 0};
  double length = 0.0;  // 3D path length inside
};

// One plain walk.
MedullaAnalogResult AnalogMedullaWalk(const MedullaEntry& entry, MedullaRng* rng);

// One expected-value walk. Calls tally(const MedullaVec3& exit_dir, double
// length, double weight) for every escape estimate (weight in (0, 1],
// conditional on scattering); returns P = 1 - exp(-s L0). The tallies of one
// walk have expected total 1; E[sum weight * f] = E[f | scattered] for any f
// of (exit_dir, length).
template <typename Tally>
double EfficientMedullaWalk(const MedullaEntry& entry, MedullaRng* rng, Tally&& tally) {
  using namespace medulla_internal;
  const double s = entry.s;
  const HgSampler hg(entry.g);
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - entry.z_e * entry.z_e));
  MedullaVec3 d{0.0, cos_t, entry.z_e};
  MedullaVec3 p{entry.x, -std::sqrt(std::max(0.0, 1.0 - entry.x * entry.x)), 0.0};
  const double l0 = EntryChord(entry.x, entry.z_e);
  const double sl0 = s * l0;
  const double prob = -std::expm1(-sl0);
  // Forced first collision: the exponential truncated to [0, L0] (uniform in
  // the limit s L0 -> 0, where the inversion below is 0/0).
  const double u0 = rng->Uniform();
  const double l1 = sl0 < 1e-12 ? u0 * l0 : -std::log1p(-u0 * prob) / s;
  p = {p.x + l1 * d.x, p.y + l1 * d.y, p.z + l1 * d.z};
  double length = l1;
  for (int k = 0; k < kMaxCollisions; ++k) {
    // Expected-value escape: an independent direction, weighted by its
    // probability to reach the boundary uncollided. Deep collisions are
    // skipped: any escape path is at least 1 - |p_xy| long, so their weight is
    // below exp(-kDeepCollision) ~ 1e-13 (this saves a quarter of the work at
    // large s).
    if (s * (1.0 - std::sqrt(p.x * p.x + p.y * p.y)) < kDeepCollision) {
      const MedullaVec3 e = hg.Sample(d, rng);
      const double le = DistanceToBoundary(p, e);
      if (le < std::numeric_limits<double>::infinity()) {
        const double w = std::exp(-s * le);
        if (w > 0.0) tally(e, length + le, w);
      }
    }
    // Continue with another direction; a flight past the boundary ends the
    // walk (its escape is already accounted for by the expected value).
    d = hg.Sample(d, rng);
    const double flight = -std::log(rng->Uniform()) / s;  // +inf at s = 0
    const double lb = DistanceToBoundary(p, d);
    if (flight >= lb) break;
    p = {p.x + flight * d.x, p.y + flight * d.y, p.z + flight * d.z};
    length += flight;
  }
  return prob;
}

// A mean with its standard error.
struct MedullaEstimate {
  double value = 0.0;
  double se = 0.0;
};

// Summary statistics of many walks at one entry, for tests and diagnostics.
// fraction: scattered fraction (unconditional); the others are conditional
// means over scattered walks of cos(phi_s), sin(phi_s), path length, z_s.
// never_collided: the fraction of walks with no collision (analog only).
struct MedullaMoments {
  MedullaEstimate fraction, cos_phi, sin_phi, lbar, z_s, never_collided;
};

// If x_uniform, every walk draws x uniformly in [-1, 1] (entry.x is ignored).
MedullaMoments AnalogMedullaMoments(const MedullaEntry& entry, bool x_uniform, int walks,
                                    uint64_t seed);
// Efficient estimator; the fraction is estimated as mean(P * sum of weights)
// (not the closed form) so that it tests the estimator. SEs of conditional
// means by the delta method for a ratio of means.
MedullaMoments EfficientMedullaMoments(const MedullaEntry& entry, bool x_uniform, int walks,
                                       uint64_t seed);

}  // namespace hairceres
