// False-colour images of scalar maps (the reports' error maps): viridis.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace hairceres {

// The map (viridis, sRGB components in [0, 1]) at t in [0, 1].
std::array<double, 3> ColourMap(double t);

// Writes `values` (width x height) as a colour-mapped PNG, 0 .. max to the
// map's ends (values above max saturate). Throws ImageError.
void WriteColourMapPng(const std::string& path, const std::vector<double>& values, int width, int height,
                       double max);

}  // namespace hairceres
