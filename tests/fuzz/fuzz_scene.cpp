// libFuzzer target: the scene file parser. Any text either parses into a
// scene whose cameras give finite unit rays, or throws SceneError; anything
// else is a bug. The groom itself is not built (a valid file may ask for 1e8
// procedural points).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <glog/logging.h>

#include "render/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const hairceres::SceneDescription scene = hairceres::ParseSceneText(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz.json", "/fuzz");
    CHECK(!scene.views.empty());
    for (const hairceres::View& view : scene.views) {
      CHECK(!view.lights.empty());
      const hairceres::Camera& c = view.camera;
      for (const auto& [x, y] : {std::pair{0.0, 0.0}, std::pair{0.5 * c.width, 0.5 * c.height},
                                 std::pair{double(c.width), double(c.height)}}) {
        const hairceres::Ray ray = c.GenerateRay(x, y);
        CHECK(ray.origin.allFinite() && ray.dir.allFinite());
        CHECK_NEAR(ray.dir.norm(), 1.0, 1e-9);
      }
    }
  } catch (const hairceres::SceneError&) {
  }
  return 0;
}
