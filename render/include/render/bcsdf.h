// Yan's double-cylinder fur BCSDF (near-field in h), one templated evaluation
// path for values (T = double) and the ten partial derivatives
// (T = ceres::Jet<double, N>). The formulas as implemented and where they depart
// from ../shared/spec/fur-model.md are in docs/model.md.
#pragma once

#include <array>
#include <string_view>

#include "render/bcsdf_math.h"
#include "render/fur_params.h"
#include "render/medulla_profiles.h"

namespace hairceres {

enum Lobe : int { kLobeR = 0, kLobeTT, kLobeTRT, kLobeTTs, kLobeTRTs, kNumLobes };
inline constexpr std::array<std::string_view, kNumLobes> kLobeNames = {"R", "TT", "TRT", "TTs",
                                                                      "TRTs"};
using LobeMask = unsigned;
constexpr LobeMask LobeBit(int lobe) { return 1u << lobe; }
inline constexpr LobeMask kAllLobes = 0x1f;
inline constexpr LobeMask kScatteredLobes = LobeBit(kLobeTTs) | LobeBit(kLobeTRTs);

// |cos theta_i| is clamped here: S carries 1 / cos(theta_i) and eta_p grows as
// 1 / cos(theta_i) at grazing incidence.
inline constexpr double kMinCosTheta = 1e-6;

// The geometry of one evaluation in the fiber frame (radians).
struct BcsdfQuery {
  double theta_i;  // longitudinal angle of the side whose ray hits at h (the arriving ray)
  double theta_o;  // longitudinal angle of the other side (toward the light or next vertex)
  double phi;      // phi_o - phi_i
  double h;        // signed offset across the fiber, [-1, 1]
};

// What of the model runs: without medulla profiles the fiber has no medulla
// (kappa = 0: the medulla neither scatters nor absorbs), as the spec's
// "no medulla" effect.
//
// Defensive sampling: where the scattered lobes are simulated, this fraction
// of sampled directions is drawn uniformly over the sphere, so that paths
// replayed at a larger kappa still reach the broad scattered lobes of
// vertices that it newly puts inside the medulla; without it replays
// underestimated that brightening and LM drifted to large kappa
// (docs/experiments/2026-12-15-defensive-sampling.md). It costs at most a
// factor 1 / (1 - fraction) in any sample's weight. Off without the medulla,
// where no lobe can appear that the samplers did not reach.
inline constexpr double kDefaultDefensiveFraction = 0.1;

struct BcsdfConfig {
  const MedullaProfiles* medulla = nullptr;
  LobeMask lobes = kAllLobes;
  double defensive_fraction = kDefaultDefensiveFraction;
  bool has_medulla() const { return medulla != nullptr; }
  // The share of uniform directions that sampling draws.
  double defensive() const {
    return has_medulla() && (lobes & kScatteredLobes) ? defensive_fraction : 0.0;
  }
};

template <typename T>
struct BcsdfValue {
  std::array<T, kNumLobes> lobes;  // each already carries 1 / cos(theta_i)
  T total;
};

// Per-lobe longitudinal shifts of theta_i (in units of alpha) and variance
// factors of beta_m^2: R, TT, TRT.
inline constexpr std::array<double, 3> kTiltShift = {-2.0, 1.0, 3.0};
inline constexpr std::array<double, 3> kVarianceScale = {1.0, 0.25, 2.25};

// The quantities of one fiber crossing at (theta_i, h) that evaluation,
// attenuations and sampling share.
template <typename T>
struct FiberCrossing {
  T eta, sin_t, cos_t;  // longitudinal refraction
  T eta_p;              // Bravais index of the normal plane
  double gamma_i;
  T gamma_t, cos_gamma_t;
  T f, one_minus_f;                // cuticle reflectance with l layers
  T sigma_ca, sigma_ms, sigma_ma;  // projected coefficients s / cos_t
  T h_m;                           // impact parameter inside
  bool medulla_hit = false;
  T psi;     // asin(h_m / kappa), the medulla entry (when hit)
  T d1, d2;  // cortex and medulla half-chords
  std::array<T, 3> A;    // A_0, A_1, A_2
  std::array<T, 2> A_s;  // A_s,1, A_s,2 without the medulla absorption exp(-kappa Lbar sigma_m_a')
};

template <typename T>
FiberCrossing<T> ComputeCrossing(const FurParams<T>& p, bool with_medulla, double sin_theta_i,
                                 double cos_theta_i, double h) {
  using std::exp;
  FiberCrossing<T> c;
  c.eta = p.eta();
  c.sin_t = sin_theta_i / c.eta;
  c.cos_t = SafeSqrt(1.0 - c.sin_t * c.sin_t);
  c.eta_p = SafeSqrt(c.eta * c.eta - sin_theta_i * sin_theta_i) / cos_theta_i;
  c.gamma_i = std::asin(h);
  c.h_m = h / c.eta_p;
  c.gamma_t = SafeAsin(c.h_m);
  c.cos_gamma_t = SafeSqrt(1.0 - c.h_m * c.h_m);

  // Cuticle: per-polarisation thin-layer reflectance 2r / (1 + r), stable at
  // r -> 1, then l layers by Stokes' formula.
  T r_s, r_p;
  FresnelDielectric(std::sqrt(std::max(0.0, 1.0 - h * h)), c.cos_gamma_t, c.eta_p, &r_s, &r_p);
  const T F1 = 0.5 * (2.0 * r_s / (1.0 + r_s) + 2.0 * r_p / (1.0 + r_p));
  const T layers_denominator = 1.0 + (p.l() - 1.0) * F1;
  c.f = p.l() * F1 / layers_denominator;
  // 1 - f from 1 - r~ = (1 - r) / (1 + r), so that it never rounds below 0.
  c.one_minus_f = 0.5 * ((1.0 - r_s) / (1.0 + r_s) + (1.0 - r_p) / (1.0 + r_p)) / layers_denominator;

  c.sigma_ca = p.sigma_c_a() / c.cos_t;
  c.sigma_ms = p.sigma_m_s() / c.cos_t;
  c.sigma_ma = p.sigma_m_a() / c.cos_t;

  const T& kappa = p.kappa();
  c.medulla_hit = with_medulla && std::abs(ScalarPart(c.h_m)) < ScalarPart(kappa);
  if (c.medulla_hit) {
    const T x = c.h_m / kappa;
    c.psi = SafeAsin(x);
    c.d2 = kappa * SafeSqrt(1.0 - x * x);
  } else {
    c.psi = T(0.0);
    c.d2 = T(0.0);
  }
  c.d1 = c.cos_gamma_t - c.d2;

  const T medulla_extinction = c.sigma_ma + c.sigma_ms;
  const T transmittance = exp(-2.0 * c.d1 * c.sigma_ca - 2.0 * c.d2 * medulla_extinction);
  const T& one_minus_f = c.one_minus_f;
  c.A[0] = c.f;
  c.A[1] = one_minus_f * one_minus_f * transmittance;
  c.A[2] = c.A[1] * c.f * transmittance;
  const T cortex_out = with_medulla ? T(1.0 - kappa) : T(0.0);
  c.A_s[0] = one_minus_f * exp(-(c.d1 + cortex_out) * c.sigma_ca);
  c.A_s[1] = one_minus_f * c.f *
             exp(-(3.0 * c.d1 + cortex_out) * c.sigma_ca - 2.0 * c.d2 * medulla_extinction);
  return c;
}

// Azimuthal centre of the unscattered lobe p.
template <typename T>
T LobeAzimuth(int p, const FiberCrossing<T>& c) {
  return 2.0 * p * c.gamma_t - 2.0 * c.gamma_i + p * kPi;
}

// The argument of CN for scattered lobe p (1 = TT^s, 2 = TRT^s) is
// wrap(phi - offset): phi relative to the refracted entry direction, after
// the internal reflection for p = 2.
template <typename T>
T ScatteredAzimuthOffset(int p, const FiberCrossing<T>& c) {
  return p * kPi + (c.gamma_t - c.gamma_i) + 2.0 * (p - 1) * c.gamma_t;
}

// sin and cos of theta + delta from those of theta and delta.
template <typename T>
void AddAngles(double sin_theta, double cos_theta, const T& sin_delta, const T& cos_delta,
               T* sin_sum, T* cos_sum) {
  *sin_sum = sin_delta * cos_theta + cos_delta * sin_theta;
  *cos_sum = cos_delta * cos_theta - sin_delta * sin_theta;
}

// The BCSDF at one parameter vector: everything that depends on the
// parameters alone, computed once for all the evaluations of a replay.
template <typename T>
struct BcsdfParams {
  FurParams<T> p;
  BcsdfConfig config;
  T inv_eta;
  T sin_alpha, cos_alpha;               // alpha in radians
  std::array<T, 3> sin_tilt, cos_tilt;  // of kTiltShift[lobe] * alpha
  std::array<LongitudinalVariance<T>, 3> longitudinal;  // v_p
  std::array<GaussianWidth<T>, 3> azimuthal;            // beta_n sqrt(p + 1)
  MedullaProfiles::CMzSlice<T> cmz;  // at (sigma_m_s kappa, g), with the medulla
};

template <typename T>
BcsdfParams<T> PrepareBcsdfParams(const FurParams<T>& p, const BcsdfConfig& config) {
  using std::cos;
  using std::sin;
  BcsdfParams<T> b;
  b.p = p;
  b.config = config;
  b.inv_eta = 1.0 / p.eta();
  const T alpha = p.alpha() * kDegToRad;
  b.sin_alpha = sin(alpha);
  b.cos_alpha = cos(alpha);
  const T beta_m = p.beta_m() * kDegToRad;
  const T beta_n = p.beta_n() * kDegToRad;
  for (int lobe = 0; lobe < 3; ++lobe) {
    const T tilt = kTiltShift[lobe] * alpha;
    b.sin_tilt[lobe] = sin(tilt);
    b.cos_tilt[lobe] = cos(tilt);
    b.longitudinal[lobe] = PrepareLongitudinal(T(kVarianceScale[lobe] * beta_m * beta_m));
    b.azimuthal[lobe] = PrepareGaussian(T(beta_n * std::sqrt(lobe + 1.0)));
  }
  if (config.has_medulla()) {
    b.cmz = config.medulla->PrepareCMz(T(p.sigma_m_s() * p.kappa()), p.g());
  }
  return b;
}

// Internal (refracted) z-component of the tilted entry propagation direction,
// CMz's z_e = -sin(theta_i - alpha) / eta. The exit is not tilted (see
// docs/model.md): theta_o -> theta_o - alpha does not map the sphere onto itself,
// and M_s would lose its normalisation by O(alpha); its z_s is
// sin(theta_o) / eta.
template <typename T>
T MedullaEntryZ(const BcsdfParams<T>& b, double sin_theta_i, double cos_theta_i) {
  T sin_entry, cos_entry;
  AddAngles(sin_theta_i, cos_theta_i, T(-b.sin_alpha), b.cos_alpha, &sin_entry, &cos_entry);
  return -sin_entry * b.inv_eta;
}

// The BCSDF at one fibre vertex (theta_i, h), given by sin and cos theta_i:
// what all the directions omega_o evaluated there share.
template <typename T>
struct BcsdfVertex {
  const BcsdfParams<T>* params = nullptr;
  FiberCrossing<T> c;
  // Unscattered lobes: M's factors of the tilted incidence, A_p / cos(theta_i)
  // and the azimuthal centre Phi_p.
  std::array<LongitudinalIncidence<T>, 3> longitudinal;
  std::array<T, 3> weight, azimuth;
  // Scattered lobes, when the medulla is hit: A_s,p exp(-kappa Lbar sigma_m_a')
  // / (eta cos(theta_i)) (the 1 / eta of M_s included), CN's azimuth offsets,
  // CMz's entry z_e, and CN's slice at (s_cn, psi, g).
  bool scattered = false;
  std::array<T, 2> weight_s, azimuth_s;
  T z_e;
  MedullaProfiles::CNSlice<T> cn;
};

template <typename T>
BcsdfVertex<T> PrepareBcsdfVertex(const BcsdfParams<T>& b, double sin_theta_i,
                                  double cos_theta_i, double h) {
  using std::exp;
  BcsdfVertex<T> v;
  v.params = &b;
  const FurParams<T>& p = b.p;
  const double cos_i = std::max(cos_theta_i, kMinCosTheta);
  const double inv_cos_i = 1.0 / cos_i;
  v.c = ComputeCrossing(p, b.config.has_medulla(), sin_theta_i, cos_i, h);
  for (int lobe = 0; lobe < 3; ++lobe) {
    if (!(b.config.lobes & LobeBit(lobe))) continue;
    T sin_tilted, cos_tilted;
    AddAngles(sin_theta_i, cos_theta_i, b.sin_tilt[lobe], b.cos_tilt[lobe], &sin_tilted,
              &cos_tilted);
    v.longitudinal[lobe] = PrepareLongitudinal(b.longitudinal[lobe], sin_tilted, cos_tilted);
    v.weight[lobe] = v.c.A[lobe] * inv_cos_i;
    v.azimuth[lobe] = LobeAzimuth(lobe, v.c);
  }
  v.scattered = v.c.medulla_hit && (b.config.lobes & kScatteredLobes);
  if (v.scattered) {
    const MedullaProfiles& medulla = *b.config.medulla;
    const T& kappa = p.kappa();
    medulla.PrepareCN(T(v.c.sigma_ms * kappa), v.c.psi, p.g(), &v.cn);
    const T absorption = exp(-kappa * medulla.EvalLbar(v.cn) * v.c.sigma_ma);
    const T common = absorption * b.inv_eta * inv_cos_i;
    for (int k = 0; k < 2; ++k) {
      v.weight_s[k] = v.c.A_s[k] * common;
      v.azimuth_s[k] = ScatteredAzimuthOffset(k + 1, v.c);
    }
    v.z_e = MedullaEntryZ(b, sin_theta_i, cos_theta_i);
  }
  return v;
}

// The BCSDF at a vertex toward omega_o = (theta_o, phi), given by sin and cos
// theta_o.
template <typename T>
BcsdfValue<T> EvaluateBcsdf(const BcsdfVertex<T>& v, double sin_theta_o, double cos_theta_o,
                            double phi) {
  const BcsdfParams<T>& b = *v.params;
  BcsdfValue<T> out;
  for (T& lobe : out.lobes) lobe = T(0.0);

  for (int lobe = 0; lobe < 3; ++lobe) {
    if (!(b.config.lobes & LobeBit(lobe))) continue;
    const T M = Longitudinal(v.longitudinal[lobe], sin_theta_o, cos_theta_o);
    if (ScalarPart(M) == 0.0) continue;  // then so are its value and derivatives
    const T N = WrappedGaussian(phi - v.azimuth[lobe], b.azimuthal[lobe]);
    out.lobes[lobe] = M * v.weight[lobe] * N;
  }

  if (v.scattered) {
    const MedullaProfiles& medulla = *b.config.medulla;
    // M_s = CMz / eta over the internal exit z = sin(theta_o) / eta (the 1 / eta
    // is the change of variable to the cos(theta_o) d theta_o measure).
    const T cm = medulla.EvalCMz(b.cmz, v.z_e, T(sin_theta_o * b.inv_eta));
    if (ScalarPart(cm) > 0.0) {
      const std::array<T, 2> phi_q = {WrapPi(phi - v.azimuth_s[0]), WrapPi(phi - v.azimuth_s[1])};
      std::array<T, 2> cn;
      medulla.EvalCN(v.cn, phi_q.data(), 2, cn.data());
      for (int k = 0; k < 2; ++k) {
        if (!(b.config.lobes & LobeBit(kLobeTTs + k))) continue;
        // The interpolating spline may undershoot 0 near steep features: clamp.
        if (ScalarPart(cn[k]) <= 0.0) continue;
        out.lobes[kLobeTTs + k] = cm * v.weight_s[k] * cn[k];
      }
    }
  }

  out.total = T(0.0);
  for (const T& lobe : out.lobes) out.total = out.total + lobe;
  return out;
}

// One evaluation at its own parameters and vertex.
template <typename T>
BcsdfValue<T> EvaluateBcsdf(const FurParams<T>& p, const BcsdfQuery& q, const BcsdfConfig& config) {
  const BcsdfParams<T> params = PrepareBcsdfParams(p, config);
  const BcsdfVertex<T> vertex =
      PrepareBcsdfVertex(params, std::sin(q.theta_i), std::cos(q.theta_i), q.h);
  return EvaluateBcsdf(vertex, std::sin(q.theta_o), std::cos(q.theta_o), q.phi);
}

// The albedo of each lobe at (theta_i, h): the integral over the sphere of
// directions omega_o of lobe * cos(theta_i). Unscattered lobes: A_p
// times the mass of their wrapped Gaussian (M is normalised); scattered lobes:
// their attenuation times the scattered fraction times the mass of M_s, whose
// theta_o integral is done by quadrature.
std::array<double, kNumLobes> LobeAlbedos(const FurParams<double>& p, const BcsdfConfig& config,
                                          double theta_i, double h);

// A direction omega_o sampled from the BCSDF at fixed (theta_i, h).
struct BcsdfSample {
  double theta_o = 0.0;
  double phi = 0.0;
  double pdf = 0.0;  // of the full mixture, per unit solid angle
  int lobe = -1;     // the lobe it was drawn from, or kDefensive
  static constexpr int kDefensive = kNumLobes;  // a uniform (defensive) direction
};

// Samples omega_o at one fibre vertex (fixed theta_i, h) and evaluates the
// mixture pdf, sharing everything that depends only on (theta_i, h): the
// crossing, the lobe probabilities, and the medulla's contracted phi
// distribution. Draws a uniform direction with the config's defensive
// probability; otherwise picks a lobe with probability proportional to its
// attenuation (luminance), then theta_o from d'Eon's sampler of M (shifted by
// the tilt) and phi from the wrapped Gaussian, or for the scattered lobes phi
// from the CN spline and sin(theta_o) uniform.
class BcsdfSampler {
 public:
  BcsdfSampler(const FurParams<double>& p, const BcsdfConfig& config, double theta_i, double h);

