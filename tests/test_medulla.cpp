// Tests of the medulla random walks, the tabulated profiles CN, Lbar, CMz, their
// sampling and their disk cache.
//
// Statistical tolerances. Every comparison of two estimates a, b is
// |a - b| <= k * sqrt(SE_a^2 + SE_b^2), with the standard errors
//  - of a fraction p from N independent walks: sqrt(p (1 - p) / N);
//  - of a mean over n walks: sample standard deviation / sqrt(n);
//  - of a ratio of means sum(y) / sum(a) (conditional means of the efficient
//    estimator): the delta method, sqrt(sum (y - R a)^2) / sum(a);
//  - of a table value at a query q: the tables are linear in the simulated
//    node values, which are independent across seeds. K builds with different
//    seeds give K independent values T_b(q); their mean Tbar(q) is the value of
//    the table built from the averaged node values (same representation), and
//    SE(Tbar)^2 = sample variance of T_b(q) / K (K - 1 degrees of freedom; with
//    K = 6 this part is a small share of the total, so the combined z is close
//    to normal: Welch-Satterthwaite gives > 100 degrees of freedom).
// k = 3 as a rule; where one test makes M ~ 100 such comparisons, it requires
// all within 4 SE (Bonferroni: family-wise false alarm ~1% for M = 100) and at
// most 2 beyond 3 SE (expected 0.0027 M ~ 0.3; P(>= 3) < 0.5%).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "render/bcsdf_math.h"
#include "render/cubic_bspline.h"
#include "render/medulla_profiles.h"
#include "render/medulla_walk.h"

namespace hairceres {
namespace {

// Uniform doubles from a fixed-seed engine (std:: distributions differ across
// standard libraries, the engine does not).
class Uniforms {
 public:
  explicit Uniforms(uint64_t seed) : engine_(seed) {}
  double operator()() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double operator()(double lo, double hi) { return lo + (hi - lo) * (*this)(); }

