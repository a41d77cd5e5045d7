// Sampling of the fur BCSDF and its mixture pdf (double only: sampling pdfs are
// held at the current parameters, derivatives flow through values alone).
#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "render/bcsdf.h"

namespace hairceres {
namespace {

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

struct LobeContext {
  FiberCrossing<double> c;
  double alpha, beta_m, beta_n;
  double s_cn = 0.0;  // CN's projected optical radius, when the medulla is hit
};

LobeContext MakeContext(const FurParams<double>& p, const BcsdfConfig& config, double theta_i,
                        double h) {
  LobeContext ctx;
  const double cos_i = std::max(std::cos(theta_i), kMinCosTheta);
  ctx.c = ComputeCrossing(p, config.has_medulla(), std::sin(theta_i), cos_i, h);
  ctx.alpha = p.alpha() * kDegToRad;
  ctx.beta_m = p.beta_m() * kDegToRad;
  ctx.beta_n = p.beta_n() * kDegToRad;
  if (ctx.c.medulla_hit) ctx.s_cn = ctx.c.sigma_ms * p.kappa();
  return ctx;
}

double AzimuthalWidth(int lobe, const LobeContext& ctx) {
  return ctx.beta_n * std::sqrt(lobe + 1.0);
}

std::array<double, kNumLobes> SelectionWeights(const FurParams<double>& p,
                                               const BcsdfConfig& config,
                                               const LobeContext& ctx) {
  std::array<double, kNumLobes> w{};
  for (int lobe = 0; lobe < 3; ++lobe) {
    if (config.lobes & LobeBit(lobe)) w[lobe] = std::max(0.0, ctx.c.A[lobe]);
  }
  if (ctx.c.medulla_hit && (config.lobes & kScatteredLobes)) {
    const double fraction =
        std::max(0.0, config.medulla->EvalFraction(ctx.s_cn, ctx.c.psi, p.g()));
    for (int k = 0; k < 2; ++k) {
      if (config.lobes & LobeBit(kLobeTTs + k)) w[kLobeTTs + k] = ctx.c.A_s[k] * fraction;
    }
  }
  double sum = 0.0;
  for (double x : w) sum += x;
  if (sum > 0.0) {
    for (double& x : w) x /= sum;
  }
  return w;
}

// pdf of one lobe's sampler per unit solid angle.
double LobePdf(int lobe, const FurParams<double>& p, const BcsdfConfig& config,
               const LobeContext& ctx, double theta_i, double theta_o, double phi) {
  if (lobe < 3) {
    const double theta = theta_i + kTiltShift[lobe] * ctx.alpha;
    const double M = Longitudinal(kVarianceScale[lobe] * ctx.beta_m * ctx.beta_m, std::sin(theta),
                                  std::cos(theta), std::sin(theta_o), std::cos(theta_o));
    const double b = AzimuthalWidth(lobe, ctx);
    return M * WrappedGaussian(phi - LobeAzimuth(lobe, ctx.c), b) / WrappedGaussianMass(b);
  }
  const int order = lobe - kLobeTTs + 1;
  // sin(theta_o) uniform on [-1, 1]: 1/2 per unit solid angle times the phi density.
  return 0.5 * config.medulla->PdfPhi(ctx.s_cn, ScalarPart(ctx.c.psi), p.g(),
                                      ScatteredAzimuth(order, phi, ctx.c));
}

double MixturePdf(const std::array<double, kNumLobes>& prob, const FurParams<double>& p,
                  const BcsdfConfig& config, const LobeContext& ctx, double theta_i,
                  double theta_o, double phi) {
  double pdf = 0.0;
  for (int lobe = 0; lobe < kNumLobes; ++lobe) {
    if (prob[lobe] > 0.0) pdf += prob[lobe] * LobePdf(lobe, p, config, ctx, theta_i, theta_o, phi);
  }
  return pdf;
}

}  // namespace

std::array<double, kNumLobes> LobeSelectionProbabilities(const FurParams<double>& p,
                                                         const BcsdfConfig& config,
                                                         double theta_i, double h) {
  return SelectionWeights(p, config, MakeContext(p, config, theta_i, h));
}

bool SampleBcsdf(const FurParams<double>& p, const BcsdfConfig& config, double theta_i, double h,
                 const std::array<double, 4>& u, BcsdfSample* sample) {
  const LobeContext ctx = MakeContext(p, config, theta_i, h);
  const std::array<double, kNumLobes> prob = SelectionWeights(p, config, ctx);
  int lobe = -1;
  double cdf = 0.0;
  for (int k = 0; k < kNumLobes; ++k) {
    if (prob[k] <= 0.0) continue;
    lobe = k;  // the last lobe with mass absorbs round-off
    cdf += prob[k];
    if (u[0] < cdf) break;
  }
  if (lobe < 0) return false;

  double theta_o, phi;
  if (lobe < 3) {
    // d'Eon's sampler of M about the tilted theta_i: the cosine of the angle
    // to the lobe's cone, then a uniform position around it.
    const double v = kVarianceScale[lobe] * ctx.beta_m * ctx.beta_m;
    const double theta = theta_i + kTiltShift[lobe] * ctx.alpha;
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
    const double b = AzimuthalWidth(lobe, ctx);
    const double mass = WrappedGaussianMass(b);
    const double d = b * std::sqrt(2.0) * ErfInv(mass * (2.0 * u[3] - 1.0));
    phi = WrapPi(LobeAzimuth(lobe, ctx.c) + d);
  } else {
    const int order = lobe - kLobeTTs + 1;
    double pdf_phi;
    const double phi_q =
        config.medulla->SamplePhi(ctx.s_cn, ctx.c.psi, p.g(), u[1], u[2], &pdf_phi);
    phi = WrapPi(phi_q + order * kPi + (ctx.c.gamma_t - ctx.c.gamma_i) +
                 2.0 * (order - 1) * ctx.c.gamma_t);
    theta_o = std::asin(std::clamp(2.0 * u[3] - 1.0, -1.0, 1.0));
  }
  sample->theta_o = theta_o;
  sample->phi = phi;
  sample->lobe = lobe;
  sample->pdf = MixturePdf(prob, p, config, ctx, theta_i, theta_o, phi);
  return sample->pdf > 0.0;
}

double BcsdfPdf(const FurParams<double>& p, const BcsdfConfig& config, const BcsdfQuery& q) {
  const LobeContext ctx = MakeContext(p, config, q.theta_i, q.h);
  return MixturePdf(SelectionWeights(p, config, ctx), p, config, ctx, q.theta_i, q.theta_o,
                    q.phi);
}

std::array<double, kNumLobes> LobeAlbedos(const FurParams<double>& p, const BcsdfConfig& config,
                                          double theta_i, double h) {
  const LobeContext ctx = MakeContext(p, config, theta_i, h);
  std::array<double, kNumLobes> albedo{};
  for (int lobe = 0; lobe < 3; ++lobe) {
    if (config.lobes & LobeBit(lobe)) {
      albedo[lobe] = ctx.c.A[lobe] * WrappedGaussianMass(AzimuthalWidth(lobe, ctx));
    }
  }
  if (!ctx.c.medulla_hit || !(config.lobes & kScatteredLobes)) return albedo;
  // Scattered: A_s,p * exp(-kappa Lbar sigma_m_a') * F * integral of M_s cos(theta_o).
  const MedullaProfiles& medulla = *config.medulla;
  double lbar = 0.0;
  medulla.EvalCN(ctx.s_cn, ctx.c.psi, p.g(), static_cast<const double*>(nullptr), 0,
                 static_cast<double*>(nullptr), &lbar);
  const double fraction = std::max(0.0, medulla.EvalFraction(ctx.s_cn, ctx.c.psi, p.g()));
  const double s_cm = p.sigma_m_s() * p.kappa();
  const double z_e = MedullaEntryZ(ctx.alpha, theta_i, ctx.c.eta);
  // Midpoint rule in theta_o; M_s is smooth, 2048 nodes are far below 1e-6 error.
  constexpr int kNodes = 2048;
  double mass = 0.0;
  for (int k = 0; k < kNodes; ++k) {
    const double theta_o = -0.5 * kPi + (k + 0.5) * kPi / kNodes;
    const double cm =
        medulla.EvalCMz(s_cm, z_e, p.g(), MedullaExitZ(theta_o, ctx.c.eta));
    if (cm > 0.0) mass += cm / ctx.c.eta * std::cos(theta_o) * (kPi / kNodes);
  }
  const double absorption = std::exp(-p.kappa() * lbar * ctx.c.sigma_ma);
  for (int k = 0; k < 2; ++k) {
    if (config.lobes & LobeBit(kLobeTTs + k)) {
      albedo[kLobeTTs + k] = ctx.c.A_s[k] * absorption * fraction * mass;
    }
  }
  return albedo;
}

}  // namespace hairceres
