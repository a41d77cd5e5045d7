#include "render/colour_map.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

#include "render/image_io.h"

namespace hairceres {

std::array<double, 3> ColourMap(double t) {
  // Viridis at nine stops, linearly interpolated.
  static constexpr double kStops[9][3] = {
      {0.267, 0.005, 0.329}, {0.283, 0.141, 0.458}, {0.254, 0.265, 0.530},
      {0.207, 0.372, 0.553}, {0.164, 0.471, 0.558}, {0.128, 0.567, 0.551},
      {0.135, 0.659, 0.518}, {0.478, 0.821, 0.318}, {0.993, 0.906, 0.144}};
  t = std::clamp(std::isfinite(t) ? t : 1.0, 0.0, 1.0) * 8.0;
  const int i = std::min(7, int(t));
  const double f = t - i;
  return {kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]),
          kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]),
          kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2])};
}

void WriteColourMapPng(const std::string& path, const std::vector<double>& values, int width, int height,
                       double max) {
  CHECK_EQ(values.size(), size_t(width) * height);
  Image image(width, height, {"R", "G", "B"});
  // WriteImage applies the sRGB curve to colour channels: store linear values
  // that it maps back to the map's sRGB colours.
  auto linear = [](double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); };
  for (size_t k = 0; k < values.size(); ++k) {
    const auto c = ColourMap(max > 0.0 ? values[k] / max : 0.0);
    for (int ch = 0; ch < 3; ++ch) image.pixels[k * 3 + ch] = float(linear(c[ch]));
  }
  WriteImage(path, image);
}

}  // namespace hairceres
