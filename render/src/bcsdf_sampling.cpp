// Sampling of the fur BCSDF and its mixture pdf (double only: sampling pdfs are
// held at the current parameters, derivatives flow through values alone).
#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "render/bcsdf.h"

namespace hairceres {
namespace {

// theta_o with sin(theta_o) uniform on [-1, 1], from one uniform u: the
// scattered lobes' and the defensive directions' longitudinal sampler.
double ThetaWithUniformSine(double u) { return std::asin(std::clamp(2.0 * u - 1.0, -1.0, 1.0)); }

// erf^-1 on (-1, 1): Giles' single-precision approximation refined by two
// Newton steps on std::erf, which brings it to double precision.
double ErfInv(double y) {
  y = std::clamp(y, -1.0 + 1e-16, 1.0 - 1e-16);
  double w = -std::log((1.0 - y) * (1.0 + y));
  double x;
  if (w < 5.0) {
    w -= 2.5;
    double q = 2.81022636e-08;
    q = 3.43273939e-07 + q * w;
    q = -3.5233877e-06 + q * w;
    q = -4.39150654e-06 + q * w;
    q = 0.00021858087 + q * w;
    q = -0.00125372503 + q * w;
    q = -0.00417768164 + q * w;
    q = 0.246640727 + q * w;
    q = 1.50140941 + q * w;
    x = q * y;
  } else {
    w = std::sqrt(w) - 3.0;
    double q = -0.000200214257;
    q = 0.000100950558 + q * w;
    q = 0.00134934322 + q * w;
    q = -0.00367342844 + q * w;
    q = 0.00573950773 + q * w;
    q = -0.0076224613 + q * w;
    q = 0.00943887047 + q * w;
    q = 1.00167406 + q * w;
    q = 2.83297682 + q * w;
    x = q * y;
  }
  for (int i = 0; i < 2; ++i) {
    const double err = std::erf(x) - y;
    x -= err / (2.0 / std::sqrt(kPi) * std::exp(-x * x));
  }
  return x;
}

}  // namespace

BcsdfSampler::BcsdfSampler(const FurParams<double>& p, const BcsdfConfig& config, double theta_i,
                           double h)
    : theta_i_(theta_i),
      c_(ComputeCrossing(p, config.has_medulla(), std::sin(theta_i),
                         std::max(std::cos(theta_i), kMinCosTheta), h)),
      alpha_(p.alpha() * kDegToRad),
      beta_m_(p.beta_m() * kDegToRad),
      beta_n_(p.beta_n() * kDegToRad) {
  for (int lobe = 0; lobe < 3; ++lobe) {
    if (config.lobes & LobeBit(lobe)) probabilities_[lobe] = std::max(0.0, c_.A[lobe]);
  }
  if (c_.medulla_hit && (config.lobes & kScatteredLobes)) {
    const double s_cn = c_.sigma_ms * p.kappa();
    const double fraction = std::max(0.0, config.medulla->EvalFraction(s_cn, c_.psi, p.g()));
    for (int k = 0; k < 2; ++k) {
      if (config.lobes & LobeBit(kLobeTTs + k)) probabilities_[kLobeTTs + k] = c_.A_s[k] * fraction;
    }
    phi_distribution_ = config.medulla->PhiDistribution(s_cn, c_.psi, p.g());
  }
  double sum = 0.0;
  for (double x : probabilities_) sum += x;
  if (sum > 0.0) {
    for (double& x : probabilities_) x /= sum;
    defensive_ = config.defensive();
  }
}

// pdf of one lobe's sampler per unit solid angle.
double BcsdfSampler::LobePdf(int lobe, double theta_o, double phi) const {
  if (lobe < 3) {
    const double theta = theta_i_ + kTiltShift[lobe] * alpha_;
    const double M = Longitudinal(kVarianceScale[lobe] * beta_m_ * beta_m_, std::sin(theta),
                                  std::cos(theta), std::sin(theta_o), std::cos(theta_o));
    const double b = AzimuthalWidth(lobe);
    return M * WrappedGaussian(phi - LobeAzimuth(lobe, c_), b) / WrappedGaussianMass(b);
  }
  // sin(theta_o) uniform on [-1, 1]: 1/2 per unit solid angle times the phi density.
  return 0.5 * phi_distribution_.Pdf(WrapPi(phi - ScatteredAzimuthOffset(lobe - kLobeTTs + 1, c_)));
}

double BcsdfSampler::Pdf(double theta_o, double phi) const {
  double pdf = 0.0;
  for (int lobe = 0; lobe < kNumLobes; ++lobe) {
    if (probabilities_[lobe] > 0.0) pdf += probabilities_[lobe] * LobePdf(lobe, theta_o, phi);
  }
  return (1.0 - defensive_) * pdf + defensive_ / (4.0 * kPi);
}

bool BcsdfSampler::Sample(const std::array<double, 4>& u, BcsdfSample* sample) const {
  int lobe = -1;
  // u[0] picks the defensive direction, or (rescaled to [0, 1)) a lobe.
  const bool defensive = u[0] < defensive_;
  const double u_lobe = defensive ? 0.0 : (u[0] - defensive_) / (1.0 - defensive_);
  double cdf = 0.0;
  for (int k = 0; k < kNumLobes; ++k) {
    if (probabilities_[k] <= 0.0) continue;
    lobe = k;  // the last lobe with mass absorbs round-off
    cdf += probabilities_[k];
    if (u_lobe < cdf) break;
  }
  if (lobe < 0) return false;

  double theta_o, phi;
  if (defensive) {
    // Uniform over the sphere: sin(theta_o) and phi uniform.
    lobe = BcsdfSample::kDefensive;
    theta_o = ThetaWithUniformSine(u[1]);
    phi = kPi * (2.0 * u[2] - 1.0);
  } else if (lobe < 3) {
    // d'Eon's sampler of M about the tilted theta_i: the cosine of the angle
    // to the lobe's cone, then a uniform position around it.
    const double v = kVarianceScale[lobe] * beta_m_ * beta_m_;
    const double theta = theta_i_ + kTiltShift[lobe] * alpha_;
    const double sin_t = std::sin(theta);
    const double cos_t = std::abs(std::cos(theta));
    const double u1 = std::max(u[1], 1e-12);
    const double cos_cone =
        std::clamp(1.0 + v * std::log(u1 + (1.0 - u1) * std::exp(-2.0 / v)), -1.0, 1.0);
    const double sin_cone = std::sqrt(std::max(0.0, 1.0 - cos_cone * cos_cone));
    const double sin_o =
        std::clamp(-cos_cone * sin_t + sin_cone * std::cos(kTwoPi * u[2]) * cos_t, -1.0, 1.0);
    theta_o = std::asin(sin_o);
    // Wrapped Gaussian truncated at 3 pi, so that its density is exactly the
    // three-image sum of the model divided by its mass.
    const double b = AzimuthalWidth(lobe);
    const double mass = WrappedGaussianMass(b);
    const double d = b * std::sqrt(2.0) * ErfInv(mass * (2.0 * u[3] - 1.0));
    phi = WrapPi(LobeAzimuth(lobe, c_) + d);
  } else {
    const int order = lobe - kLobeTTs + 1;
    const double phi_q = phi_distribution_.Sample(u[1], u[2], nullptr);
    phi = WrapPi(phi_q + ScatteredAzimuthOffset(order, c_));
    theta_o = ThetaWithUniformSine(u[3]);
  }
  sample->theta_o = theta_o;
  sample->phi = phi;
  sample->lobe = lobe;
  sample->pdf = Pdf(theta_o, phi);
  return sample->pdf > 0.0;
}

std::array<double, kNumLobes> LobeSelectionProbabilities(const FurParams<double>& p,
                                                         const BcsdfConfig& config,
                                                         double theta_i, double h) {
  return BcsdfSampler(p, config, theta_i, h).probabilities();
}

bool SampleBcsdf(const FurParams<double>& p, const BcsdfConfig& config, double theta_i, double h,
                 const std::array<double, 4>& u, BcsdfSample* sample) {
  return BcsdfSampler(p, config, theta_i, h).Sample(u, sample);
}

double BcsdfPdf(const FurParams<double>& p, const BcsdfConfig& config, const BcsdfQuery& q) {
  return BcsdfSampler(p, config, q.theta_i, q.h).Pdf(q.theta_o, q.phi);
}

std::array<double, kNumLobes> LobeAlbedos(const FurParams<double>& p, const BcsdfConfig& config,
                                          double theta_i, double h) {
  const BcsdfParams<double> params = PrepareBcsdfParams(p, config);
  const double sin_i = std::sin(theta_i), cos_i = std::cos(theta_i);
  const BcsdfVertex<double> vertex = PrepareBcsdfVertex(params, sin_i, cos_i, h);
  const double beta_n = p.beta_n() * kDegToRad;
  std::array<double, kNumLobes> albedo{};
  for (int lobe = 0; lobe < 3; ++lobe) {
    if (config.lobes & LobeBit(lobe)) {
      albedo[lobe] = vertex.c.A[lobe] * WrappedGaussianMass(beta_n * std::sqrt(lobe + 1.0));
    }
  }
  if (!vertex.scattered) return albedo;
  // Scattered: A_s,p exp(-kappa Lbar sigma_m_a') / eta (the vertex's weight
  // times cos(theta_i)) times F times the integral of CMz cos(theta_o).
  // Midpoint rule in theta_o; CMz is smooth, 2048 nodes are far below 1e-6 error.
  const MedullaProfiles& medulla = *config.medulla;
  constexpr int kNodes = 2048;
  double mass = 0.0;
  for (int k = 0; k < kNodes; ++k) {
    const double theta_o = -0.5 * kPi + (k + 0.5) * kPi / kNodes;
    const double cm =
        medulla.EvalCMz(params.cmz, vertex.z_e, std::sin(theta_o) * params.inv_eta);
    if (cm > 0.0) mass += cm * std::cos(theta_o) * (kPi / kNodes);
  }
  const double scattered =
      std::max(0.0, vertex.cn.fraction()) * mass * std::max(cos_i, kMinCosTheta);
  for (int k = 0; k < 2; ++k) {
    if (config.lobes & LobeBit(kLobeTTs + k)) albedo[kLobeTTs + k] = vertex.weight_s[k] * scattered;
  }
  return albedo;
}

}  // namespace hairceres
