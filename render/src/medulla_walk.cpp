#include "render/medulla_walk.h"

#include <cmath>

#include "glog/logging.h"

namespace hairceres {

MedullaAnalogResult AnalogMedullaWalk(const MedullaEntry& entry, MedullaRng* rng) {
  using namespace medulla_internal;
  const double cos_t = std::sqrt(std::max(0.0, 1.0 - entry.z_e * entry.z_e));
  MedullaVec3 d{0.0, cos_t, entry.z_e};
  MedullaVec3 p{entry.x, -std::sqrt(std::max(0.0, 1.0 - entry.x * entry.x)), 0.0};
  const HgSampler hg(entry.g);
  MedullaAnalogResult result;
  for (int k = 0; k < kMaxCollisions; ++k) {
    const double flight = -std::log(rng->Uniform()) / entry.s;  // +inf at s = 0
    const double lb = DistanceToBoundary(p, d);
    if (flight >= lb) {
      result.length += lb;
      break;
    }
    p = {p.x + flight * d.x, p.y + flight * d.y, p.z + flight * d.z};
    result.length += flight;
    ++result.collisions;
    d = hg.Sample(d, rng);
  }
  result.scattered = result.collisions > 0;
  result.exit_dir = d;
  return result;
}

namespace {

// Sums for a ratio of means R = sum(y) / sum(a) over walks (a = scattered
// mass of a walk, y = a * f), and its delta-method standard error
// SE(R)^2 = sum (y - R a)^2 / (sum a)^2.
struct RatioSums {
  double y = 0, yy = 0, ay = 0;
  void Add(double a, double yv) {
    y += yv;
    yy += yv * yv;
    ay += a * yv;
  }
  MedullaEstimate Ratio(double sa, double saa) const {
    MedullaEstimate e;
    if (sa <= 0.0) return e;
    e.value = y / sa;
    const double var = std::max(0.0, yy - 2.0 * e.value * ay + e.value * e.value * saa);
    e.se = std::sqrt(var) / sa;
    return e;
  }
};

struct MomentSums {
  double n = 0, sa = 0, saa = 0, never = 0;
  RatioSums cos_phi, sin_phi, lbar, z_s;

  // One walk: its scattered mass a and the mass-weighted sums of f.
  void AddWalk(double a, double y_cos, double y_sin, double y_len, double y_z) {
    n += 1;
    sa += a;
    saa += a * a;
    cos_phi.Add(a, y_cos);
    sin_phi.Add(a, y_sin);
    lbar.Add(a, y_len);
    z_s.Add(a, y_z);
  }
  static MedullaEstimate Mean(double s1, double s2, double n) {
    MedullaEstimate e;
    e.value = s1 / n;
    e.se = std::sqrt(std::max(0.0, s2 / n - e.value * e.value) / n);
    return e;
  }
  MedullaMoments Finish() const {
    MedullaMoments m;
    m.fraction = Mean(sa, saa, n);
    m.never_collided = Mean(never, never, n);
    m.cos_phi = cos_phi.Ratio(sa, saa);
    m.sin_phi = sin_phi.Ratio(sa, saa);
    m.lbar = lbar.Ratio(sa, saa);
    m.z_s = z_s.Ratio(sa, saa);
    return m;
  }
};

MedullaEntry EntryForWalk(const MedullaEntry& entry, bool x_uniform, MedullaRng* rng) {
  MedullaEntry e = entry;
  if (x_uniform) e.x = 2.0 * rng->Uniform() - 1.0;
  return e;
}

// cos and sin of phi_s = atan2(d_x, d_y) without trigonometry.
void AzimuthCosSin(const MedullaVec3& d, double* c, double* s) {
  const double r = std::hypot(d.x, d.y);
  *c = r > 0.0 ? d.y / r : 1.0;
  *s = r > 0.0 ? d.x / r : 0.0;
}

}  // namespace

MedullaMoments AnalogMedullaMoments(const MedullaEntry& entry, bool x_uniform, int walks,
                                    uint64_t seed) {
  CHECK_GT(walks, 0);
  MedullaRng rng(seed);
  MomentSums sums;
  for (int j = 0; j < walks; ++j) {
    const MedullaAnalogResult r = AnalogMedullaWalk(EntryForWalk(entry, x_uniform, &rng), &rng);
    if (!r.scattered) {
      sums.never += 1;
      sums.AddWalk(0, 0, 0, 0, 0);
      continue;
    }
    double c, s;
    AzimuthCosSin(r.exit_dir, &c, &s);
    sums.AddWalk(1.0, c, s, r.length, r.exit_dir.z);
  }
  return sums.Finish();
}

MedullaMoments EfficientMedullaMoments(const MedullaEntry& entry, bool x_uniform, int walks,
                                       uint64_t seed) {
  CHECK_GT(walks, 0);
  MedullaRng rng(seed);
  MomentSums sums;
  for (int j = 0; j < walks; ++j) {
    double w_sum = 0, y_cos = 0, y_sin = 0, y_len = 0, y_z = 0;
    const double prob = EfficientMedullaWalk(
        EntryForWalk(entry, x_uniform, &rng), &rng,
        [&](const MedullaVec3& d, double length, double w) {
          double c, s;
          AzimuthCosSin(d, &c, &s);
          w_sum += w;
          y_cos += w * c;
          y_sin += w * s;
          y_len += w * length;
          y_z += w * d.z;
        });
    sums.AddWalk(prob * w_sum, prob * y_cos, prob * y_sin, prob * y_len, prob * y_z);
  }
  return sums.Finish();
}

}  // namespace hairceres
