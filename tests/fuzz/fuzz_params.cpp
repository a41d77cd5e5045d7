// libFuzzer target: the parameter file parser. Any text either gives ten
// finite values inside their bounds (kappa may also be exactly 0: fibres
// without medulla) or throws ParamError; anything else is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glog/logging.h>

#include "cost/parameter_block.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const hairceres::FurParams<double> p =
        hairceres::ParseFurParams(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    for (int i = 0; i < hairceres::kNumFurParams; ++i) {
      CHECK(std::isfinite(p[i]));
      if (i == hairceres::kKappa && p[i] == 0.0) continue;  // no medulla
      CHECK_GE(p[i], hairceres::kFurParamBounds[i].lower);
      CHECK_LE(p[i], hairceres::kFurParamBounds[i].upper);
    }
  } catch (const hairceres::ParamError&) {
  }
  return 0;
}
