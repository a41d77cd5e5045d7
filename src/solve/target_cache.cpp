#include "solve/target_cache.h"

#include <iomanip>
#include <sstream>

#include <glog/logging.h>

#include "render/medulla_profiles.h"

namespace hairceres {
namespace {

std::string HexHash(const std::string& text) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

}  // namespace

std::string TargetKey::Text() const {
  std::ostringstream key;
  key << kVersion << "|" << scene_text << "|" << view << "|" << spp << "|" << seed << "|" << effects
      << "|defensive " << std::setprecision(17) << defensive;
  for (int i = 0; i < kNumFurParams; ++i) key << "|" << std::setprecision(17) << truth[i];
  return key.str();
}

TargetCache TargetCache::Default() {
  return TargetCache(std::filesystem::path(MedullaProfiles::DefaultCacheDir()) / "targets");
}

std::filesystem::path TargetCache::PathOf(const TargetKey& key) const {
  return dir_ / ("target_" + HexHash(key.Text()) + ".exr");
}

std::optional<Image> TargetCache::Load(const TargetKey& key, int width, int height) const {
  const std::filesystem::path path = PathOf(key);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  try {
    return ReadLuminanceImage(path.string(), width, height);
  } catch (const ImageError&) {
    LOG(WARNING) << "Re-rendering the unreadable cached target " << path;
    return std::nullopt;
  }
}

std::string TargetCache::Store(const TargetKey& key, const Image& image) const {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  try {
    WriteImage(PathOf(key).string(), image);
    return "";
  } catch (const ImageError& err) {
    return err.what();
  }
}

}  // namespace hairceres
