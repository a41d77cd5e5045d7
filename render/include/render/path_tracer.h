// A path tracer for fibres with the fur BCSDF: luminance, next-event
// estimation with multiple importance sampling, scattering between fibres up
// to a depth. It records each pixel's paths as a PathRecord, whose replay is
// the pixel estimate: in double for radiance, in a Jet for radiance and the
// ten derivatives. Sampling (and so every pdf and MIS weight) uses the
// parameters the paths are traced with; derivatives flow only through the
// BCSDF values.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "render/bcsdf.h"
#include "render/cancel.h"
#include "render/fiber_scene.h"
#include "render/lights.h"
#include "render/path_record.h"
#include "render/rng.h"
#include "render/scene.h"

namespace hairceres {

// What the tracer simulates besides the BCSDF's lobes and medulla
// (BcsdfConfig): render/effects.h resolves both from a scene.
struct RenderSettings {
  int max_depth = 4;  // scattering events on fibres per path
  // Off: next-event connections are not tested for occlusion (no shadow ray).
  bool shadow_rays = true;
  // Bit LightType: lights of the types not set emit nothing and are never
  // sampled.
  unsigned light_types = 0xf;
  // Occluded connections are recorded, flagged (PathOp::kOccluded), so that
  // a replay's EffectEnergy measures the light the shadows remove.
  bool record_occluded = false;
  // Rays leaving a fibre start this many radii away: the BCSDF already holds
  // everything that happens inside the fibre, so it must not be hit again.
  // Known problem: at grazing angles the chord 2r / cos(theta) is longer, so
  // a TT or TRT ray can hit its own fibre again; the fix that was tried, and
  // why it was reverted: docs/experiments/2026-12-14-effects.md.
  double exit_radii = 2.1;
};

// What a render did, summed over threads.
struct RenderCounters {
  uint64_t paths = 0;
  uint64_t camera_rays = 0;
  uint64_t continuation_rays = 0;
  uint64_t shadow_rays = 0;
  uint64_t fiber_vertices = 0;
  uint64_t light_connections = 0;    // unoccluded next-event connections
  uint64_t emission_hits = 0;        // BCSDF-sampled rays that reached a light
  // Continuation lobe chosen; the last entry counts defensive (uniform) directions.
  std::array<uint64_t, kNumLobes + 1> lobe_samples{};
  uint64_t occluded_shadow_rays = 0;

  void Add(const RenderCounters& o);
  uint64_t rays() const { return camera_rays + continuation_rays + shadow_rays; }
};

// The orthonormal fibre frame at a hit: u the tangent, e1 the direction back
// along the arriving ray projected on the normal plane (phi_i = 0), e2 = u x e1.
// In it the model's h is the negated FiberHit::h, so that the R lobe of h > 0
// lies at phi = -2 asin(h) as the spec has it.
struct FiberFrame {
  Eigen::Vector3d u, e1, e2;
  static FiberFrame At(const Eigen::Vector3d& tangent, const Eigen::Vector3d& toward_arrival);
  double Theta(const Eigen::Vector3d& d) const;
  double Phi(const Eigen::Vector3d& d) const;
  Eigen::Vector3d Direction(double theta, double phi) const;
};

// Traces the paths of one view. Immutable; TracePixel may run concurrently.
class PathTracer {
 public:
  PathTracer(const FiberScene& fibers, const View& view, int view_index, double background,
             const BcsdfConfig& config, const RenderSettings& settings);

  // Traces `spp` paths through pixel (x, y) at parameters p and appends them to
  // *record. Sample k of the pixel uses the stream HashSeed(seed, {view, y, x, k}),
  // so the result does not depend on threads or order. `cancelled` is polled
  // every kCancelGrain paths: once it returns true the pixel is left
  // incomplete (fewer than spp paths recorded) and false is returned.
  bool TracePixel(int x, int y, const FurParams<double>& p, int spp, uint64_t seed,
                  PathRecord* record, RenderCounters* counters,
                  const CancelCheck& cancelled = CancelCheck()) const;

  // Paths between two polls of TracePixel's `cancelled`: under a millisecond
  // of tracing on the default scene, and no measurable cost
  // (docs/experiments/2026-12-17-interrupt-latency.md).
  static constexpr int kCancelGrain = 64;

  const View& view() const { return view_; }

 private:
  void TracePath(const FurParams<double>& p, Rng& rng, double px, double py, PathRecord* record,
                 RenderCounters* counters) const;

  const FiberScene& fibers_;
  const View& view_;
  int view_index_;
  double background_;
  BcsdfConfig config_;
  RenderSettings settings_;
  std::vector<Light> lights_;  // the view's lights of the enabled types
  std::optional<LightSelector> light_selector_;  // none if no light is enabled
};

}  // namespace hairceres
