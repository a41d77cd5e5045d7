// Scalar building blocks of the fur BCSDF, templated so that double and
// ceres::Jet<double, N> run the same source. Every function here is smooth in
// its parameter-dependent arguments wherever the model is, and never yields a
// NaN derivative at the ends of a domain (see the spec's hard regions).
#pragma once

#include <array>
#include <cmath>

#include <ceres/jet.h>

#include "render/scalar.h"

namespace hairceres {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kInvSqrtTwoPi = 0.39894228040143267794;
inline constexpr double kDegToRad = kPi / 180.0;


// sqrt whose argument is clamped smoothly below at kEps: for x < kEps it uses
// kEps * exp(x / kEps - 1), which meets x with value and slope at kEps. The
// derivative stays bounded (and decays to 0 far below), where a plain sqrt(0)
// gives an infinite (NaN for a Jet) derivative.
template <typename T>
T SafeSqrt(const T& x) {
  using std::exp;
  using std::sqrt;
  constexpr double kEps = 1e-12;
  if (ScalarPart(x) >= kEps) return sqrt(x);
  // sqrt(kEps * exp(x / kEps - 1)), written without the sqrt so that an
  // underflow gives 0 with a 0 derivative.
  return std::sqrt(kEps) * exp(0.5 * (x / kEps - 1.0));
}

// asin(x) for |x| <= 1 as atan2(x, SafeSqrt(1 - x^2)): finite derivative at +-1.
template <typename T>
T SafeAsin(const T& x) {
  using std::atan2;
  return atan2(x, SafeSqrt(T(1.0) - x * x));
}

// exp(x) that returns an exact 0 (with zero derivative) below -700 instead of
// running libm's slow underflow path: far Gaussian tails and e^{-2/v} at small
// roughness land there on every call.
template <typename T>
T ExpOrZero(const T& x) {
  using std::exp;
  if (ScalarPart(x) < -700.0) return T(0.0);
  return exp(x);
}

// Wraps an angle into [-pi, pi]; the shift is piecewise constant, so it does
// not change derivatives.
template <typename T>
T WrapPi(const T& x) {
  const double k = std::floor((ScalarPart(x) + kPi) / kTwoPi);
  return x - k * kTwoPi;
}

// log I0(x), the modified Bessel function of the first kind of order 0: its
// power series for |x| <= 12 (24 terms reach double precision there), the
// asymptotic series (10 terms, relative error < 2e-9 at 12) above.
template <typename T>
T LogI0Impl(const T& x_in) {
  using std::abs;
  using std::log;
  using std::sqrt;
  const T x = abs(x_in);  // I0 is even; its log has zero slope at 0.
  if (ScalarPart(x) <= 12.0) {
    // sum_k (x^2 / 4)^k / (k!)^2 by Horner's rule in q = x^2 / 4.
    static constexpr auto kSeries = [] {
      std::array<double, 25> c{};
      c[0] = 1.0;
      for (int k = 1; k < 25; ++k) c[k] = c[k - 1] / double(k * k);
      return c;
    }();
    const T q = x * x * 0.25;
    T sum(kSeries[24]);
    for (int k = 23; k >= 0; --k) sum = sum * q + kSeries[k];
    return log(sum);
  }
  // I0(x) ~ e^x / sqrt(2 pi x) * sum_k a_k / x^k, a_k = a_{k-1} (2k-1)^2 / (8k).
  static constexpr auto kAsymptotic = [] {
    std::array<double, 11> a{};
    a[0] = 1.0;
    for (int k = 1; k < 11; ++k) a[k] = a[k - 1] * double((2 * k - 1) * (2 * k - 1)) / (8.0 * k);
    return a;
  }();
  const T inv = 1.0 / x;
  T sum(kAsymptotic[10]);
  for (int k = 9; k >= 0; --k) sum = sum * inv + kAsymptotic[k];
  return x + log(sum / sqrt(kTwoPi * x));  // one log, not two
}

inline double LogI0(double x) { return LogI0Impl(x); }

// For a Jet the series runs once on a one-dimensional Jet of the value part and
// its slope is chained onto all N partials: one evaluation, not N.
template <int N>
ceres::Jet<double, N> LogI0(const ceres::Jet<double, N>& x) {
  const ceres::Jet<double, 1> y = LogI0Impl(ceres::Jet<double, 1>(x.a, 0));
  return ceres::Jet<double, N>(y.a, x.v * y.v[0]);
}

// d'Eon's energy-normalised longitudinal function M(v, theta_i, theta_o), in
// log form so that small v (beta_m down to 0.5 degrees) neither overflows the
// Bessel function nor loses precision. Normalised over theta_o in the measure
// cos(theta_o) d theta_o. |cos theta_i| lets a tilted theta_i leave
// [-pi/2, pi/2].
//
// In two stages, since v depends on the parameters alone and theta_i on the
// fibre vertex: the normalisation of v, then the incidence's factors, then M
// at each theta_o.
template <typename T>
struct LongitudinalVariance {
  T inv_v;     // 1 / v
  T log_norm;  // log of M's normalisation: -log(v) - 1/v - log(1 - e^{-2/v})
};

template <typename T>
LongitudinalVariance<T> PrepareLongitudinal(const T& v) {
  using std::log;
  using std::log1p;
  const T inv_v = 1.0 / v;
  return {inv_v, -log(v) - inv_v - log1p(-ExpOrZero(-2.0 * inv_v))};
}

// M's factors of the (tilted) incidence: sin(theta_i) / v and |cos(theta_i)| / v.
template <typename T>
struct LongitudinalIncidence {
  T log_norm, sin_over_v, cos_over_v;
};

template <typename T>
LongitudinalIncidence<T> PrepareLongitudinal(const LongitudinalVariance<T>& variance,
                                             const T& sin_i, const T& cos_i) {
  using std::abs;
  return {variance.log_norm, sin_i * variance.inv_v, abs(cos_i) * variance.inv_v};
}

template <typename T>
T Longitudinal(const LongitudinalIncidence<T>& m, double sin_o, double cos_o) {
  const T bessel_argument = m.cos_over_v * cos_o;
  const T exponent = m.log_norm - m.sin_over_v * sin_o;
  // log I0(x) <= |x|: skip the Bessel function where even that bound leaves M
  // below ExpOrZero's cut (the far side of narrow lobes, most evaluations).
  if (ScalarPart(exponent) + std::abs(ScalarPart(bessel_argument)) < -701.0) return T(0.0);
  return ExpOrZero(exponent + LogI0(bessel_argument));
}

template <typename T>
T Longitudinal(const T& v, const T& sin_i, const T& cos_i, double sin_o, double cos_o) {
  return Longitudinal(PrepareLongitudinal(PrepareLongitudinal(v), sin_i, cos_i), sin_o, cos_o);
}

// A Gaussian's standard deviation b with its normalisation constants.
template <typename T>
struct GaussianWidth {
  T norm;         // 1 / (sqrt(2 pi) b)
  T inv_two_var;  // 1 / (2 b^2)
};

template <typename T>
GaussianWidth<T> PrepareGaussian(const T& b) {
  return {kInvSqrtTwoPi / b, 1.0 / (2.0 * b * b)};
}

// Gaussian of standard deviation b, unit mass.
template <typename T>
T Gaussian(const T& x, const GaussianWidth<T>& b) {
  return b.norm * ExpOrZero(-(x * x) * b.inv_two_var);
}

// The azimuthal lobe of the spec: a Gaussian wrapped with three images, with
// the offset d first wrapped into [-pi, pi].
template <typename T>
T WrappedGaussian(const T& d, const GaussianWidth<T>& b) {
  const T dw = WrapPi(d);
  // An image (at distance 2 pi -+ |dw|) is skipped when it is below e^-40 of
  // the central term: invisible in double precision. Its log-ratio to the
  // central term is ((2 pi -+ x)^2 - x^2) / (2 b^2) = 4 pi (pi -+ x) / (2 b^2).
  const double x = std::abs(ScalarPart(dw)), inv_two_var = ScalarPart(b.inv_two_var);
  const double near_gap = 4.0 * kPi * (kPi - x) * inv_two_var;
  const double far_gap = 4.0 * kPi * (kPi + x) * inv_two_var;
  const double toward = ScalarPart(dw) >= 0.0 ? -kTwoPi : kTwoPi;  // the near image's shift
  T sum = Gaussian(dw, b);
  if (near_gap <= 40.0) sum = sum + Gaussian(dw + toward, b);
  if (far_gap <= 40.0) sum = sum + Gaussian(dw - toward, b);
  return sum;
}

template <typename T>
T WrappedGaussian(const T& d, const T& b) {
  return WrappedGaussian(d, PrepareGaussian(b));
}

// Mass of WrappedGaussian over [-pi, pi]: the normal mass within 3 pi.
inline double WrappedGaussianMass(double b) { return std::erf(3.0 * kPi / (b * std::sqrt(2.0))); }

// Unpolarised-per-component Fresnel reflectances r_s, r_p from index 1 into n,
// given both cosines.
template <typename T>
void FresnelDielectric(double cos_i, const T& cos_t, const T& n, T* r_s, T* r_p) {
  const T s = (cos_i - n * cos_t) / (cos_i + n * cos_t);
  const T p = (n * cos_i - cos_t) / (n * cos_i + cos_t);
  *r_s = s * s;
  *r_p = p * p;
}

}  // namespace hairceres
