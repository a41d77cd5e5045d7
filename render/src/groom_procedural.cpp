// Deterministic procedural grooms. All randomness comes from GroomRng so
// that a seed produces the same groom with any standard library (std::
// distributions are implementation-defined).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glog/logging.h>

#include "render/groom.h"
#include "render/rng.h"

namespace hairceres {
namespace {

constexpr float kPi = 3.14159265358979323846f;

// The project's generator, in float for geometry.
class GroomRng {
 public:
  explicit GroomRng(uint64_t seed) : rng_(seed) {}
  // In [0, 1): a double just below 1 must not round up to 1.0f.
  float Uniform() { return std::min(static_cast<float>(rng_.Uniform()), 0x1.fffffep-1f); }
  float Uniform(float lo, float hi) { return lo + (hi - lo) * Uniform(); }

 private:
  Rng rng_;
};

Eigen::Vector3f UniformSphere(GroomRng& rng) {
  const float z = 1.0f - 2.0f * rng.Uniform();
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * rng.Uniform();
  return {r * std::cos(phi), r * std::sin(phi), z};
}

// Orthonormal basis around unit n (Duff et al. 2017, "Building an
// Orthonormal Basis, Revisited").
void Basis(const Eigen::Vector3f& n, Eigen::Vector3f* b1, Eigen::Vector3f* b2) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float b = n.x() * n.y() * a;
  *b1 = Eigen::Vector3f(1.0f + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
  *b2 = Eigen::Vector3f(b, sign + n.y() * n.y() * a, -n.y());
}

// One unclumped fur strand: grows along the unit normal n from root, with a
// helix whose radius ramps up from zero at the root (so the root stays put).
struct StrandShape {
  Eigen::Vector3f root, n, b1, b2;
  float length = 0.0f;
  float phase = 0.0f;

  Eigen::Vector3f At(float t, const FurBallOptions& o) const {
    const float theta = 2.0f * kPi * o.curl_turns * t + phase;
    const float curl_radius = o.curl * length * t;
    return root + n * (length * t) + curl_radius * (std::cos(theta) * b1 + std::sin(theta) * b2);
  }
};

// The direction a strand rooted at normal n grows in: tilted from n by
// lean_deg toward the south pole (at the poles, toward any tangent).
Eigen::Vector3f GrowthDirection(const Eigen::Vector3f& n, const FurBallOptions& o) {
  if (o.lean_deg <= 0.0f) return n;
  Eigen::Vector3f down = -Eigen::Vector3f::UnitY() + n.y() * n;
  if (down.squaredNorm() < 1e-8f) down = n.unitOrthogonal();
  const float lean = o.lean_deg * kPi / 180.0f;
  return (std::cos(lean) * n + std::sin(lean) * down.normalized()).normalized();
}

StrandShape RandomStrandShape(const Eigen::Vector3f& normal, float length, const FurBallOptions& o,
                              GroomRng& rng) {
  StrandShape s;
  const Eigen::Vector3f n = GrowthDirection(normal, o);
  s.n = n;
  Basis(n, &s.b1, &s.b2);
  s.root = o.sphere_radius * normal;
  s.length = length;
  s.phase = 2.0f * kPi * rng.Uniform();
  return s;
}

}  // namespace

Groom MakeStraightSwatch(const StraightSwatchOptions& o) {
  CHECK_GE(o.num_strands, 1);
  CHECK_GE(o.points_per_strand, 2);
  CHECK_GT(o.length, 0.0f);
  CHECK_GT(o.radius, 0.0f);
  GroomRng rng(o.seed);
  Groom groom;
  groom.default_radius = o.radius;
  const float spacing = o.width / static_cast<float>(o.num_strands);
  std::vector<Eigen::Vector3f> points(o.points_per_strand);
  for (int s = 0; s < o.num_strands; ++s) {
    const float x = -0.5f * o.width + spacing * (static_cast<float>(s) + 0.5f + o.jitter * (rng.Uniform() - 0.5f));
    const float z = o.depth * (rng.Uniform() - 0.5f);
    for (int i = 0; i < o.points_per_strand; ++i) {
      const float t = static_cast<float>(i) / static_cast<float>(o.points_per_strand - 1);
      points[i] = Eigen::Vector3f(x, o.length * t, z);
    }
    groom.AddStrand(points);
  }
  return groom;
}

Groom MakeFurBall(const FurBallOptions& o) {
  CHECK_GE(o.num_strands, 1);
  CHECK_GE(o.points_per_strand, 2);
  CHECK_GE(o.num_clumps, 1);
  CHECK_GT(o.sphere_radius, 0.0f);
  CHECK_GT(o.length, 0.0f);
  CHECK_GT(o.radius, 0.0f);
  CHECK_GE(o.length_jitter, 0.0f);
  CHECK_LT(o.length_jitter, 1.0f);
  GroomRng rng(o.seed);

  // Guide strands, one per clump.
  std::vector<StrandShape> guides;
  guides.reserve(o.num_clumps);
  for (int c = 0; c < o.num_clumps; ++c) guides.push_back(RandomStrandShape(UniformSphere(rng), o.length, o, rng));

  Groom groom;
  groom.default_radius = o.radius;
  std::vector<Eigen::Vector3f> points(o.points_per_strand);
  for (int s = 0; s < o.num_strands; ++s) {
    const Eigen::Vector3f n = UniformSphere(rng);
    const float length = o.length * (1.0f + o.length_jitter * (2.0f * rng.Uniform() - 1.0f));
    const StrandShape shape = RandomStrandShape(n, length, o, rng);
    // Nearest guide by angle; O(strands * clumps) is fine at these sizes.
    int best = 0;
    for (int c = 1; c < o.num_clumps; ++c) {
      if (guides[c].n.dot(n) > guides[best].n.dot(n)) best = c;
    }
    StrandShape guide = guides[best];
    guide.length = length;  // clump toward the guide's shape at this strand's length
    for (int i = 0; i < o.points_per_strand; ++i) {
      const float t = static_cast<float>(i) / static_cast<float>(o.points_per_strand - 1);
      const Eigen::Vector3f p = shape.At(t, o);
      // Clumping weight grows from 0 at the root to `clumping` at the tip.
      points[i] = p + (o.clumping * t) * (guide.At(t, o) - p);
    }
    groom.AddStrand(points);
  }
  return groom;
}

}  // namespace hairceres
