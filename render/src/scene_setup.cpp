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
                      const MedullaRange& medulla_range) {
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
  t = std::chrono::steady_clock::now();
  s.medulla = MedullaProfiles::LoadOrBuild(MedullaSettings{}, medulla_range);
  s.seconds["medulla_profiles"] = Seconds(t);
  s.config = BcsdfConfig{s.medulla.get(), kAllLobes};
  s.render_settings.max_depth = s.scene.effects.max_depth;
  return s;
}

}  // namespace hairceres
