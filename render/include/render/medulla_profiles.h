// The medulla profiles of fur-model.md, tabulated once from the random walks of
// medulla_walk.h and represented by tensor-product uniform cubic splines (CN
// and Lbar: B-splines, C2 in every argument; CMz: C2 in z_e and z_s, C1 in s
// and g, see below):
//
//   CN(s, psi, g, phi_s) = F(s, psi) * p(phi_s | s, psi, g)   (entry t = 0)
//   Lbar(s, psi, g)      mean path length of scattered walks (medulla radii)
//   CMz(s, z_e, g, z_s)  density per unit z_s of the exit z-component, x
//                        uniform, normalised to 1 over scattered walks
//
// with x = sin(psi) the entry offset. F, the scattered fraction, is known in
// closed form: without absorption every photon that collides once eventually
// leaves, so F = 1 - exp(-2 s cos(psi)) exactly. EvalFraction returns it, and
// the tables hold the conditional density p (each node's histogram normalised
// by its own total weight, a ratio estimator whose mass is exactly 1). Hence
// integral CN dphi = F exactly at every (s, psi, g), not only at nodes, and the
// tangent psi -> +-pi/2 (F -> 0 over a width ~1/(2s)) costs no resolution.
//
// Coordinates (node k of an n-node axis at local coordinate u = k):
//   s:   w = log(1 + s), uniform on [0, log(1 + s_cn_max)] for CN and Lbar;
//        w = log(1 + s / 0.5), uniform on [0, log(1 + s_cm_max / 0.5)] for CMz
//        (denser near s = 0, where CMz changes fastest near |z_e| -> 1);
//   psi: uniform on [-pi/2, pi/2], odd n (psi = 0 is a node);
//   z_e: atanh(z_e) + 1.5 z_e uniform on [-ze_max, ze_max], odd n (spacing
//        0.24 near 0, 0.02 at 0.99: the effective optical radius
//        s / sqrt(1 - z_e^2) of the entry chord grows without bound there);
//   g:   atanh(g) uniform on [atanh(g_lo), atanh(g_hi)]; one node if g_lo == g_hi;
//   phi: n_phi periodic bins, centres -pi + (l + 0.5) dphi;
//   u:   (CMz) n_zs bins on [-1, 1], centres -1 + (m + 0.5) du, of the exit
//        coordinate u = (z_s - a) / (1 - a z_s) of each node (below).
// CN, Lbar: s, psi, g are interpolated (natural end conditions); phi is
// quasi-interpolated: the control points are the histogram densities, so the
// spline preserves mass exactly and is >= 0 at the nodes of the other axes.
//
// CMz. A narrow peak of z_s that moves with z_e (forward, z_s ~ z_e, for
// g -> 1 and small s; backward, z_s ~ -z_e, for g -> -1) cannot be
// interpolated in z_e over a fixed z_s grid: between nodes the peak doubles.
// Each (s, g) node is therefore tabulated over its own exit coordinate
//   u = (z_s - a) / (1 - a z_s),  a = h z_e,  h in {-1, 0, +1},
// a Moebius map of [-1, 1] onto itself that sends the peak z_s = h z_e to
// u = 0 (h = 0: u = z_s, no peak to follow). h is set per node from its
// (s, g) (CMzCentreStrength): +1 if g >= 0.75 and s (1 - g) <= 0.25 (the
// forward peak of single small-angle scattering survives while the transport
// optical radius is small), -1 if g <= -0.75 and (g <= -0.85 or
// s (1 + g) <= 0.5) (the peak of photons backscattered at their first
// collision persists at any s when g -> -1), else 0. The Moebius map
// compresses the far side of [-1, 1] when |a| -> 1, which costs accuracy for
// broad profiles: hence the choice per node, by measurement. A node's profile
// P(u; z_e) is a cubic B-spline in (z_e, u): interpolating in z_e, quasi-
// interpolating in u (control points = the histogram densities per unit u,
// reflected evenly at u = +-1), and CMz of the node is P(u(z_s)) du/dz_s with
// the Jacobian du/dz_s = (1 - a^2) / (1 - a z_s)^2 applied analytically. The
// nodes are combined in s and g by local cubic (Catmull-Rom) interpolation of
// these densities (C1; quadratic extrapolation at the ends), so that each node
// keeps its own coordinate (a B-spline prefilter would mix coordinates).
// Mass: every node profile integrates to exactly 1 over u in [-1, 1] (the
// reflection is exact for the quasi-interpolant and the z_e weights sum to 1),
// hence over z_s in [-1, 1] (u is a bijection), and the s and g weights sum to
// 1: integral CMz dz_s = 1 at every (s, z_e, g).
//
// Between nodes the interpolating axes may overshoot: a CN or CMz value may
// then be slightly negative and is returned as is (the caller clamps). Queries are clamped into
// the range (zero derivative outside); only F, being exact, is not clamped in
// s. T is double or ceres::Jet<double, N>: the lookups contract doubles and
// assemble the Jet by the chain rule from the basis weights' derivatives (no
// allocation; the (s, psi, g) weights are shared by all azimuths and Lbar).
// Note the quasi-interpolation smooths:
// the phi profile is the histogram convolved with a cubic B-spline, an extra
// spread of sd = dphi / sqrt(3) (0.057 rad for 64 bins); CMz likewise in u
// (du = 1/16, i.e. dz_s = du (1 - z_e^2) near the peak of a centred node).
//
// Symmetries built in exactly: CN(s, -psi, g, phi) = CN(s, psi, g, -phi) and
// CMz(s, -z_e, g, z_s) = CMz(s, z_e, g, -z_s) (only psi >= 0, z_e >= 0 are
// simulated; the psi = 0 and z_e = 0 slices are symmetrised).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <array>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "ceres/jet.h"
#include "glog/logging.h"
#include "render/cancel.h"
#include "render/cubic_bspline.h"

