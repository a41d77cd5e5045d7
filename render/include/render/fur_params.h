// The ten parameters of the double-cylinder fur model, in the order of
// ../shared/spec/fur-model.md. Angles are in degrees, lengths in fiber radii.
#pragma once

#include <array>
#include <string_view>

namespace hairceres {

inline constexpr int kNumFurParams = 10;

enum FurParamIndex : int {
  kAlpha = 0,
  kBetaM = 1,
  kBetaN = 2,
  kEta = 3,
  kLayers = 4,
  kKappa = 5,
  kSigmaCA = 6,
  kSigmaMS = 7,
  kSigmaMA = 8,
  kG = 9,
};

inline constexpr std::array<std::string_view, kNumFurParams> kFurParamNames = {
    "alpha", "beta_m", "beta_n", "eta", "l", "kappa", "sigma_c_a", "sigma_m_s", "sigma_m_a", "g"};

// The parameter block, templated so that double and ceres::Jet share one
// evaluation path. Stored as an array so a Ceres parameter block maps onto it.
template <typename T>
struct FurParams {
  std::array<T, kNumFurParams> v{};

  T& operator[](int i) { return v[i]; }
  const T& operator[](int i) const { return v[i]; }

  const T& alpha() const { return v[kAlpha]; }      // degrees
  const T& beta_m() const { return v[kBetaM]; }     // degrees
  const T& beta_n() const { return v[kBetaN]; }     // degrees
  const T& eta() const { return v[kEta]; }
  const T& l() const { return v[kLayers]; }
  const T& kappa() const { return v[kKappa]; }
  const T& sigma_c_a() const { return v[kSigmaCA]; }  // 1/radius
  const T& sigma_m_s() const { return v[kSigmaMS]; }  // 1/radius
  const T& sigma_m_a() const { return v[kSigmaMA]; }  // 1/radius
  const T& g() const { return v[kG]; }

  static FurParams FromArray(const T* p) {
    FurParams out;
    for (int i = 0; i < kNumFurParams; ++i) out.v[i] = p[i];
    return out;
  }
};

// The seed experiment of the spec (table 2 of the paper).
inline FurParams<double> SeedTruth() {
  return {{0.70, 2.05, 3.75, 1.20, 1.79, 0.36, 0.41, 3.49, 0.00, 0.28}};
}
inline FurParams<double> SeedInitial() {
  return {{1.50, 3.00, 5.00, 1.49, 1.30, 0.65, 3.00, 2.50, 0.20, 0.40}};
}
inline FurParams<double> PaperEstimate() {
  return {{1.57, 2.85, 4.98, 1.18, 1.69, 0.49, 0.39, 2.27, 0.07, 0.12}};
}

}  // namespace hairceres
