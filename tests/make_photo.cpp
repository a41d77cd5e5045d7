// hairceres_make_photo: a synthetic photograph from a render, as a camera
// would take it, for the photo-fitting tests and measurements: the render
// scaled by an exposure, with sensor-like noise (shot noise proportional to
// the signal, plus read noise), clipped, sRGB-encoded to 8 bits; a rectangle
// replaced by clutter (not fur), and the mask that leaves it out.
//
//   hairceres_make_photo --in render.exr --exposure S --out photo.png --mask mask.png
//                        [--shot K] [--read R] [--clutter x0,y0,x1,y1] [--seed N]
//
// The noise of a value v is Gaussian with variance K v + R^2 (K = 0.0005, R =
// 0.002 by default: a bright pixel has about 2% noise); clutter is uniform in
// [0, 1] over the rectangle [x0, x1) x [y0, y1).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "render/image_io.h"
#include "render/rng.h"

namespace {

struct PhotoOptions {
  std::string in, out, mask;
  double exposure = 1.0, shot = 0.0005, read = 0.002;
  int clutter[4] = {0, 0, 0, 0};
  uint64_t seed = 1;
};

bool Parse(int argc, char** argv, PhotoOptions* o) {
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--in") o->in = value;
    else if (key == "--out") o->out = value;
    else if (key == "--mask") o->mask = value;
    else if (key == "--exposure") o->exposure = std::atof(value.c_str());
    else if (key == "--shot") o->shot = std::atof(value.c_str());
    else if (key == "--read") o->read = std::atof(value.c_str());
    else if (key == "--seed") o->seed = std::strtoull(value.c_str(), nullptr, 10);
    else if (key == "--clutter") {
      std::istringstream s(value);
      char comma = 0;
      s >> o->clutter[0] >> comma >> o->clutter[1] >> comma >> o->clutter[2] >> comma >> o->clutter[3];
      if (!s) return false;
    } else {
      return false;
    }
  }
  return !o->in.empty() && !o->out.empty() && !o->mask.empty() && o->exposure > 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hairceres;
  PhotoOptions o;
  if (argc % 2 != 1 || !Parse(argc, argv, &o)) {
    std::fprintf(stderr, "usage: hairceres_make_photo --in render.exr --exposure S --out photo.png --mask mask.png "
                         "[--shot K] [--read R] [--clutter x0,y0,x1,y1] [--seed N]\n");
    return 2;
  }
  try {
    const Image render = ReadLuminanceImage(o.in, 0, 0);
    Rng rng(HashSeed(o.seed, {0x9407}));
    Image photo(render.width, render.height, {"Y"}), mask(render.width, render.height, {"Y"});
    int clipped = 0;
    double brightest = 0.0;
    for (int y = 0; y < render.height; ++y) {
      for (int x = 0; x < render.width; ++x) {
        const bool clutter = x >= o.clutter[0] && x < o.clutter[2] && y >= o.clutter[1] && y < o.clutter[3];
        const double v = o.exposure * render.at(x, y);
        // Box-Muller from two uniforms.
        const double u1 = std::max(1e-12, rng.Uniform(0.0, 1.0)), u2 = rng.Uniform(0.0, 1.0);
        const double gauss = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
        const double noisy = v + gauss * std::sqrt(o.shot * v + o.read * o.read);
        if (!clutter) {
          clipped += noisy > 1.0;
          brightest = std::max(brightest, v);
        }
        photo.at(x, y) = float(clutter ? rng.Uniform(0.0, 1.0) : std::clamp(noisy, 0.0, 1.0));
        mask.at(x, y) = clutter ? 0.0f : 1.0f;
      }
    }
    // WriteImage's PNG is 8-bit sRGB, clipped to [0, 1].
    WriteImage(o.out, photo);
    WriteImage(o.mask, mask);
    // Clipped pixels bias a fit: say how many there are.
    std::printf("%s: brightest fur pixel %.3f, %d pixel(s) clipped\n", o.out.c_str(), brightest, clipped);
  } catch (const ImageError& e) {
    std::fprintf(stderr, "hairceres_make_photo: %s\n", e.what());
    return 2;
  }
  return 0;
}