namespace hairceres {

// The defaults were chosen by measurement: table noise dominates the error
// budget, and the grid sizes keep the interpolation error below it except
// within ~0.25 rad of the medulla's tangent at large s and g -> 0.95, which a
// uniform psi grid cannot follow. CMz's noise is a large part of its error,
// hence cm_walks_per_node = 4 walks_per_node (a CMz walk costs
// 1 + (pi / 2) s / sqrt(1 - z_e^2) collisions, the entry chord's optical
// length). Build time, size and accuracy: docs/model.md and
// docs/experiments/2026-12-14-medulla-profiles.md.
struct MedullaSettings {
  // Expected-value walks at a node with s = 0; a node expecting c collisions
  // per walk (c = 1 + 2 s cos(psi) for CN) gets walks_per_node / sqrt(c).
  int walks_per_node = 14000;
  uint64_t seed = 20240611;
  int n_s_cn = 12;            // CN / Lbar: s nodes
  int n_psi = 21;             // odd
  int n_g = 10;               // shared by CN and CMz; ignored (1) if g_lo == g_hi
  int n_phi = 64;             // phi bins, even
  int n_s_cm = 12;            // CMz: s nodes
  // CMz: walks at a node with s = 0 (scaled by 1 / sqrt(cost) like CN).
  int cm_walks_per_node = 56000;
  int n_ze = 15;              // odd
  int n_zs = 32;              // CMz exit-coordinate (u) bins, even
  int version = 1;            // bump to invalidate caches
  int num_threads = 0;        // 0: hardware_concurrency. Not part of the result.
};

struct MedullaRange {
  double s_cn_max = 0.0;  // max projected optical radius sigma_m_s' kappa
  double s_cm_max = 0.0;  // max optical radius sigma_m_s kappa
  double ze_max = 0.0;    // max |sin t| (internal), <= 1 / 1.01
  double g_lo = 0.0, g_hi = 0.0;
};

// From the spec's bounds: kappa <= 1 - 1e-4, sigma_m_s <= 20, eta >= 1.01,
// g in [-0.9, 0.95]. s_cn_max = 20 kappa_max / cos(t_max) with
// sin(t_max) = 1 / 1.01 (about 142.5), s_cm_max = 20 kappa_max.
MedullaRange DefaultMedullaRange();

enum class MedullaAxis { kSCN, kPsi, kG, kSCM, kZe };

class MedullaProfiles;

// The phi_s distribution of the CN spline at one (s, psi, g), contracted once
// so that sampling and the pdfs of both scattered lobes at a fibre vertex
// share it (the contraction is the costly part).
class MedullaPhiDistribution {
 public:
  static constexpr int kMaxBins = 128;
  // phi in [-pi, pi) by (u1, u2) and its pdf (may be null).
  double Sample(double u1, double u2, double* pdf) const;
  double Pdf(double phi) const;

 private:
  friend class MedullaProfiles;
  const MedullaProfiles* profiles_ = nullptr;
  std::array<double, kMaxBins> c_{};  // clamped control values c_l^+
  double sum_ = 0.0;
};

// Immutable after Build or Load; all const methods are thread-safe.
class MedullaProfiles {
 public:
  // Simulates and fits all tables (multi-threaded; deterministic for given
  // settings, whatever the thread count). Logs its start and time. Polls
  // `cancelled` before each table node and throws Interruption once it
  // returns true.
  static MedullaProfiles Build(const MedullaSettings& settings, const MedullaRange& range,
                               const CancelCheck& cancelled = CancelCheck());
  // Loads the tables from the cache, or builds and caches them. A missing,
  // corrupt or mismatching file is rebuilt (a glog warning for the last two).
  // cache_dir "" means DefaultCacheDir(); if that is "" too, nothing is cached.
  // A cancelled build (Interruption) caches nothing.
  static std::shared_ptr<const MedullaProfiles> LoadOrBuild(const MedullaSettings& settings,
                                                            const MedullaRange& range,
                                                            std::string cache_dir = "",
                                                            const CancelCheck& cancelled = CancelCheck());
  // $HAIRCERES_CACHE_DIR, else $XDG_CACHE_HOME/hairceres, else
  // $HOME/.cache/hairceres, else "".
  static std::string DefaultCacheDir();
  // The cache file for these settings and range in cache_dir (the name hashes
  // settings, range and the file format version).
  static std::string CachePath(const MedullaSettings& settings, const MedullaRange& range,
                               const std::string& cache_dir);
  // Atomic write (temporary name + rename). False, with a warning, on failure.
  bool Save(const std::string& path) const;
  // nullptr (and *error set) if the file is missing, truncated, corrupt or
  // made for other settings or range.
  static std::unique_ptr<MedullaProfiles> Load(const std::string& path,
                                               const MedullaSettings& settings,
                                               const MedullaRange& range, std::string* error);