 private:
  std::mt19937_64 engine_;
};

std::string TestCacheRoot() {
  const char* env = std::getenv("HAIRCERES_CACHE_DIR");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(HAIRCERES_TEST_CACHE_DIR);
}

double CombinedSe(double a, double b) { return std::sqrt(a * a + b * b); }

// ---------------------------------------------------------------------------
// Walks.

TEST(MedullaWalk, NeverCollidedFractionMatchesClosedForm) {
  struct Case {
    double s, x, z_e;
  };
  const Case cases[] = {{0.3, 0.0, 0.0}, {1.0, 0.6, 0.0}, {2.0, -0.3, 0.5}, {0.7, 0.9, -0.8}};
  const int walks = 100000;
  uint64_t seed = 11;
  for (const Case& c : cases) {
    MedullaEntry e;
    e.s = c.s;
    e.g = 0.4;
    e.x = c.x;
    e.z_e = c.z_e;
    const MedullaMoments m = AnalogMedullaMoments(e, false, walks, seed++);
    const double p = std::exp(-2.0 * c.s * std::sqrt(1.0 - c.x * c.x) /
                              std::sqrt(1.0 - c.z_e * c.z_e));
    const double se = std::sqrt(p * (1.0 - p) / walks);  // binomial, exact p
    EXPECT_NEAR(m.never_collided.value, p, 3.0 * se) << "s=" << c.s << " x=" << c.x;
    EXPECT_NEAR(m.fraction.value, 1.0 - p, 3.0 * se);
  }
}

TEST(MedullaWalk, HenyeyGreensteinMeanCosineIsG) {
  for (double g : {-0.9, -0.3, 0.0, 0.0005, 0.5, 0.95}) {
    const HgSampler hg(g);
    MedullaRng rng(3);
    const int n = 200000;
    double sum = 0.0, sum2 = 0.0;
    const MedullaVec3 d{0.36, 0.48, 0.8};
    for (int k = 0; k < n; ++k) {
      const MedullaVec3 e = hg.Sample(d, &rng);
      ASSERT_NEAR(e.x * e.x + e.y * e.y + e.z * e.z, 1.0, 1e-12);
      const double c = e.x * d.x + e.y * d.y + e.z * d.z;
      sum += c;
      sum2 += c * c;
    }
    const double mean = sum / n;
    const double se = std::sqrt((sum2 / n - mean * mean) / n);
    EXPECT_NEAR(mean, std::abs(g) < 1e-3 ? 0.0 : g, 3.0 * se + 1e-12) << "g=" << g;
  }
}

TEST(MedullaWalk, AzimuthBinIsExact) {
  auto reference = [](const MedullaVec3& d, int n) {
    int l = static_cast<int>(std::floor((std::atan2(d.x, d.y) + kPi) * (n / (2.0 * kPi))));
    return l >= n ? l - n : l;
  };
  Uniforms u(12);
  for (int n : {8, 64, 63}) {
    for (int k = 0; k < 200000; ++k) {
      // Random directions, and directions a hair away from bin edges.
      double phi = u(-kPi, kPi);
      if (k % 2 == 1) {
        phi = -kPi + 2.0 * kPi * std::floor(u(0.0, n)) / n + (u() - 0.5) * 1e-9 * (k % 7);
      }
      const double r = u(0.01, 1.0);
      const MedullaVec3 d{r * std::sin(phi), r * std::cos(phi), 0.3};
      ASSERT_EQ(MedullaAzimuthBin(d, n), reference(d, n)) << "phi=" << phi << " n=" << n;
    }
    for (const MedullaVec3& d : {MedullaVec3{0, 0, 1}, MedullaVec3{0, -1, 0}, MedullaVec3{-0.0, -1, 0},
                                 MedullaVec3{1, 0, 0}, MedullaVec3{-1, 0, 0}, MedullaVec3{0, 1, 0}}) {
      EXPECT_EQ(MedullaAzimuthBin(d, n), reference(d, n));
    }
  }
}

TEST(MedullaWalk, EfficientEstimatorMatchesAnalog) {
  struct Case {
    double s, g, x, z_e;
    bool x_uniform;
  };
  const Case cases[] = {{0.2, 0.0, 0.3, 0.0, false},  {1.0, 0.5, -0.4, 0.3, false},
                        {3.0, -0.6, 0.7, 0.0, false}, {6.0, 0.9, 0.1, -0.5, false},
                        {1.5, 0.3, 0.0, 0.6, true}};
  const int walks = 60000;
  int comparisons = 0, beyond3 = 0;
  uint64_t seed = 100;
  for (const Case& c : cases) {
    MedullaEntry e;
    e.s = c.s;
    e.g = c.g;
    e.x = c.x;
    e.z_e = c.z_e;
    const MedullaMoments a = AnalogMedullaMoments(e, c.x_uniform, walks, seed++);
    const MedullaMoments b = EfficientMedullaMoments(e, c.x_uniform, walks, seed++);
    const std::pair<MedullaEstimate, MedullaEstimate> pairs[] = {{a.fraction, b.fraction},
                                                                 {a.cos_phi, b.cos_phi},
                                                                 {a.sin_phi, b.sin_phi},
                                                                 {a.lbar, b.lbar},
                                                                 {a.z_s, b.z_s}};
    const char* names[] = {"fraction", "cos_phi", "sin_phi", "lbar", "z_s"};
    for (int k = 0; k < 5; ++k) {
      const double se = CombinedSe(pairs[k].first.se, pairs[k].second.se);
      ASSERT_GT(se, 0.0);
      const double z = std::abs(pairs[k].first.value - pairs[k].second.value) / se;
      ++comparisons;
      if (z > 3.0) ++beyond3;
      EXPECT_LE(z, 3.0) << names[k] << " s=" << c.s << " g=" << c.g << ": analog "
                        << pairs[k].first.value << " efficient " << pairs[k].second.value;
    }
  }
  EXPECT_EQ(comparisons, 25);
}

TEST(MedullaWalk, EfficientEstimatorAtZeroOpticalRadius) {
  // s = 0: one collision uniform on the chord, then a straight escape.
  MedullaEntry e;
  e.s = 0.0;
  e.g = 0.2;
  e.x = 0.5;
  MedullaRng rng(5);
  for (int j = 0; j < 1000; ++j) {
    int tallies = 0;
    double weight = 0.0;
    const double prob = EfficientMedullaWalk(e, &rng, [&](const MedullaVec3&, double len, double w) {
      ++tallies;
      weight += w;
      EXPECT_TRUE(std::isfinite(len));
    });
    EXPECT_EQ(prob, 0.0);
    EXPECT_EQ(tallies, 1);
    EXPECT_EQ(weight, 1.0);
  }
}

// ---------------------------------------------------------------------------
// Spline helpers.

TEST(MedullaBSpline, InterpolatesWithNaturalEnds) {
  const int n = 7;
  std::vector<double> v(n), c(n + 2);
  for (int k = 0; k < n; ++k) v[k] = std::sin(0.7 * k) + 0.1 * k * k;
  InterpolatingCubicBSplineCoefficients(v.data(), n, 1, c.data(), 1);
  for (int k = 0; k < n; ++k) EXPECT_NEAR(EvalInterpolatingCubicBSpline(c.data(), n, k), v[k], 1e-13);
  EXPECT_NEAR(c[0] - 2.0 * c[1] + c[2], 0.0, 1e-13);
  EXPECT_NEAR(c[n - 1] - 2.0 * c[n] + c[n + 1], 0.0, 1e-13);
  // Linear data is reproduced exactly everywhere.
  for (int k = 0; k < n; ++k) v[k] = 2.0 - 0.5 * k;
  InterpolatingCubicBSplineCoefficients(v.data(), n, 1, c.data(), 1);
  for (double u = 0.0; u <= n - 1; u += 0.37) {
    EXPECT_NEAR(EvalInterpolatingCubicBSpline(c.data(), n, u), 2.0 - 0.5 * u, 1e-13);
  }
}

TEST(MedullaBSpline, CardinalSamplerInvertsCdf) {
  double mass = 0.0;
  for (int k = 0; k < 4000; ++k) {
    const double x = -2.0 + 4.0 * (k + 0.5) / 4000;
    mass += CardinalCubicBSpline(x) * 4.0 / 4000;
  }
  EXPECT_NEAR(mass, 1.0, 1e-6);
  for (double u = 0.0; u <= 1.0; u += 1.0 / 64) {
    const double x = SampleCardinalCubicBSpline(u);
    EXPECT_NEAR(CardinalCubicBSplineCdf(x), u, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Tables. A small range and grid keep the builds ~1 s.

MedullaRange TestRange() {
  MedullaRange r;
  r.s_cn_max = 4.0;
  r.s_cm_max = 3.0;
  r.ze_max = 0.6;
  r.g_lo = -0.3;
  r.g_hi = 0.6;
  return r;
}

MedullaSettings TestSettings(uint64_t seed) {
  MedullaSettings st;
  st.walks_per_node = 8000;
  st.cm_walks_per_node = 8000;
  st.seed = seed;
  st.n_s_cn = 8;
  st.n_psi = 13;
  // CMz interpolates in s and g locally (Catmull-Rom, error O(h^3)): with 5 g
  // nodes its bias here (~1 %) was comparable to the comparisons' SE (mean
  // z^2 1.6, 2 beyond 3 SE); with 8, mean z^2 1.3, max |z| 3.0 (the first
  // representation, natural splines, had 1.27 and 2.5 with 5).
  st.n_g = 8;
  st.n_s_cm = 7;
  st.n_ze = 7;
  return st;
}

// K independent builds (seeds 1..K), once per process.
constexpr int kBuilds = 6;
const MedullaProfiles& TestTable(int which) {
  static const std::vector<MedullaProfiles> tables = [] {
    std::vector<MedullaProfiles> t;
    for (int b = 0; b < kBuilds; ++b) t.push_back(MedullaProfiles::Build(TestSettings(b + 1), TestRange()));
    return t;
  }();
  return tables.at(which);
}

// Mean over the K builds table(0..K-1) of a table functional and its
// standard error.
template <typename Tables, typename Fn>
MedullaEstimate OverBuildsOf(Tables table, Fn fn) {
  double sum = 0.0, sum2 = 0.0;
  for (int b = 0; b < kBuilds; ++b) {
    const double v = fn(table(b));
    sum += v;
    sum2 += v * v;
  }
  MedullaEstimate e;
  e.value = sum / kBuilds;
  const double var = std::max(0.0, (sum2 - kBuilds * e.value * e.value) / (kBuilds - 1));
  e.se = std::sqrt(var / kBuilds);
  return e;
}
template <typename Fn>
MedullaEstimate OverBuilds(Fn fn) {
  return OverBuildsOf(TestTable, fn);
}

// The brief's weak case of the first CMz representation: g -> 0.95, small s,
// |z_e| -> 0.9, where the exit z_s has a narrow forward peak at z_e. The
// default z_e grid (range 0.99, 15 nodes), few s nodes; every node is centred
// (h = +1). K builds as for TestTable.
MedullaRange PeakedRange() {
  MedullaRange r;
  r.s_cn_max = 1.0;
  r.s_cm_max = 1.0;
  r.ze_max = 0.99;
  r.g_lo = 0.8;
  r.g_hi = 0.95;
  return r;
}

MedullaSettings PeakedSettings(uint64_t seed) {
  MedullaSettings st;
  st.seed = seed;
  st.walks_per_node = 100;  // CN: not used here
  st.n_s_cn = 2;
  st.n_psi = 3;
  st.n_phi = 8;
  st.cm_walks_per_node = 20000;
  st.n_s_cm = 4;
  st.n_g = 3;
  return st;
}

const MedullaProfiles& PeakedTable(int which) {
  static const std::vector<MedullaProfiles> tables = [] {
    std::vector<MedullaProfiles> t;
    for (int b = 0; b < kBuilds; ++b) {
      t.push_back(MedullaProfiles::Build(PeakedSettings(b + 1), PeakedRange()));
    }
    return t;
  }();
  return tables.at(which);
}

// A coarse table over the whole g range whose nodes use all three exit
// coordinates (h = -1, 0, +1), for the exactness tests (mass, symmetry, Jet);
// few walks.
MedullaRange WideRange() {
  MedullaRange r;
  r.s_cn_max = 2.0;
  r.s_cm_max = 3.0;
  r.ze_max = 0.99;
  r.g_lo = -0.9;
  r.g_hi = 0.95;
  return r;
}

const MedullaProfiles& WideTable() {
  static const MedullaProfiles table = [] {
    MedullaSettings st;
    st.walks_per_node = 100;
    st.n_s_cn = 3;
    st.n_psi = 5;
    st.n_phi = 8;
    st.cm_walks_per_node = 3000;
    st.n_s_cm = 5;
    st.n_g = 5;
    st.n_ze = 9;
    return MedullaProfiles::Build(st, WideRange());
  }();
  return table;
}

// Points where a function is integrated exactly by 2-point Gauss-Legendre per
// piece: [lo, hi] split at the knots lo_knot + k * step.
std::vector<std::pair<double, double>> GaussPoints(double lo, double hi, double first_knot,
                                                   double step) {
  std::vector<double> cuts{lo};
  for (double k = std::ceil((lo - first_knot) / step); first_knot + k * step < hi; k += 1.0) {
    const double x = first_knot + k * step;
    if (x > lo) cuts.push_back(x);
  }
  cuts.push_back(hi);
  std::vector<std::pair<double, double>> pts;
  const double r = 1.0 / std::sqrt(3.0);
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double m = 0.5 * (cuts[k] + cuts[k + 1]), h = 0.5 * (cuts[k + 1] - cuts[k]);
    pts.push_back({m - r * h, h});
    pts.push_back({m + r * h, h});
  }
  return pts;
}

// Integral of CN over [a, b] (exact: the spline is cubic between bin centres).
double IntegrateCN(const MedullaProfiles& p, double s, double psi, double g, double a, double b) {
  const double dphi = 2.0 * kPi / p.settings().n_phi;
  const auto pts = GaussPoints(a, b, -kPi + 0.5 * dphi, dphi);
  std::vector<double> phi, cn(pts.size());
  for (const auto& q : pts) phi.push_back(q.first);
  p.EvalCN(s, psi, g, phi.data(), static_cast<int>(phi.size()), cn.data(),
           static_cast<double*>(nullptr));
  double sum = 0.0;
  for (size_t k = 0; k < pts.size(); ++k) sum += pts[k].second * cn[k];
  return sum;
}

double IntegratePdfPhi(const MedullaProfiles& p, double s, double psi, double g, double a,
                       double b) {
  const double dphi = 2.0 * kPi / p.settings().n_phi;
  double sum = 0.0;
  for (const auto& q : GaussPoints(a, b, -kPi + 0.5 * dphi, dphi)) {
    sum += q.second * p.PdfPhi(s, psi, g, q.first);
  }
  return sum;
}

// Integral of CMz over [a, b]: 8-point Gauss-Legendre on the pieces between
// the knots (u bin centres) of every node in the blend, mapped to z_s, and 32
// equal z_s pieces. A node's profile is a cubic in its u there, times the
// Jacobian du/dz_s: exact for u = z_s; for a Moebius u a rational function
// whose pole (z_s = 1 / a) is far from every piece relative to its width once
// the long pieces that the compressed far side of a centre a -> +-1 maps to
// are split (error ~1e-14).
double IntegrateCMz(const MedullaProfiles& p, double s, double z_e, double g, double a,
                    double b) {
  const int nz = p.settings().n_zs;
  const double du = 2.0 / nz;
  std::vector<double> cuts{a, b};
  for (const MedullaProfiles::CMzBlendTerm& term : p.CMzBlend(s, z_e, g)) {
    for (int m = 0; m < nz; ++m) {
      const double u = -1.0 + (m + 0.5) * du;
      const double z = (u + term.centre) / (1.0 + term.centre * u);
      if (z > a && z < b) cuts.push_back(z);
    }
  }
  for (int k = 1; k < 32; ++k) {
    const double z = -1.0 + k / 16.0;
    if (z > a && z < b) cuts.push_back(z);
  }
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  static const double kX[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                               0.9602898564975363};
  static const double kW[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                               0.1012285362903763};
  double sum = 0.0;
  for (size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double m = 0.5 * (cuts[k] + cuts[k + 1]), h = 0.5 * (cuts[k + 1] - cuts[k]);
    for (int q = 0; q < 4; ++q) {
      sum += h * kW[q] * (p.EvalCMz(s, z_e, g, m - h * kX[q]) + p.EvalCMz(s, z_e, g, m + h * kX[q]));
    }
  }
  return sum;
}

// Counts comparisons as described in the file comment.
struct ZTally {
  int count = 0, beyond3 = 0;
  double sum_z2 = 0.0, max_z = 0.0;
  void Add(double diff, double se, const std::string& what) {
    ASSERT_GT(se, 0.0) << what;
    const double z = std::abs(diff) / se;
    ++count;
    if (z > 3.0) ++beyond3;
    sum_z2 += z * z;
    max_z = std::max(max_z, z);
    EXPECT_LE(z, 4.0) << what << ": diff " << diff << " se " << se;
  }
  void Check() {
    EXPECT_LE(beyond3, 2) << "of " << count << " comparisons beyond 3 SE";
    // A summary for the log: mean z^2 should be near 1 (it is ~1 +- 0.15 for
    // ~100 comparisons if the SEs are right).
    std::printf("%d comparisons: mean z^2 %.3f, max |z| %.2f, %d beyond 3 SE\n", count,
                sum_z2 / count, max_z, beyond3);
  }
};

constexpr int kSectors = 8;

// Mass in [a, b] of the unit-mass cubic B-spline centred at c, knot spacing h.
double BSplineMass(double c, double h, double a, double b) {
  return CardinalCubicBSplineCdf((b - c) / h) - CardinalCubicBSplineCdf((a - c) / h);
}

// The fresh simulations are passed through the tables' own representation in
// the tallied variable (a histogram whose bins become B-splines, periodic in
// phi, evenly reflected at z_s = +-1), so that the comparisons test the
// tabulation and its interpolation, not the smoothing of quasi-interpolation
// (a deliberate part of the representation, of order bin width^2 times the
// density's second derivative). overlap[l][k] = share of bin l's B-spline mass
// that falls in sector k.
std::vector<std::array<double, kSectors>> PhiSectorOverlaps(int n_phi) {
  const double dphi = 2.0 * kPi / n_phi;
  std::vector<std::array<double, kSectors>> o(n_phi);
  for (int l = 0; l < n_phi; ++l)
    for (int k = 0; k < kSectors; ++k) {
      const double a = -kPi + 2.0 * kPi * k / kSectors, b = a + 2.0 * kPi / kSectors;
      const double c = -kPi + (l + 0.5) * dphi;
      o[l][k] = BSplineMass(c, dphi, a, b) + BSplineMass(c - 2.0 * kPi, dphi, a, b) +
                BSplineMass(c + 2.0 * kPi, dphi, a, b);
    }
  return o;
}

// CMz at a query is a blend of node profiles, each a histogram over its own
// exit coordinate u = (z_s - a) / (1 - a z_s) whose bins become B-splines
// (reflected evenly at u = +-1). An exit z_s of a fresh walk is passed through
// the same representation: its expected share of table mass in z_s sector k
// is sum over the blend of weight * (mass of its u bin's B-spline in the
// sector's u interval).
class ZSectorModel {
 public:
  ZSectorModel(const MedullaProfiles& t, double s, double z_e, double g,
               const std::array<double, kSectors + 1>& edges)
      : blend_(t.CMzBlend(s, z_e, g)), nz_(t.settings().n_zs) {
    const double du = 2.0 / nz_;
    for (const MedullaProfiles::CMzBlendTerm& term : blend_) {
      const double a = term.centre;
      std::vector<std::array<double, kSectors>> o(nz_);
      for (int m = 0; m < nz_; ++m)
        for (int k = 0; k < kSectors; ++k) {
          const double lo = (edges[k] - a) / (1.0 - a * edges[k]);
          const double hi = (edges[k + 1] - a) / (1.0 - a * edges[k + 1]);
          const double c = -1.0 + (m + 0.5) * du;
          o[m][k] = BSplineMass(c, du, lo, hi) + BSplineMass(-2.0 - c, du, lo, hi) +
                    BSplineMass(2.0 - c, du, lo, hi);
        }
      overlaps_.push_back(std::move(o));
    }
  }
  std::array<double, kSectors> Shares(double z) const {
    std::array<double, kSectors> y{};
    for (size_t t = 0; t < blend_.size(); ++t) {
      const double a = blend_[t].centre;
      const double u = (z - a) / (1.0 - a * z);
      const int m = std::min(nz_ - 1, std::max(0, static_cast<int>((u + 1.0) * 0.5 * nz_)));
      for (int k = 0; k < kSectors; ++k) y[k] += blend_[t].weight * overlaps_[t][m][k];
    }
    return y;
  }

 private:
  std::vector<MedullaProfiles::CMzBlendTerm> blend_;
  int nz_;
  std::vector<std::vector<std::array<double, kSectors>>> overlaps_;
};

std::array<double, kSectors + 1> EqualZSectors() {
  std::array<double, kSectors + 1> e;
  for (int k = 0; k <= kSectors; ++k) e[k] = -1.0 + 2.0 * k / kSectors;
  return e;
}

// Mean and standard error of per-walk values y_j (zero for walks not counted).
struct MeanSe {
  double sum = 0.0, sum2 = 0.0;
  void Add(double y) {
    sum += y;
    sum2 += y * y;
  }
  double Mean(int n) const { return sum / n; }
  double Se(int n) const {
    const double m = sum / n;
    return std::sqrt(std::max(0.0, sum2 / n - m * m) / n);
  }
};

TEST(MedullaProfiles, CNAndLbarMatchFreshAnalogSimulation) {
  const MedullaProfiles& t1 = TestTable(0);
  const auto overlaps = PhiSectorOverlaps(t1.settings().n_phi);
  // Queries: psi kept 0.3 away from +-pi/2, where the profiles vary fastest.
  const double psi_margin = 0.3;
  Uniforms u(77);
  const int walks = 200000;
  ZTally tally;
  for (int q = 0; q < 8; ++q) {
    const double s = u(0.05, TestRange().s_cn_max);
    const double psi = u(-kPi / 2 + psi_margin, kPi / 2 - psi_margin);
    const double g = u(TestRange().g_lo, TestRange().g_hi);

    // Fresh analog walks.
    MedullaRng rng(1000 + q);
    MedullaEntry e;
    e.s = s;
    e.g = g;
    e.x = std::sin(psi);
    const int nb = t1.settings().n_phi;
    int scattered = 0;
    std::array<MeanSe, kSectors> mass{};
    double len = 0.0, len2 = 0.0;
    for (int j = 0; j < walks; ++j) {
      const MedullaAnalogResult r = AnalogMedullaWalk(e, &rng);
      if (!r.scattered) {
        for (MeanSe& m : mass) m.Add(0.0);
        continue;
      }
      ++scattered;
      len += r.length;
      len2 += r.length * r.length;
      const double phi = MedullaExitAzimuth(r.exit_dir);
      const int l = std::min(nb - 1, static_cast<int>((phi + kPi) / (2.0 * kPi) * nb));
      for (int k = 0; k < kSectors; ++k) mass[k].Add(overlaps[l][k]);
    }
    ASSERT_GT(scattered, 100);
    const std::string at = "s=" + std::to_string(s) + " psi=" + std::to_string(psi) +
                           " g=" + std::to_string(g);

    // F: closed form in the tables, binomial SE for the fresh one.
    const double f = t1.EvalFraction(s, psi, g);
    const double f_fresh = static_cast<double>(scattered) / walks;
    tally.Add(f - f_fresh, std::sqrt(f_fresh * (1.0 - f_fresh) / walks), "F " + at);

    // Lbar.
    const double l_fresh = len / scattered;
    const double l_se = std::sqrt((len2 / scattered - l_fresh * l_fresh) / scattered);
    const MedullaEstimate l_table = OverBuilds([&](const MedullaProfiles& t) {
      double phi0 = 0.0, cn0, lbar;
      t.EvalCN(s, psi, g, &phi0, 1, &cn0, &lbar);
      return lbar;
    });
    tally.Add(l_table.value - l_fresh, CombinedSe(l_se, l_table.se), "Lbar " + at);

    // Sector masses of CN (unconditional).
    for (int k = 0; k < kSectors; ++k) {
      const double a = -kPi + 2.0 * kPi * k / kSectors;
      const MedullaEstimate m_table = OverBuilds([&](const MedullaProfiles& t) {
        return IntegrateCN(t, s, psi, g, a, a + 2.0 * kPi / kSectors);
      });
      tally.Add(m_table.value - mass[k].Mean(walks), CombinedSe(mass[k].Se(walks), m_table.se),
                "CN sector " + std::to_string(k) + " " + at);
    }
  }
  tally.Check();
}

// Sector masses of CMz at (s, z_e, g) over the K builds table(b) against
// fresh analog walks passed through the same representation.
template <typename Tables>
void CompareCMzWithFreshWalks(Tables table, double s, double z_e, double g,
                              const std::array<double, kSectors + 1>& edges, int walks,
                              uint64_t seed, ZTally* tally) {
  const ZSectorModel model(table(0), s, z_e, g, edges);
  MedullaRng rng(seed);
  MedullaEntry e;
  e.s = s;
  e.g = g;
  e.z_e = z_e;
  int scattered = 0;
  std::array<MeanSe, kSectors> mass{};
  for (int j = 0; j < walks; ++j) {
    e.x = 2.0 * rng.Uniform() - 1.0;
    const MedullaAnalogResult r = AnalogMedullaWalk(e, &rng);
    if (!r.scattered) continue;
    ++scattered;
    const std::array<double, kSectors> y = model.Shares(r.exit_dir.z);
    for (int k = 0; k < kSectors; ++k) mass[k].Add(y[k]);
  }
  ASSERT_GT(scattered, 1000);
  const std::string at =
      "s=" + std::to_string(s) + " z_e=" + std::to_string(z_e) + " g=" + std::to_string(g);
  for (int k = 0; k < kSectors; ++k) {
    const MedullaEstimate m_table = OverBuildsOf(table, [&](const MedullaProfiles& t) {
      return IntegrateCMz(t, s, z_e, g, edges[k], edges[k + 1]);
    });
    // Conditional on scattering: the mean over the scattered walks.
    tally->Add(m_table.value - mass[k].Mean(scattered),
               CombinedSe(mass[k].Se(scattered), m_table.se),
               "CMz sector [" + std::to_string(edges[k]) + ", " + std::to_string(edges[k + 1]) +
                   "] " + at + ": table " + std::to_string(m_table.value) + " fresh " +
                   std::to_string(mass[k].Mean(scattered)));
  }
}

TEST(MedullaProfiles, CMzMatchesFreshAnalogSimulation) {
  Uniforms u(78);
  ZTally tally;
  for (int q = 0; q < 8; ++q) {
    const double s = u(0.05, TestRange().s_cm_max);
    const double z_e = u(-TestRange().ze_max, TestRange().ze_max);
    const double g = u(TestRange().g_lo, TestRange().g_hi);
    CompareCMzWithFreshWalks(TestTable, s, z_e, g, EqualZSectors(), 200000, 2000 + q, &tally);
  }
  tally.Check();
}

// g = 0.95, small s, |z_e| = 0.9: the forward peak (width ~0.03 in z_s) lies
// between z_e nodes. Over a fixed z_s grid (the first representation: uniform
// z_e nodes, z_s bins), interpolation in z_e split it into two peaks at the
// neighbouring nodes |z_e| = 0.85 and 0.99: this test then failed in all 16
// sectors, e.g. [0.9, 0.935] table 0.117 vs fresh 0.203 (-42 %, 177 SE),
// [0.7, 0.83] 0.250 vs 0.155 (+62 %). The sectors are narrow around the peak.
// The remaining bias (~5 % of the small far-side mass [-1, 0], <~1 % near the
// peak) is below the tolerance: over five other seed sets mean z^2 was
// 0.5-2.1, max |z| 3.3, at most 1 beyond 3 SE.
TEST(MedullaProfiles, CMzFollowsTheForwardPeakAtHighAnisotropy) {
  ASSERT_EQ(MedullaProfiles::CMzCentreStrength(0.3, 0.95), 1.0);
  ZTally tally;
  uint64_t seed = 2100;
  for (const double z_e : {0.9, -0.9}) {
    std::array<double, kSectors + 1> edges = {-1.0, 0.0, 0.7, 0.83, 0.865, 0.9, 0.935, 0.97, 1.0};
    if (z_e < 0.0) {
      std::reverse(edges.begin(), edges.end());
      for (double& x : edges) x = -x;
    }
    CompareCMzWithFreshWalks(PeakedTable, 0.3, z_e, 0.95, edges, 200000, seed++, &tally);
  }
  tally.Check();
}

TEST(MedullaProfiles, ProfilesIntegrateToTheirScatteredFraction) {
  const MedullaProfiles& t = TestTable(0);
  Uniforms u(79);
  for (int q = 0; q < 20; ++q) {
    // Also outside the range (clamped) and at the tangent.
    const double s = u(0.0, 1.2 * t.range().s_cn_max);
    const double psi = q == 0 ? kPi / 2 : u(-kPi / 2, kPi / 2);
    const double g = u(t.range().g_lo - 0.1, t.range().g_hi);
    const double f = t.EvalFraction(s, psi, g);
    EXPECT_NEAR(f, 1.0 - std::exp(-2.0 * s * std::cos(psi)), 1e-14);
    EXPECT_NEAR(IntegrateCN(t, s, psi, g, -kPi, kPi), f, 1e-12);
    EXPECT_NEAR(IntegratePdfPhi(t, s, psi, g, -kPi, kPi), 1.0, 1e-12);
    const double z_e = u(-t.range().ze_max, t.range().ze_max);
    EXPECT_NEAR(IntegrateCMz(t, u(0.0, t.range().s_cm_max), z_e, g, -1.0, 1.0), 1.0, 1e-12);
  }
}

// Every node profile has mass 1 in its own coordinate, so CMz integrates to 1
// over z_s whatever the blend of coordinates.
TEST(MedullaProfiles, CMzIntegratesToOneWithEveryExitCoordinate) {
  const MedullaProfiles& t = WideTable();
  std::set<double> strengths;
  const std::vector<double> s_nodes = t.Nodes(MedullaAxis::kSCM), g_nodes = t.Nodes(MedullaAxis::kG);
  for (double s : s_nodes)
    for (double g : g_nodes) strengths.insert(MedullaProfiles::CMzCentreStrength(s, g));
  EXPECT_EQ(strengths, (std::set<double>{-1.0, 0.0, 1.0}));
  Uniforms u(85);
  for (int q = 0; q < 40; ++q) {
    // Also outside the range (clamped) and at the ends of z_e.
    const double s = u(0.0, 1.1 * t.range().s_cm_max);
    const double g = u(t.range().g_lo - 0.05, t.range().g_hi + 0.03);
    const double z_e = q < 4 ? (q % 2 ? 1.0 : -1.0) * t.range().ze_max * (q < 2 ? 1.0 : 1.01)
                             : u(-t.range().ze_max, t.range().ze_max);
    EXPECT_NEAR(IntegrateCMz(t, s, z_e, g, -1.0, 1.0), 1.0, 1e-12)
        << "s=" << s << " z_e=" << z_e << " g=" << g;
  }
  // The peaked tables too (one exit coordinate, h = +1, but |a| up to 0.99).
  for (int q = 0; q < 10; ++q) {
    const double z_e = u(-0.99, 0.99), s = u(0.0, 1.0), g = u(0.8, 0.95);
    EXPECT_NEAR(IntegrateCMz(PeakedTable(0), s, z_e, g, -1.0, 1.0), 1.0, 1e-12);
  }
}

TEST(MedullaProfiles, SymmetryInPsiAndZe) {
  const MedullaProfiles& t = TestTable(0);
  Uniforms u(80);
  for (int q = 0; q < 50; ++q) {
    const double s = u(0.0, t.range().s_cn_max), psi = u(-kPi / 2, kPi / 2);
    const double g = u(t.range().g_lo, t.range().g_hi), phi = u(-kPi, kPi);
    double a, b, la, lb;
    const double mphi = -phi;
    t.EvalCN(s, psi, g, &phi, 1, &a, &la);
    t.EvalCN(s, -psi, g, &mphi, 1, &b, &lb);
    EXPECT_NEAR(a, b, 1e-12 * std::max(1.0, std::abs(a)));
    EXPECT_NEAR(la, lb, 1e-12 * std::max(1.0, std::abs(la)));
    const double z_e = u(-t.range().ze_max, t.range().ze_max), z_s = u(-1.0, 1.0);
    const double sc = u(0.0, t.range().s_cm_max);
    const double c1 = t.EvalCMz(sc, z_e, g, z_s), c2 = t.EvalCMz(sc, -z_e, g, -z_s);
    EXPECT_NEAR(c1, c2, 1e-12 * std::max(1.0, std::abs(c1)));
  }
  // With every exit coordinate (centres a = h z_e flip sign with z_e).
  const MedullaProfiles& w = WideTable();
  for (int q = 0; q < 100; ++q) {
    const double s = u(0.0, w.range().s_cm_max), g = u(w.range().g_lo, w.range().g_hi);
    const double z_e = u(-w.range().ze_max, w.range().ze_max), z_s = u(-1.0, 1.0);
    const double c1 = w.EvalCMz(s, z_e, g, z_s), c2 = w.EvalCMz(s, -z_e, g, -z_s);
    EXPECT_NEAR(c1, c2, 1e-12 * std::max(1.0, std::abs(c1))) << "s=" << s << " z_e=" << z_e;
  }
}

TEST(MedullaProfiles, AreNonNegativeAtNodes) {
  const MedullaProfiles& t = TestTable(0);
  for (double s : t.Nodes(MedullaAxis::kSCN))
    for (double psi : t.Nodes(MedullaAxis::kPsi))
      for (double g : t.Nodes(MedullaAxis::kG))
        for (double phi = -kPi; phi < kPi; phi += 0.05) {
          double cn;
          t.EvalCN(s, psi, g, &phi, 1, &cn, static_cast<double*>(nullptr));
          EXPECT_GE(cn, -1e-15);
        }
}

using Jet4 = ceres::Jet<double, 4>;

// Jet derivatives vs central differences; h relative to each axis' scale.
TEST(MedullaProfiles, JetDerivativesMatchCentralDifferences) {
  const MedullaProfiles& t = TestTable(0);
  const MedullaRange& r = t.range();
  Uniforms u(81);
  auto check = [](const Jet4& jet, const std::array<double, 4>& fd, const std::string& what) {
    for (int k = 0; k < 4; ++k) {
      const double scale = std::max(std::abs(jet.v[k]), std::abs(jet.a));
      EXPECT_NEAR(jet.v[k], fd[k], 1e-6 * scale + 1e-12) << what << " d/dx" << k;
    }
  };
  for (int q = 0; q < 20; ++q) {
    // Inside the range, so that no clamp is crossed by the differences.
    const double x[4] = {u(0.02, 0.98 * r.s_cn_max), u(-1.5, 1.5), u(r.g_lo + 0.01, r.g_hi - 0.01),
                         u(-kPi, kPi)};
    const double h[4] = {1e-6, 1e-6, 1e-6, 1e-6};
    const Jet4 s(x[0], 0), psi(x[1], 1), g(x[2], 2), phi(x[3], 3);
    Jet4 cn, lbar;
    t.EvalCN(s, psi, g, &phi, 1, &cn, &lbar);
    const Jet4 frac = t.EvalFraction(s, psi, g);
    std::array<double, 4> fd_cn{}, fd_lbar{}, fd_frac{};
    for (int k = 0; k < 4; ++k) {
      double xp[4], xm[4];
      std::copy(x, x + 4, xp);
      std::copy(x, x + 4, xm);
      xp[k] += h[k];
      xm[k] -= h[k];
      double cp, cm, lp, lm;
      t.EvalCN(xp[0], xp[1], xp[2], &xp[3], 1, &cp, &lp);
      t.EvalCN(xm[0], xm[1], xm[2], &xm[3], 1, &cm, &lm);
      fd_cn[k] = (cp - cm) / (2 * h[k]);
      fd_lbar[k] = (lp - lm) / (2 * h[k]);
      fd_frac[k] = (t.EvalFraction(xp[0], xp[1], xp[2]) - t.EvalFraction(xm[0], xm[1], xm[2])) /
                   (2 * h[k]);
    }
    check(cn, fd_cn, "CN");
    check(lbar, fd_lbar, "Lbar");
    check(frac, fd_frac, "F");
    EXPECT_EQ(cn.a, [&] {
      double v;
      t.EvalCN(x[0], x[1], x[2], &x[3], 1, &v, static_cast<double*>(nullptr));
      return v;
    }());

    const double y[4] = {u(0.02, 0.98 * r.s_cm_max), u(-0.98 * r.ze_max, 0.98 * r.ze_max),
                         x[2], u(-0.99, 0.99)};
    const Jet4 cmz = t.EvalCMz(Jet4(y[0], 0), Jet4(y[1], 1), Jet4(y[2], 2), Jet4(y[3], 3));
    std::array<double, 4> fd_cmz{};
    for (int k = 0; k < 4; ++k) {
      double yp[4], ym[4];
      std::copy(y, y + 4, yp);
      std::copy(y, y + 4, ym);
      yp[k] += h[k];
      ym[k] -= h[k];
      fd_cmz[k] = (t.EvalCMz(yp[0], yp[1], yp[2], yp[3]) - t.EvalCMz(ym[0], ym[1], ym[2], ym[3])) /
                  (2 * h[k]);
    }
    check(cmz, fd_cmz, "CMz");
  }
  // CMz with every exit coordinate (the chain rule through u(z_s; a(z_e)) and
  // its Jacobian), also near |z_e| = 0.99 and |z_s| -> 1.
  const MedullaProfiles& w = WideTable();
  const MedullaRange& wr = w.range();
  for (int q = 0; q < 60; ++q) {
    const double y[4] = {u(0.02, 0.98 * wr.s_cm_max), u(-0.995 * wr.ze_max, 0.995 * wr.ze_max),
                         u(wr.g_lo + 0.01, wr.g_hi - 0.01), u(-0.995, 0.995)};
    const Jet4 cmz = w.EvalCMz(Jet4(y[0], 0), Jet4(y[1], 1), Jet4(y[2], 2), Jet4(y[3], 3));
    EXPECT_EQ(cmz.a, w.EvalCMz(y[0], y[1], y[2], y[3]));
    std::array<double, 4> fd{};
    for (int k = 0; k < 4; ++k) {
      double yp[4], ym[4];
      std::copy(y, y + 4, yp);
      std::copy(y, y + 4, ym);
      yp[k] += 1e-7;
      ym[k] -= 1e-7;
      fd[k] = (w.EvalCMz(yp[0], yp[1], yp[2], yp[3]) - w.EvalCMz(ym[0], ym[1], ym[2], ym[3])) / 2e-7;
    }
    check(cmz, fd, "CMz (all coordinates) at s=" + std::to_string(y[0]) + " z_e=" +
                       std::to_string(y[1]) + " g=" + std::to_string(y[2]) + " z_s=" +
                       std::to_string(y[3]));
  }
}

TEST(MedullaProfiles, BuildDoesNotDependOnThreads) {
  MedullaSettings st = TestSettings(5);
  st.walks_per_node = 200;
  st.cm_walks_per_node = 200;
  st.num_threads = 1;
  const MedullaProfiles a = MedullaProfiles::Build(st, TestRange());
  st.num_threads = 3;
  const MedullaProfiles b = MedullaProfiles::Build(st, TestRange());
  Uniforms u(82);
  for (int q = 0; q < 20; ++q) {
    const double s = u(0.0, 4.0), psi = u(-1.5, 1.5), g = u(-0.3, 0.6), phi = u(-kPi, kPi);
    double ca, cb, la, lb;
    a.EvalCN(s, psi, g, &phi, 1, &ca, &la);
    b.EvalCN(s, psi, g, &phi, 1, &cb, &lb);
    EXPECT_EQ(ca, cb);
    EXPECT_EQ(la, lb);
    EXPECT_EQ(a.EvalCMz(s, 0.3 * psi, g, 0.5 * phi / kPi), b.EvalCMz(s, 0.3 * psi, g, 0.5 * phi / kPi));
  }
}

TEST(MedullaProfiles, DefaultRangeFollowsTheSpecBounds) {
  const MedullaRange r = DefaultMedullaRange();
  const double cos_t = std::sqrt(1.0 - 1.0 / (1.01 * 1.01));
  EXPECT_NEAR(r.s_cn_max, 20.0 * (1.0 - 1e-4) / cos_t, 1e-9);
  EXPECT_NEAR(r.s_cn_max, 142.47, 0.01);
  EXPECT_NEAR(r.s_cm_max, 20.0 * (1.0 - 1e-4), 1e-12);
  EXPECT_NEAR(r.ze_max, 1.0 / 1.01, 1e-15);
  EXPECT_EQ(r.g_lo, -0.9);
  EXPECT_EQ(r.g_hi, 0.95);
}

// ---------------------------------------------------------------------------
// Sampling.

TEST(MedullaSampling, SamplePhiFollowsPdfPhi) {
  const MedullaProfiles& t = TestTable(0);
  struct Case {
    double s, psi, g;
  };
  const Case cases[] = {{0.1, 0.2, 0.6}, {1.3, -1.1, 0.1}, {3.9, 0.7, -0.3}};
  Uniforms u(83);
  const int n = 200000, nb = 64;
  for (const Case& c : cases) {
    std::vector<double> counts(nb, 0.0);
    for (int k = 0; k < n; ++k) {
      double pdf;
      const double phi = t.SamplePhi(c.s, c.psi, c.g, u(), u(), &pdf);
      ASSERT_GE(phi, -kPi);
      ASSERT_LT(phi, kPi);
      if (k < 200) {
        EXPECT_NEAR(pdf, t.PdfPhi(c.s, c.psi, c.g, phi), 1e-12 * pdf);
      }
      counts[std::min(nb - 1, static_cast<int>((phi + kPi) / (2.0 * kPi) * nb))] += 1.0;
    }
    // Pearson chi-square over the bins, 63 degrees of freedom: mean 63, sd
    // sqrt(126) = 11.2; the bound 63 + 4 sd = 108 has a false alarm ~1e-4.
    double chi2 = 0.0;
    for (int l = 0; l < nb; ++l) {
      const double a = -kPi + 2.0 * kPi * l / nb;
      const double expected = n * IntegratePdfPhi(t, c.s, c.psi, c.g, a, a + 2.0 * kPi / nb);
      ASSERT_GT(expected, 5.0);
      chi2 += (counts[l] - expected) * (counts[l] - expected) / expected;
    }
    EXPECT_LT(chi2, 63.0 + 4.0 * std::sqrt(2.0 * 63.0)) << "s=" << c.s << " psi=" << c.psi;
    EXPECT_NEAR(IntegratePdfPhi(t, c.s, c.psi, c.g, -kPi, kPi), 1.0, 1e-12);
  }
}

// ---------------------------------------------------------------------------
// Cache.

class MedullaCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = TestCacheRoot() + "/medulla_cache_test_" + std::to_string(::getpid());
    std::filesystem::remove_all(dir_);
    settings_ = TestSettings(9);
    settings_.walks_per_node = 100;
    settings_.cm_walks_per_node = 100;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  static void ExpectIdentical(const MedullaProfiles& a, const MedullaProfiles& b) {
    Uniforms u(84);
    for (int q = 0; q < 50; ++q) {
      const double s = u(0.0, 4.0), psi = u(-1.6, 1.6), g = u(-0.4, 0.7);
      const double phi[3] = {u(-kPi, kPi), u(-kPi, kPi), u(-kPi, kPi)};
      double ca[3], cb[3], la, lb;
      a.EvalCN(s, psi, g, phi, 3, ca, &la);
      b.EvalCN(s, psi, g, phi, 3, cb, &lb);
      EXPECT_EQ(std::memcmp(ca, cb, sizeof(ca)), 0);
      EXPECT_EQ(std::memcmp(&la, &lb, sizeof(la)), 0);
      const double za = a.EvalCMz(s, 0.3 * psi, g, phi[0] / kPi);
      const double zb = b.EvalCMz(s, 0.3 * psi, g, phi[0] / kPi);
      EXPECT_EQ(std::memcmp(&za, &zb, sizeof(za)), 0);
      EXPECT_EQ(a.PdfPhi(s, psi, g, phi[1]), b.PdfPhi(s, psi, g, phi[1]));
    }
  }

  std::string dir_;
  MedullaSettings settings_;
};

TEST_F(MedullaCache, SaveAndLoadAreBitIdentical) {
  const auto built = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
  const std::string path = MedullaProfiles::CachePath(settings_, TestRange(), dir_);
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(std::filesystem::file_size(path) > built->bytes(), true);
  std::string error;
  const auto loaded = MedullaProfiles::Load(path, settings_, TestRange(), &error);
  ASSERT_NE(loaded, nullptr) << error;
  ExpectIdentical(*built, *loaded);
  EXPECT_EQ(loaded->build_seconds(), built->build_seconds());
  const auto again = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
  ExpectIdentical(*built, *again);
  EXPECT_EQ(again->build_seconds(), built->build_seconds());  // loaded, not rebuilt
  // No temporary files are left behind.
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST_F(MedullaCache, OtherSettingsOrRangeUseAnotherFileAndAreRejected) {
  const auto built = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
  const std::string path = MedullaProfiles::CachePath(settings_, TestRange(), dir_);
  MedullaSettings other = settings_;
  other.seed += 1;
  EXPECT_NE(MedullaProfiles::CachePath(other, TestRange(), dir_), path);
  MedullaRange other_range = TestRange();
  other_range.g_hi = 0.7;
  EXPECT_NE(MedullaProfiles::CachePath(settings_, other_range, dir_), path);
  MedullaSettings threads = settings_;
  threads.num_threads = 7;  // not part of the result
  EXPECT_EQ(MedullaProfiles::CachePath(threads, TestRange(), dir_), path);
  std::string error;
  EXPECT_EQ(MedullaProfiles::Load(path, other, TestRange(), &error), nullptr);
  EXPECT_FALSE(error.empty());
  EXPECT_EQ(MedullaProfiles::Load(path, settings_, other_range, &error), nullptr);
}

TEST_F(MedullaCache, TruncatedOrCorruptFileIsRebuilt) {
  const auto built = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
  const std::string path = MedullaProfiles::CachePath(settings_, TestRange(), dir_);
  const auto size = std::filesystem::file_size(path);
  for (const auto new_size : {size / 2, decltype(size){20}, decltype(size){0}}) {
    std::filesystem::resize_file(path, new_size);
    std::string error;
    EXPECT_EQ(MedullaProfiles::Load(path, settings_, TestRange(), &error), nullptr);
    const auto rebuilt = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
    ExpectIdentical(*built, *rebuilt);  // the build is deterministic
    EXPECT_EQ(std::filesystem::file_size(path), size);  // and was cached again
  }
  // One flipped byte in the tables fails the checksum.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    const char c = 0x5a;
    f.write(&c, 1);
  }
  std::string error;
  EXPECT_EQ(MedullaProfiles::Load(path, settings_, TestRange(), &error), nullptr);
  EXPECT_NE(error.find("checksum"), std::string::npos) << error;
  const auto rebuilt = MedullaProfiles::LoadOrBuild(settings_, TestRange(), dir_);
  ExpectIdentical(*built, *rebuilt);
}

TEST(MedullaCacheDir, FollowsTheEnvironment) {
  const char* old = std::getenv("HAIRCERES_CACHE_DIR");
  const std::string saved = old != nullptr ? old : "";
  setenv("HAIRCERES_CACHE_DIR", "/tmp/hairceres_medulla_env_test", 1);
  EXPECT_EQ(MedullaProfiles::DefaultCacheDir(), "/tmp/hairceres_medulla_env_test");
  unsetenv("HAIRCERES_CACHE_DIR");
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  if (xdg != nullptr && *xdg != '\0') {
    EXPECT_EQ(MedullaProfiles::DefaultCacheDir(), std::string(xdg) + "/hairceres");
  } else if (home != nullptr && *home != '\0') {
    EXPECT_EQ(MedullaProfiles::DefaultCacheDir(), std::string(home) + "/.cache/hairceres");
  }
  if (old != nullptr) setenv("HAIRCERES_CACHE_DIR", saved.c_str(), 1);
}

}  // namespace
}  // namespace hairceres
