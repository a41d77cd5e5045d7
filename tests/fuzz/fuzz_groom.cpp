// libFuzzer target: the groom file parsers, built twice: fuzz_hair (Cem
// Yuksel's .hair) and fuzz_tfx (TressFX, with HAIRCERES_FUZZ_TFX). Any input
// either parses into a groom that passes Groom::Validate() or throws
// GroomError; anything else (another exception, a crash, a sanitizer report)
// is a bug.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glog/logging.h>

#include "render/groom.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<unsigned char> bytes(data, data + size);
  try {
#ifdef HAIRCERES_FUZZ_TFX
    const hairceres::Groom groom = hairceres::ParseTfx(bytes, "fuzz.tfx");
#else
    const hairceres::Groom groom = hairceres::ParseHair(bytes, "fuzz.hair");
#endif
    CHECK_EQ(groom.Validate(), "");
  } catch (const hairceres::GroomError&) {
  }
  return 0;
}
