#include "render/scene_setup.h"

#include <chrono>
#include <thread>

namespace hairceres {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

SceneSetup SetUpScene(const std::string& scene_path, int threads,
                      const MedullaRange& medulla_range, const KnownParams& known,
                      const CancelCheck& cancelled) {
  SceneSetup s;
  s.threads = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
  auto t = std::chrono::steady_clock::now();
  s.scene = LoadScene(scene_path);
  Groom groom = BuildGroom(s.scene.groom);
  s.seconds["groom"] = Seconds(t);
  t = std::chrono::steady_clock::now();
  FiberSceneOptions options;
  options.device_config = "threads=" + std::to_string(s.threads);
  s.fibers = std::make_unique<FiberScene>(std::move(groom), options);
  s.seconds["bvh"] = Seconds(t);
  s.effects = ResolveStaticEffects(s.scene, known);
  if (s.effects.medulla) {
    t = std::chrono::steady_clock::now();
    s.medulla = MedullaProfiles::LoadOrBuild(MedullaSettings{}, medulla_range, "", cancelled);
    s.seconds["medulla_profiles"] = Seconds(t);
  }
  if (NeedsPilot(s.effects)) {
    t = std::chrono::steady_clock::now();
    RunPilot(*s.fibers, s.scene, s.medulla.get(), known, s.threads, &s.effects, cancelled);
    s.seconds["pilot"] = Seconds(t);
    // The pilot may find that no lobe crosses the medulla.
    if (!s.effects.medulla) s.medulla.reset();
  }
  s.config = s.effects.Config(s.medulla.get());
  s.render_settings = s.effects.Settings();
  return s;
}

}  // namespace hairceres
