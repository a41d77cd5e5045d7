// Shared helpers of the test suite.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>

#include "cost/parameter_block.h"
#include "render/fur_params.h"
#include "render/medulla_profiles.h"

namespace hairceres::testing {

// Uniform doubles from a fixed-seed engine; std:: distributions differ across
// standard libraries, the engine does not.
class TestRng {
 public:
  explicit TestRng(uint64_t seed) : engine_(seed) {}
  double Uniform() { return double(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  std::mt19937_64 engine_;
};

inline std::string TestCacheDir() {
  const char* env = std::getenv("HAIRCERES_CACHE_DIR");
  return env && *env ? std::string(env) : std::string(HAIRCERES_TEST_CACHE_DIR);
}

// The default experiment's medulla profiles, built once per process (and once
// per build folder, through the cache).
inline const MedullaProfiles& DefaultTestProfiles() {
  static const std::shared_ptr<const MedullaProfiles> profiles =
      MedullaProfiles::LoadOrBuild(MedullaSettings{}, DefaultMedullaRange(), TestCacheDir());
  return *profiles;
}

// Parameters drawn uniformly inside the bounds, `margin` (a fraction of each
// range) away from them.
inline FurParams<double> RandomParams(TestRng& rng, double margin = 0.0) {
  FurParams<double> p;
  for (int i = 0; i < kNumFurParams; ++i) {
    const ParamBounds& b = kFurParamBounds[i];
    p[i] = rng.Uniform(b.lower + margin * b.range(), b.upper - margin * b.range());
  }
  return p;
}

}  // namespace hairceres::testing
