// Small helpers for uniform cubic B-splines (C2), used by the tabulated
// medulla profiles.
//
// Conventions. A uniform grid of n nodes sits at local coordinate u = 0..n-1.
// An interpolating spline on it has n + 2 coefficients c[-1..n], stored with
// the ghost c[-1] first (index k of the array holds c[k-1]). On the interval
// [i, i+1] (i in 0..n-2, t = u - i in [0, 1]) the value is
//   sum_{k=0..3} CubicBSplineWeights(t)[k] * c[i - 1 + k].
// The basis weights are templated on T so that ceres::Jet works; the
// derivative weights are plain doubles (the tables assemble Jet derivatives by
// the chain rule, which is cheaper than carrying Jets through a contraction).
#pragma once

#include <cmath>
#include <type_traits>
#include <vector>

#include "ceres/jet.h"
#include "glog/logging.h"
#include "render/scalar.h"

namespace hairceres {


// Weights of the four control points c[i-1], c[i], c[i+1], c[i+2] at local
// parameter t in [0, 1] of the interval [i, i+1]. They sum to 1 and are >= 0.
template <typename T>
inline void CubicBSplineWeights(const T& t, T w[4]) {
  const T t2 = t * t;
  const T t3 = t2 * t;
  const T omt = T(1.0) - t;
  w[0] = omt * omt * omt * (1.0 / 6.0);
  w[1] = (3.0 * t3 - 6.0 * t2 + 4.0) * (1.0 / 6.0);
  w[2] = (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) * (1.0 / 6.0);
  w[3] = t3 * (1.0 / 6.0);
}

// d/dt of CubicBSplineWeights.
inline void CubicBSplineDerivativeWeights(double t, double dw[4]) {
  const double omt = 1.0 - t;
  dw[0] = -0.5 * omt * omt;
  dw[1] = 1.5 * t * t - 2.0 * t;
  dw[2] = -1.5 * t * t + t + 0.5;
  dw[3] = 0.5 * t * t;
}

// The cardinal (centred) cubic B-spline B(x), support [-2, 2], integral 1.
inline double CardinalCubicBSpline(double x) {
  const double a = std::abs(x);
  if (a >= 2.0) return 0.0;
  if (a >= 1.0) {
    const double b = 2.0 - a;
    return b * b * b * (1.0 / 6.0);
  }
  return (4.0 - 6.0 * a * a + 3.0 * a * a * a) * (1.0 / 6.0);
}

// Its cumulative distribution function, piecewise quartic, C(-2) = 0, C(2) = 1.
inline double CardinalCubicBSplineCdf(double x) {
  if (x <= -2.0) return 0.0;
  if (x >= 2.0) return 1.0;
  if (x <= -1.0) {
    const double b = x + 2.0;
    return b * b * b * b * (1.0 / 24.0);
  }
  if (x <= 0.0) {
    // C(-1) = 1/24 plus the antiderivative of (4 - 6 y^2 - 3 y^3) / 6 from -1.
    const double f = (4.0 * x - 2.0 * x * x * x - 0.75 * x * x * x * x) / 6.0;
    const double f_m1 = -2.75 / 6.0;
    return 1.0 / 24.0 + (f - f_m1);
  }
  return 1.0 - CardinalCubicBSplineCdf(-x);
}

// Samples x with density CardinalCubicBSpline by inverting its CDF at u in
// [0, 1] (Newton steps safeguarded by bisection; the CDF is strictly
// increasing on (-2, 2)).
inline double SampleCardinalCubicBSpline(double u) {
  if (u <= 0.0) return -2.0;
  if (u >= 1.0) return 2.0;
  // Exact inversion on the outer pieces, Newton on the inner ones.
  if (u <= 1.0 / 24.0) return std::pow(24.0 * u, 0.25) - 2.0;
  if (u >= 23.0 / 24.0) return 2.0 - std::pow(24.0 * (1.0 - u), 0.25);
  double lo = -1.0, hi = 1.0;
  double x = 2.0 * u - 1.0;  // rough start, refined below
  for (int it = 0; it < 50; ++it) {
    const double f = CardinalCubicBSplineCdf(x) - u;
    if (f > 0.0) {
      hi = x;
    } else {
      lo = x;
    }
    if (std::abs(f) < 1e-15 || hi - lo < 1e-15) break;
    const double pdf = CardinalCubicBSpline(x);
    double next = x - f / pdf;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    x = next;
  }
  return x;
}

// Interpolating coefficients with natural end conditions
// c[-1] - 2 c[0] + c[1] = 0 and c[n-2] - 2 c[n-1] + c[n] = 0, so that the
// spline's second derivative vanishes at both ends. Reads v[k * in_stride],
// k < n, writes n + 2 coefficients to c[k * out_stride] (ghost first).
// n == 1 writes the single value (a constant dimension, no ghosts).
inline void InterpolatingCubicBSplineCoefficients(const double* v, int n, int in_stride,
                                                  double* c, int out_stride) {
  CHECK_GE(n, 1);
  if (n == 1) {
    c[0] = v[0];
    return;
  }
  auto C = [&](int k) -> double& { return c[(k + 1) * out_stride]; };
  // Interpolation at node k: (c[k-1] + 4 c[k] + c[k+1]) / 6 = v[k]. With the
  // natural end condition this gives c[0] = v[0] and c[n-1] = v[n-1]; the
  // interior unknowns solve a tridiagonal system (1, 4, 1) (Thomas algorithm).
  C(0) = v[0];
  C(n - 1) = v[(n - 1) * in_stride];
  const int m = n - 2;
  if (m > 0) {
    std::vector<double> cp(m), dp(m);
    for (int k = 0; k < m; ++k) {
      double rhs = 6.0 * v[(k + 1) * in_stride];
      if (k == 0) rhs -= C(0);
      if (k == m - 1) rhs -= C(n - 1);
      const double denom = (k == 0) ? 4.0 : 4.0 - cp[k - 1];
      cp[k] = 1.0 / denom;
      dp[k] = (k == 0 ? rhs : rhs - dp[k - 1]) / denom;
    }
    C(m) = dp[m - 1];
    for (int k = m - 2; k >= 0; --k) C(k + 1) = dp[k] - cp[k] * C(k + 2);
  }
  C(-1) = 2.0 * C(0) - C(1);
  C(n) = 2.0 * C(n - 1) - C(n - 2);
}

// Locates u on a grid of n >= 2 nodes, clamping it into [0, n-1]. Returns the
// interval index i in [0, n-2] and t in [0, 1]; *inside is false if u was
// clamped (then the derivative with respect to u is zero).
inline int LocateCubicBSplineInterval(double u, int n, double* t, bool* inside) {
  *inside = true;
  if (!(u > 0.0)) {  // also catches NaN
    *inside = (u == 0.0);
    *t = 0.0;
    return 0;
  }
  if (u >= n - 1) {
    *inside = (u == n - 1);
    *t = 1.0;
    return n - 2;
  }
  int i = static_cast<int>(u);
  if (i > n - 2) i = n - 2;
  *t = u - i;
  return i;
}

// Evaluates an interpolating spline with coefficients from
// InterpolatingCubicBSplineCoefficients (contiguous, ghost first) at u,
// clamped into [0, n-1]. For tests and tools; the tables use their own
// contractions.
inline double EvalInterpolatingCubicBSpline(const double* c, int n, double u) {
  if (n == 1) return c[0];
  double t;
  bool inside;
  const int i = LocateCubicBSplineInterval(u, n, &t, &inside);
  double w[4];
  CubicBSplineWeights(t, w);
  return w[0] * c[i] + w[1] * c[i + 1] + w[2] * c[i + 2] + w[3] * c[i + 3];
}

}  // namespace hairceres
