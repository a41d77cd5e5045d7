// Exposure: each view's render is scaled by it before it meets the target (a
// photo's unknown scale: exposure, aperture, ISO, the lights' true power).
// Views of one group share one fitted exposure; LM and Adam fit it in log
// space, jointly with the ten parameters.
#pragma once

#include <string>
#include <vector>

namespace hairceres {

// One exposure per view (views of one group hold the same value).
using Exposures = std::vector<double>;

struct ExposureGroup {
  std::string name;
  bool fitted = false;
  double start = 1.0;  // a fixed group's value; a fitted one's first guess before the first subset
  std::vector<int> views;
};

// The fitted exposures' bounds: wide, since a photo's scale against the
// renderer's units may be anything.
inline constexpr double kMinExposure = 1e-6, kMaxExposure = 1e6;

}  // namespace hairceres