  // CN at n_phi azimuths sharing (s, psi, g), and optionally Lbar (lbar_out may
  // be null). T is double or ceres::Jet<double, N>.
  template <typename T>
  void EvalCN(const T& s, const T& psi, const T& g, const T* phi, int n_phi, T* cn_out,
              T* lbar_out) const;
  template <typename T>
  T EvalCMz(const T& s, const T& z_e, const T& g, const T& z_s) const;

  // The same lookups in two stages, for many queries that share arguments: a
  // slice holds the basis weights of the shared axes. CN at a fibre vertex
  // (s, psi, g) for all its azimuths; CMz at the parameters (s, g) for all
  // (z_e, z_s). EvalCN and EvalCMz above are these two stages in one.
  template <typename T>
  class CNSlice;
  template <typename T>
  class CMzSlice;
  template <typename T>
  void PrepareCN(const T& s, const T& psi, const T& g, CNSlice<T>* slice) const;
  template <typename T>
  void EvalCN(const CNSlice<T>& slice, const T* phi, int n_phi, T* cn_out) const;
  template <typename T>
  T EvalLbar(const CNSlice<T>& slice) const;
  template <typename T>
  CMzSlice<T> PrepareCMz(const T& s, const T& g) const;
  template <typename T>
  T EvalCMz(const CMzSlice<T>& slice, const T& z_e, const T& z_s) const;
  // CMz at (s, z_e, g) is sum_k weight_k P_k(u_k(z_s)) du_k/dz_s: the
  // contributing (s, g) nodes with their weights (summing to 1) and centres
  // a_k = h_k z_e (z_e clamped into the range), u_k = (z_s - a_k) / (1 - a_k z_s).
  // For tests and tools (e.g. to pass a fresh simulation through the same
  // representation).
  struct CMzBlendTerm {
    double weight = 0.0, centre = 0.0;
  };
  std::vector<CMzBlendTerm> CMzBlend(double s, double z_e, double g) const;
  // The centre strength h in {-1, 0, 1} of the CMz node at (s, g) (the
  // rule in the file comment; s, g need not be nodes).
  static double CMzCentreStrength(double s, double g);
  // F = 1 - exp(-2 s cos(psi)) = integral of CN over phi (g does not matter).
  template <typename T>
  T EvalFraction(const T& s, const T& psi, const T& g) const;

  // Samples phi_s from the CN spline at fixed (s, psi, g): the periodic
  // control values c_l at (s, psi, g), clamped to c_l^+ >= 0, pick l with
  // probability c_l^+ / sum c^+ (by u1), then phi from the cardinal cubic
  // B-spline centred at bin l (by u2, inverting its CDF). Returns phi in
  // [-pi, pi) and *pdf (may be null) = PdfPhi(s, psi, g, phi).
  double SamplePhi(double s, double psi, double g, double u1, double u2, double* pdf) const;
  // pdf(phi) = sum_l c_l^+ B((phi - phi_l) / dphi) / (dphi sum c^+), which
  // equals CN / F wherever no control value was clamped.
  double PdfPhi(double s, double psi, double g, double phi) const;
  MedullaPhiDistribution PhiDistribution(double s, double psi, double g) const;

  const MedullaSettings& settings() const { return settings_; }
  const MedullaRange& range() const { return range_; }
  double build_seconds() const { return build_seconds_; }
  size_t bytes() const { return (cn_.size() + lbar_.size() + cm_.size()) * sizeof(double); }

  // The node values of an axis, and a value's local coordinate u on it (node k
  // at u = k, not clamped). For tests and tools.
  std::vector<double> Nodes(MedullaAxis axis) const;
  double Coordinate(MedullaAxis axis, double x) const;

