// Targets rendered at a known truth, cached on disk (under the user's cache
// folder, never the source tree) by everything that changes their pixels.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "render/fur_params.h"
#include "render/image_io.h"

namespace hairceres {

// What a rendered target depends on. Its text is the cache key: the scene
// file's text, the view, paths and seed, the simulated effects (they change
// the image) and the defensive share (it changes the noise realisation), and
// the truth. A change in how targets are rendered bumps the version.
struct TargetKey {
  std::string scene_text;
  int view = 0;
  int spp = 0;
  uint64_t seed = 0;
  std::string effects;     // ActiveEffects::Summary()
  double defensive = 0.0;  // BcsdfConfig::defensive()
  FurParams<double> truth;

  static constexpr const char* kVersion = "target-v4";
  std::string Text() const;
};

class TargetCache {
 public:
  explicit TargetCache(std::filesystem::path dir) : dir_(std::move(dir)) {}
  // <cache>/targets, the cache folder of MedullaProfiles::DefaultCacheDir().
  static TargetCache Default();

  std::filesystem::path PathOf(const TargetKey& key) const;
  // The cached image, or nothing when absent or unreadable (then it is
  // rendered again).
  std::optional<Image> Load(const TargetKey& key, int width, int height) const;
  // Returns an empty string, or why the image could not be cached.
  std::string Store(const TargetKey& key, const Image& image) const;

 private:
  std::filesystem::path dir_;
};

}  // namespace hairceres
