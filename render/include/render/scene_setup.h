// Loading a scene into what rendering needs: the groom in Embree, the medulla
// profiles, the BCSDF configuration, with the seconds each step took.
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "render/bcsdf.h"
#include "render/effects.h"
#include "render/fiber_scene.h"
#include "render/medulla_profiles.h"
#include "render/path_tracer.h"
#include "render/scene.h"

namespace hairceres {

struct SceneSetup {
  SceneDescription scene;
  ActiveEffects effects;  // config and render_settings follow them
  std::unique_ptr<FiberScene> fibers;
  std::shared_ptr<const MedullaProfiles> medulla;
  BcsdfConfig config;
  RenderSettings render_settings;
  int threads = 1;
  nlohmann::json seconds = nlohmann::json::object();  // per phase
};

// Throws SceneError or GroomError (bad scene or groom file) naming the file.
// The effects are resolved from the scene and `known` (a pilot render at
// known.values decides what is left "auto"; render/effects.h). The medulla
// profiles, built only with the medulla, cover `medulla_range`
// (DefaultMedullaRange(): all the parameter bounds can reach). The medulla
// profiles' build and the pilot poll `cancelled` and throw Interruption.
SceneSetup SetUpScene(const std::string& scene_path, int threads,
                      const MedullaRange& medulla_range = DefaultMedullaRange(),
                      const KnownParams& known = KnownParams{},
                      const CancelCheck& cancelled = CancelCheck());

}  // namespace hairceres