 private:
  // The four (or, for a one-node g axis, one) weights of one axis at a query,
  // and their derivatives with respect to the query variable.
  struct AxisWeights {
    int base = 0;   // index of the first weight: a coefficient (ghost-first
                    // storage) for InterpolatingWeights, a node for LocalCubicWeights
    int count = 4;  // 4 (LocalCubicWeights: 2-4), or 1 for a constant axis
    double w[4] = {1, 0, 0, 0};
    double dw[4] = {0, 0, 0, 0};
  };
  // One term of the (s, psi|z_e, g) contraction: a row offset and its weight
  // with the weight's three partial derivatives (set only with derivatives).
  // Not initialised by default: arrays of 64 are filled per query.
  struct Term {
    int row;
    double w, ws, wp, wg;
  };

  // The map from a query variable x to the local coordinate u of its axis:
  // u = (f(x) - offset) * scale with f = x, log1p(log_scale x), atanh(x) or
  // atanh(x) + linear_weight x; x is clamped into [lo, hi] (zero derivative
  // outside).
  struct AxisMap {
    enum Kind { kLinear, kLog1p, kAtanh, kAtanhLinear };
    Kind kind = kLinear;
    int n = 1;
    double lo = 0, hi = 0, offset = 0, scale = 0;
    double linear_weight = 0;  // kAtanhLinear: f = atanh(x) + linear_weight * x
    double log_scale = 1;      // kLog1p: f = log1p(log_scale * x)
    // f(x) and f'(x).
    void Apply(double x, double* f, double* df) const {
      switch (kind) {
        default:
        case kLinear:
          *f = x;
          *df = 1.0;
          break;
        case kLog1p:
          *f = std::log1p(x * log_scale);
          *df = log_scale / (1.0 + x * log_scale);
          break;
        case kAtanh:
          *f = std::atanh(x);
          *df = 1.0 / (1.0 - x * x);
          break;
        case kAtanhLinear:
          *f = std::atanh(x) + linear_weight * x;
          *df = 1.0 / (1.0 - x * x) + linear_weight;
          break;
      }
    }
  };

  MedullaProfiles() = default;
  void AllocateTables();  // also sets up the axis maps
  int NumG() const { return range_.g_lo == range_.g_hi ? 1 : settings_.n_g; }
  int StrideG() const { return NumG() == 1 ? 1 : NumG() + 2; }
  // Where x falls on axis m (n >= 2): the grid interval, the position t in it
  // and d(grid coordinate)/dx, zero outside [lo, hi] where x is clamped.
  struct AxisLocation {
    int interval;
    double t, chain;
  };
  static inline AxisLocation Locate(const AxisMap& m, double x);
  inline AxisWeights InterpolatingWeights(const AxisMap& m, double x) const;
  // Local cubic (Catmull-Rom) interpolation of node values, C1, weights on the
  // nodes themselves (quadratic extrapolation at the ends folded in).
  inline AxisWeights LocalCubicWeights(const AxisMap& m, double x) const;
  // Combined weights of three axes; rows index tables of shape
  // [.][n1][n2]. Returns the number of terms (<= 64).
  static inline int Contract3(const AxisWeights& a0, const AxisWeights& a1,
                              const AxisWeights& a2, int n1, int n2, bool with_derivatives,
                              Term* terms);
  // The terms of CN's (s, psi, g) contraction (64, or 16 for a one-node g axis).
  inline int CNTerms(double s, double psi, double g, bool with_derivatives, Term* terms) const;
  // The 4 phi control points at phi: their indices l (wrapped into [0, n_phi)),
  // the storage index in a cn_ row of the first (rows hold two periodic ghosts
  // each side: l at l + 2, so the 4 are contiguous), their weights and slopes.
  inline void PeriodicPhiWeights(double phi, int idx[4], int* first, double w[4],
                                 double dw[4]) const;
  int CNRowStride() const { return settings_.n_phi + 4; }
  // The n_phi control values at (s, psi, g), clamped to >= 0; returns their sum.
  double PhiControls(double s, double psi, double g, double* c) const;
  double PdfFromControls(const double* c, double sum, double phi) const;
  friend class MedullaPhiDistribution;

  template <typename T>
  static T Compose(double value, const double* partials, const T* const* args, int n);
  template <typename T>
  static T Clamp(const T& x, double lo, double hi);

  MedullaSettings settings_;
  MedullaRange range_;
  AxisMap axes_[5];  // indexed by MedullaAxis
  double build_seconds_ = 0.0;
  // Spline coefficients, ghost points included, last index fastest:
  std::vector<double> cn_;    // [n_s_cn + 2][n_psi + 2][gc][n_phi + 4]
  std::vector<double> lbar_;  // [n_s_cn + 2][n_psi + 2][gc]
  std::vector<double> cm_;    // [n_s_cm][n_ze + 2][ng][n_zs + 4]
  // gc = n_g + 2, or 1 if the g axis is constant; ng = NumG().
  std::vector<double> cm_centre_;  // [n_s_cm][ng]: centre strength h per node
};

template <typename T>
class MedullaProfiles::CNSlice {
 public:
  // F = EvalFraction(s, psi, g).
  const T& fraction() const { return fraction_; }

