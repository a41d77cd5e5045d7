// The scalar types the templated model runs on: double, and ceres::Jet for
// forward-mode derivatives.
#pragma once

#include <type_traits>

#include <ceres/jet.h>

namespace hairceres {

template <typename T>
struct IsJet : std::false_type {};
template <typename T, int N>
struct IsJet<ceres::Jet<T, N>> : std::true_type {};

// The value part of a scalar, for branching and lookups.
inline double ScalarPart(double x) { return x; }
template <int N>
inline double ScalarPart(const ceres::Jet<double, N>& x) {
  return x.a;
}

}  // namespace hairceres