  // Uses the four uniforms u. False if every lobe has zero attenuation (then
  // not even a defensive direction is drawn: nothing leaves the vertex).
  bool Sample(const std::array<double, 4>& u, BcsdfSample* sample) const;
  // The mixture pdf per unit solid angle of a direction omega_o.
  double Pdf(double theta_o, double phi) const;
  const std::array<double, kNumLobes>& probabilities() const { return probabilities_; }

 private:
  double LobePdf(int lobe, double theta_o, double phi) const;
  double AzimuthalWidth(int lobe) const { return beta_n_ * std::sqrt(lobe + 1.0); }

  double theta_i_;
  FiberCrossing<double> c_;
  double alpha_, beta_m_, beta_n_;
  MedullaPhiDistribution phi_distribution_;  // when the medulla is hit
  std::array<double, kNumLobes> probabilities_{};  // of the lobes, summing to 1
  double defensive_ = 0.0;  // probability of a uniform direction instead (BcsdfConfig)
};

// One-shot forms of BcsdfSampler.
bool SampleBcsdf(const FurParams<double>& p, const BcsdfConfig& config, double theta_i, double h,
                 const std::array<double, 4>& u, BcsdfSample* sample);
double BcsdfPdf(const FurParams<double>& p, const BcsdfConfig& config, const BcsdfQuery& q);
std::array<double, kNumLobes> LobeSelectionProbabilities(const FurParams<double>& p,
                                                         const BcsdfConfig& config,
                                                         double theta_i, double h);

}  // namespace hairceres