 private:
  friend class MedullaProfiles;
  T s_, psi_, g_, fraction_;
  int n_terms_ = 0;
  Term terms_[64];
};

template <typename T>
class MedullaProfiles::CMzSlice {
 private:
  friend class MedullaProfiles;
  // A contributing (s, g) node: its offset in cm_ (at z_e coefficient 0, u
  // storage 0), its centre strength as an index 0, 1, 2 for h = -1, 0, 1, its
  // weight and the weight's derivatives in s and g.
  struct Node {
    size_t offset;
    int centre;
    double w, ws, wg;
  };
  T s_, g_;
  int n_nodes_ = 0;
  Node nodes_[16];
  bool has_centre_[3] = {false, false, false};
};

// ---------------------------------------------------------------------------
// Templated lookups.

template <typename T>
T MedullaProfiles::Compose(double value, const double* partials, const T* const* args, int n) {
  static_assert(std::is_same<T, double>::value || IsJet<T>::value,
                "T must be double or ceres::Jet<double, N>");
  if constexpr (IsJet<T>::value) {
    T r(value);
    for (int k = 0; k < n; ++k) r.v += partials[k] * args[k]->v;
    return r;
  } else {
    return value;
  }
}

template <typename T>
T MedullaProfiles::Clamp(const T& x, double lo, double hi) {
  const double a = ScalarPart(x);
  if (a < lo) return T(lo);
  if (a > hi) return T(hi);
  return x;
}

MedullaProfiles::AxisLocation MedullaProfiles::Locate(const AxisMap& m, double x) {
  const bool inside = x >= m.lo && x <= m.hi;  // false for NaN
  const double xc = x > m.lo ? (x < m.hi ? x : m.hi) : m.lo;
  double f, df;
  m.Apply(xc, &f, &df);
  AxisLocation at;
  bool in_grid;
  at.interval = LocateCubicBSplineInterval((f - m.offset) * m.scale, m.n, &at.t, &in_grid);
  at.chain = inside ? df * m.scale : 0.0;
  return at;
}

MedullaProfiles::AxisWeights MedullaProfiles::InterpolatingWeights(const AxisMap& m,
                                                                   double x) const {
  AxisWeights aw;
  if (m.n == 1) {
    aw.count = 1;
    return aw;
  }
  const AxisLocation at = Locate(m, x);
  aw.base = at.interval;
  CubicBSplineWeights(at.t, aw.w);
  CubicBSplineDerivativeWeights(at.t, aw.dw);
  for (double& d : aw.dw) d *= at.chain;
  return aw;
}

MedullaProfiles::AxisWeights MedullaProfiles::LocalCubicWeights(const AxisMap& m,
                                                                 double x) const {
  AxisWeights aw;
  if (m.n == 1) {
    aw.count = 1;
    return aw;
  }
  const AxisLocation at = Locate(m, x);
  const int i = at.interval;
  const double t = at.t;
  // Catmull-Rom weights of the virtual nodes i - 1 .. i + 2 and their slopes.
  const double t2 = t * t, t3 = t2 * t;
  double cw[4] = {0.5 * (-t3 + 2.0 * t2 - t), 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
                  0.5 * (-3.0 * t3 + 4.0 * t2 + t), 0.5 * (t3 - t2)};
  double cd[4] = {0.5 * (-3.0 * t2 + 4.0 * t - 1.0), 0.5 * (9.0 * t2 - 10.0 * t),
                  0.5 * (-9.0 * t2 + 8.0 * t + 1.0), 0.5 * (3.0 * t2 - 2.0 * t)};
  const int n = m.n;
  aw.base = i > 0 ? i - 1 : 0;
  const int last = i + 2 < n - 1 ? i + 2 : n - 1;
  aw.count = last - aw.base + 1;
  for (int k = 0; k < 4; ++k) aw.w[k] = aw.dw[k] = 0.0;
  // Virtual nodes beyond the ends by quadratic extrapolation (n >= 3):
  // [-1] = 3 [0] - 3 [1] + [2], [n] = 3 [n-1] - 3 [n-2] + [n-3], so that the
  // end intervals are exact for quadratics like the inner ones; linear
  // ([-1] = 2 [0] - [1]) for n = 2.
  static constexpr double kQuad[3] = {3.0, -3.0, 1.0}, kLin[3] = {2.0, -1.0, 0.0};
  const double* ext = n >= 3 ? kQuad : kLin;
  for (int k = 0; k < 4; ++k) {
    const int node = i - 1 + k;
    if (node < 0 || node > n - 1) {
      const int end = node < 0 ? 0 : n - 1, step = node < 0 ? 1 : -1;
      for (int e = 0; e < (n >= 3 ? 3 : 2); ++e) {
        aw.w[end + e * step - aw.base] += ext[e] * cw[k];
        aw.dw[end + e * step - aw.base] += ext[e] * cd[k];
      }
    } else {
      aw.w[node - aw.base] += cw[k];
      aw.dw[node - aw.base] += cd[k];
    }
  }
  for (double& d : aw.dw) d *= at.chain;
  return aw;
}

int MedullaProfiles::Contract3(const AxisWeights& a0, const AxisWeights& a1,
                               const AxisWeights& a2, int n1, int n2, bool with_derivatives,
                               Term* terms) {
  int m = 0;
  for (int i = 0; i < a0.count; ++i) {
    for (int j = 0; j < a1.count; ++j) {
      const double w01 = a0.w[i] * a1.w[j];
      const int row01 = ((a0.base + i) * n1 + (a1.base + j)) * n2;
      for (int k = 0; k < a2.count; ++k) {
        Term& t = terms[m++];
        t.row = row01 + a2.base + k;
        t.w = w01 * a2.w[k];
        if (with_derivatives) {
          t.ws = a0.dw[i] * a1.w[j] * a2.w[k];
          t.wp = a0.w[i] * a1.dw[j] * a2.w[k];
          t.wg = w01 * a2.dw[k];
        }
      }
    }
  }
  return m;
}

void MedullaProfiles::PeriodicPhiWeights(double phi, int idx[4], int* first, double w[4],
                                         double dw[4]) const {
  const int n = settings_.n_phi;
  const double inv_dphi = n / (2.0 * M_PI);
  // Wrap into [-pi, pi): a shift by 2 pi k leaves the derivative unchanged.
  double p = phi - 2.0 * M_PI * std::floor((phi + M_PI) * (0.5 / M_PI));
  if (!(p >= -M_PI && p < M_PI)) p = -M_PI;  // rounding at the edge, NaN
  const double u = (p + M_PI) * inv_dphi - 0.5;  // control point l at u = l
  int i = static_cast<int>(std::floor(u));       // -1 .. n-1
  if (i > n - 1) i = n - 1;
  const double t = u - i;
  CubicBSplineWeights(t, w);
  CubicBSplineDerivativeWeights(t, dw);
  *first = i + 1;  // control point i - 1 at storage i + 1
  for (int k = 0; k < 4; ++k) {
    int l = i - 1 + k;
    if (l < 0) l += n;
    if (l >= n) l -= n;
    idx[k] = l;
    dw[k] *= inv_dphi;
  }
}

template <typename T>
T MedullaProfiles::EvalFraction(const T& s, const T& psi, const T& /*g*/) const {
  using std::cos;
  using std::expm1;
  const T s_c = ScalarPart(s) < 0.0 ? T(0.0) : s;
  const T psi_c = Clamp(psi, -M_PI / 2, M_PI / 2);
  return -expm1(-2.0 * s_c * cos(psi_c));
}

int MedullaProfiles::CNTerms(double s, double psi, double g, bool with_derivatives,
                             Term* terms) const {
  const AxisWeights as = InterpolatingWeights(axes_[int(MedullaAxis::kSCN)], s);
  const AxisWeights ap = InterpolatingWeights(axes_[int(MedullaAxis::kPsi)], psi);
  const AxisWeights ag = InterpolatingWeights(axes_[int(MedullaAxis::kG)], g);
  const int n_terms = Contract3(as, ap, ag, settings_.n_psi + 2, StrideG(), with_derivatives, terms);
  DCHECK_EQ(n_terms % 4, 0);
  return n_terms;
}

template <typename T>
void MedullaProfiles::PrepareCN(const T& s, const T& psi, const T& g, CNSlice<T>* slice) const {
  slice->n_terms_ = CNTerms(ScalarPart(s), ScalarPart(psi), ScalarPart(g), IsJet<T>::value,
                            slice->terms_);
  slice->s_ = s;
  slice->psi_ = psi;
  slice->g_ = g;
  slice->fraction_ = EvalFraction(s, psi, g);
}

template <typename T>
void MedullaProfiles::EvalCN(const CNSlice<T>& slice, const T* phi, int n_phi, T* cn_out) const {
  constexpr bool kJet = IsJet<T>::value;
  using Patch = Eigen::Array4d;  // 4 phi control points: two SSE2 packets
  // Azimuths per pass over the terms: two share the loads of the terms for
  // values; a Jet's four accumulators per azimuth would not fit the registers.
  constexpr int kChunk = kJet ? 1 : 2;
  const Term* terms = slice.terms_;
  const int n_terms = slice.n_terms_;
  const size_t stride = CNRowStride();
  for (int q0 = 0; q0 < n_phi; q0 += kChunk) {
    const int n = n_phi - q0 < kChunk ? n_phi - q0 : kChunk;
    const double* rows[kChunk];
    Patch w[kChunk], dw[kChunk];
    Patch v[kChunk], vs[kChunk], vp[kChunk], vg[kChunk];
    for (int c = 0; c < kChunk; ++c) {
      // A short chunk repeats its last azimuth (and discards it).
      int idx[4], first;
      PeriodicPhiWeights(ScalarPart(phi[q0 + (c < n ? c : n - 1)]), idx, &first, w[c].data(),
                         dw[c].data());
      rows[c] = cn_.data() + first;
      v[c] = vs[c] = vp[c] = vg[c] = Patch::Zero();
    }
    // Sum the terms' rows of 4 control points, weighted (and, for a Jet,
    // weighted by the weights' partials), then apply the phi weights once.
    for (int m = 0; m < n_terms; ++m) {
      const Term& term = terms[m];
      const size_t offset = static_cast<size_t>(term.row) * stride;
      for (int c = 0; c < kChunk; ++c) {
        const Patch controls = Patch::Map(rows[c] + offset);
        v[c] += term.w * controls;
        if constexpr (kJet) {
          vs[c] += term.ws * controls;
          vp[c] += term.wp * controls;
          vg[c] += term.wg * controls;
        }
      }
    }
    for (int c = 0; c < n; ++c) {
      const int q = q0 + c;
      const double partials[4] = {(vs[c] * w[c]).sum(), (vp[c] * w[c]).sum(),
                                  (vg[c] * w[c]).sum(), (v[c] * dw[c]).sum()};
      const T* args[4] = {&slice.s_, &slice.psi_, &slice.g_, &phi[q]};
      cn_out[q] = slice.fraction_ * Compose<T>((v[c] * w[c]).sum(), partials, args, 4);
    }
  }
}

template <typename T>
T MedullaProfiles::EvalLbar(const CNSlice<T>& slice) const {
  constexpr bool kJet = IsJet<T>::value;
  const Term* terms = slice.terms_;
  double v[4] = {0, 0, 0, 0}, vs[4] = {0, 0, 0, 0}, vp[4] = {0, 0, 0, 0};
  double vg[4] = {0, 0, 0, 0};
  for (int m = 0; m < slice.n_terms_; m += 4) {
    for (int a = 0; a < 4; ++a) {
      const Term& term = terms[m + a];
      const double c = lbar_[term.row];
      v[a] += term.w * c;
      if constexpr (kJet) {
        vs[a] += term.ws * c;
        vp[a] += term.wp * c;
        vg[a] += term.wg * c;
      }
    }
  }
  auto sum4 = [](const double* x) { return (x[0] + x[1]) + (x[2] + x[3]); };
  const double partials[3] = {sum4(vs), sum4(vp), sum4(vg)};
  const T* args[3] = {&slice.s_, &slice.psi_, &slice.g_};
  return Compose<T>(sum4(v), partials, args, 3);
}

template <typename T>
void MedullaProfiles::EvalCN(const T& s, const T& psi, const T& g, const T* phi, int n_phi,
                             T* cn_out, T* lbar_out) const {
  CNSlice<T> slice;
  PrepareCN(s, psi, g, &slice);
  EvalCN(slice, phi, n_phi, cn_out);
  if (lbar_out != nullptr) *lbar_out = EvalLbar(slice);
}

template <typename T>
MedullaProfiles::CMzSlice<T> MedullaProfiles::PrepareCMz(const T& s, const T& g) const {
  const AxisWeights as = LocalCubicWeights(axes_[int(MedullaAxis::kSCM)], ScalarPart(s));
  const AxisWeights ag = LocalCubicWeights(axes_[int(MedullaAxis::kG)], ScalarPart(g));
  CMzSlice<T> slice;
  slice.s_ = s;
  slice.g_ = g;
  const int ng = NumG();
  const size_t row_stride = static_cast<size_t>(settings_.n_zs + 4);
  for (int i = 0; i < as.count; ++i) {
    for (int k = 0; k < ag.count; ++k) {
      const int si = as.base + i, gk = ag.base + k;
      const double h = cm_centre_[si * ng + gk];
      typename CMzSlice<T>::Node& node = slice.nodes_[slice.n_nodes_++];
      node.offset = (static_cast<size_t>(si) * (settings_.n_ze + 2) * ng + gk) * row_stride;
      node.centre = h < 0.0 ? 0 : (h > 0.0 ? 2 : 1);
      node.w = as.w[i] * ag.w[k];
      node.ws = as.dw[i] * ag.w[k];
      node.wg = as.w[i] * ag.dw[k];
      slice.has_centre_[node.centre] = true;
    }
  }
  return slice;
}

template <typename T>
T MedullaProfiles::EvalCMz(const T& s, const T& z_e, const T& g, const T& z_s) const {
  return EvalCMz(PrepareCMz(s, g), z_e, z_s);
}

template <typename T>
T MedullaProfiles::EvalCMz(const CMzSlice<T>& slice, const T& z_e, const T& z_s) const {
  constexpr bool kJet = IsJet<T>::value;
  const AxisWeights az = InterpolatingWeights(axes_[int(MedullaAxis::kZe)], ScalarPart(z_e));
  // z_e as the centres see it (clamped like the z_e axis), z_s clamped to
  // [-1, 1]; zero derivatives outside.
  const double zm = range_.ze_max, zeq = ScalarPart(z_e);
  const bool ze_in = zeq >= -zm && zeq <= zm;  // false for NaN
  const double zec = zeq > -zm ? (zeq < zm ? zeq : zm) : -zm;
  const double zq = ScalarPart(z_s);
  const bool inside = zq >= -1.0 && zq <= 1.0;
  const double z = zq > -1.0 ? (zq < 1.0 ? zq : 1.0) : -1.0;
  const int nz = settings_.n_zs;
  const double du = 2.0 / nz;
  const size_t ze_stride = static_cast<size_t>(NumG()) * (nz + 4);

  // The nodes of one centre strength h share the exit coordinate
  // u = (z - a) / (1 - a z), a = h z_e: sum their (z_e, u) patches of control
  // points, weighted, over z_e first (acc: per u control point), then apply
  // the u basis weights and the Jacobian du/dz once per centre.
  using Patch = Eigen::Array4d;  // along u: two SSE2 packets
  Patch acc[3], acc_s[3], acc_g[3], acc_ze[3];
  int first[3] = {0, 0, 0};  // storage index of the first of the 4 u control points
  Patch w[3], dw[3];
  double a[3], jac[3], iq[3];
  for (int c = 0; c < 3; ++c) {
    if (!slice.has_centre_[c]) continue;
    acc[c] = acc_s[c] = acc_g[c] = acc_ze[c] = Patch::Zero();
    a[c] = (c - 1) * zec;
    iq[c] = 1.0 / (1.0 - a[c] * z);  // 1 - a z > 0: |a| < 1, |z| <= 1
    double u = (z - a[c]) * iq[c];
    u = u > -1.0 ? (u < 1.0 ? u : 1.0) : -1.0;  // rounding
    jac[c] = (1.0 - a[c] * a[c]) * iq[c] * iq[c];
    // u bins of width du, control point m at local coordinate m (bin
    // centre), two evenly reflected ghosts on each side (storage m + 2).
    const double uu = (u + 1.0) / du - 0.5;
    int b = static_cast<int>(std::floor(uu));
    b = b < -1 ? -1 : (b > nz - 1 ? nz - 1 : b);
    const double t = uu - b;
    CubicBSplineWeights(t, w[c].data());
    CubicBSplineDerivativeWeights(t, dw[c].data());
    first[c] = b + 1;
  }
  for (int n = 0; n < slice.n_nodes_; ++n) {
    const typename CMzSlice<T>::Node& node = slice.nodes_[n];
    const int c = node.centre;
    const double* row = cm_.data() + node.offset + az.base * ze_stride + first[c];
    Patch r = Patch::Zero(), r_ze = Patch::Zero();
    for (int j = 0; j < 4; ++j, row += ze_stride) {
      const Patch controls = Patch::Map(row);
      r += az.w[j] * controls;
      if constexpr (kJet) r_ze += az.dw[j] * controls;
    }
    acc[c] += node.w * r;
    if constexpr (kJet) {
      acc_s[c] += node.ws * r;
      acc_g[c] += node.wg * r;
      acc_ze[c] += node.w * r_ze;
    }
  }
  auto dot4 = [](const Patch& x, const Patch& y) { return (x * y).sum(); };
  double val = 0.0, d_s = 0.0, d_ze = 0.0, d_g = 0.0, d_zs = 0.0;
  for (int c = 0; c < 3; ++c) {
    if (!slice.has_centre_[c]) continue;
    const double p = dot4(acc[c], w[c]);
    val += p * jac[c];
    if constexpr (kJet) {
      // The chain rule through u(z_s; a(z_e)) and the Jacobian du/dz_s.
      const double p_u = dot4(acc[c], dw[c]) / du;
      const double iq3 = iq[c] * iq[c] * iq[c];
      const double du_da = (z * z - 1.0) * iq[c] * iq[c];
      const double djac_da = 2.0 * (z - a[c]) * iq3;
      const double djac_dz = 2.0 * a[c] * (1.0 - a[c] * a[c]) * iq3;
      const double da_dze = ze_in ? c - 1.0 : 0.0;
      d_s += dot4(acc_s[c], w[c]) * jac[c];
      d_g += dot4(acc_g[c], w[c]) * jac[c];
      d_ze += dot4(acc_ze[c], w[c]) * jac[c] + (p_u * du_da * jac[c] + p * djac_da) * da_dze;
      if (inside) d_zs += p_u * jac[c] * jac[c] + p * djac_dz;
    }
  }
  const double partials[4] = {d_s, d_ze, d_g, d_zs};
  const T* args[4] = {&slice.s_, &z_e, &slice.g_, &z_s};
  return Compose<T>(val, partials, args, 4);
}

}  // namespace hairceres
