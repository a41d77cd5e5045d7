// Scalar building blocks of the fur BCSDF, templated so that double and
// ceres::Jet<double, N> run the same source. Every function here is smooth in
// its parameter-dependent arguments wherever the model is, and never yields a
// NaN derivative at the ends of a domain (see the spec's hard regions).
#pragma once

#include <cmath>

#include <ceres/jet.h>

namespace hairceres {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kInvSqrtTwoPi = 0.39894228040143267794;
inline constexpr double kDegToRad = kPi / 180.0;

// The value part of a scalar, for branching and lookups.
inline double ScalarPart(double x) { return x; }
template <int N>
inline double ScalarPart(const ceres::Jet<double, N>& x) {
  return x.a;
}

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
  const T x = abs(x_in);  // I0 is even; its log has zero slope at 0.
  if (ScalarPart(x) <= 12.0) {
    const T q = x * x * 0.25;
    T sum(1.0);
    T term(1.0);
    for (int k = 1; k <= 24; ++k) {
      term = term * q / double(k * k);
      sum = sum + term;
    }
    return log(sum);
  }
  // I0(x) ~ e^x / sqrt(2 pi x) * sum_k a_k / x^k, a_k = a_{k-1} (2k-1)^2 / (8k).
  const T inv = 1.0 / x;
  T sum(1.0);
  T term(1.0);
  for (int k = 1; k <= 10; ++k) {
    term = term * inv * (double((2 * k - 1) * (2 * k - 1)) / double(8 * k));
    sum = sum + term;
  }
  return x - 0.5 * log(kTwoPi * x) + log(sum);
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
template <typename T, typename U>
T Longitudinal(const T& v, const T& sin_i, const T& cos_i, const U& sin_o, const U& cos_o) {
  using std::abs;
  using std::exp;
  using std::log;
  using std::log1p;
  const T inv_v = 1.0 / v;
  const T log_norm = -log(v) - inv_v - log1p(-exp(-2.0 * inv_v));
  return exp(log_norm - sin_i * sin_o * inv_v + LogI0(abs(cos_i) * cos_o * inv_v));
}

// Gaussian of standard deviation b, unit mass.
template <typename T>
T Gaussian(const T& x, const T& b) {
  using std::exp;
  return kInvSqrtTwoPi / b * exp(-(x * x) / (2.0 * b * b));
}

// The azimuthal lobe of the spec: a Gaussian wrapped with three images, with
// the offset d first wrapped into [-pi, pi].
template <typename T>
T WrappedGaussian(const T& d, const T& b) {
  const T dw = WrapPi(d);
  return Gaussian(dw - kTwoPi, b) + Gaussian(dw, b) + Gaussian(dw + kTwoPi, b);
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
