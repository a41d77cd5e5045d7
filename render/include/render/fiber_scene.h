// Ray queries against a groom, on top of Embree 3 curve geometry.
//
// Curve type: round linear (RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE: cones
// joined by spheres, i.e. the radius-r tube around the polyline), chosen by
// measurement (tests/bench_fiber_scene.cpp; the figures are in
// docs/experiments/2026-12-14-curve-type.md). Linear curves build faster, use
// less memory and trace more rays per second than cubic ones, and the grooms
// are polylines already. Ribbons turn to face each ray, so rays leaving a
// fibre would see another surface than the ray that arrived, while the
// double-cylinder BCSDF assumes a circular cross-section; cone curves leave a
// wedge open on the outside of every bend and have no end caps.
//
// Embree's curve intersectors use absolute epsilons, which for 30 um fibres
// in metres report hits well off the axis at joints: FiberScene hands Embree
// the groom recentred and scaled by a power of two (EmbreeScale in
// fiber_scene.cpp). And Embree's u is not where the ray passes closest to the
// axis, so h (see FiberHit) is computed here from the ray and the axis.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "render/groom.h"

namespace hairceres {

// Embree errors (device creation, buffer setup, scene commit) are reported
// through the device error callback and rethrown as this, with Embree's code
// and message.
class FiberSceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How strands are handed to Embree. Linear types use the groom polyline as
// is; cubic types use its points as Catmull-Rom / B-spline control points,
// with one reflected phantom point added at each end (2 p0 - p1) so the curve
// starts and ends at the first and last points.
enum class FiberCurveType {
  kRoundLinear,      // RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE: cones + sphere joints
  kConeLinear,       // RTC_GEOMETRY_TYPE_CONE_LINEAR_CURVE: cones, no joints
  kFlatLinear,       // RTC_GEOMETRY_TYPE_FLAT_LINEAR_CURVE: ray-facing ribbons
  kRoundCatmullRom,  // RTC_GEOMETRY_TYPE_ROUND_CATMULL_ROM_CURVE
  kFlatCatmullRom,   // RTC_GEOMETRY_TYPE_FLAT_CATMULL_ROM_CURVE
  kRoundBSpline,     // RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE
  kFlatBSpline,      // RTC_GEOMETRY_TYPE_FLAT_BSPLINE_CURVE
};
const char* FiberCurveTypeName(FiberCurveType type);
bool IsLinear(FiberCurveType type);
bool IsRound(FiberCurveType type);  // a tube (round or cone), not a ribbon

enum class FiberBuildQuality { kLow, kMedium, kHigh };

struct FiberSceneOptions {
  FiberCurveType curve_type = FiberCurveType::kRoundLinear;
  FiberBuildQuality build_quality = FiberBuildQuality::kMedium;
  bool robust = false;        // RTC_SCENE_FLAG_ROBUST (slower, fewer cracks)
  bool compact = false;       // RTC_SCENE_FLAG_COMPACT (less memory, slower)
  std::string device_config;  // rtcNewDevice config, e.g. "threads=1"
};

struct FiberHit {
  float t = 0.0f;            // ray parameter, in units of |dir|
  Eigen::Vector3f position;  // origin + t * dir, on the surface Embree hit
  // Unit fiber tangent at c (below), pointing from root to tip.
  Eigen::Vector3f tangent;
  // Unit geometric normal from Embree: outward for round and cone curves; for
  // flat ribbons, the ribbon normal turned to face the ray origin.
  Eigen::Vector3f normal;
  // Signed offset across the fiber's projected width, in [-1, 1]. Let c be
  // the point of the fiber axis closest to the ray line (searched on the hit
  // segment and its two neighbours; for cubic curves, Newton-refined from
  // Embree's u), tangent the unit axis direction there, radius the fiber
  // radius there, and w = (o - c) minus its component along dir (the
  // perpendicular from the axis to the ray). Then
  //   h = sign(dot(w, cross(dir, tangent))) * |w| / radius.
  // On a straight stretch w is parallel to cross(dir, tangent), so this is
  //   h = dot(o - c, normalize(cross(dir, tangent))) / radius,
  // the offset of the hit point from the axis along cross(dir, tangent) =
  // cross(tangent, -dir), projected on the plane normal to the tangent.
  // Looking along the ray with the tangent pointing up, h > 0 on the right;
  // mirroring the view (or reversing the strand) flips the sign. At joints
  // and end caps |w| is still the true distance, so |h| <= 1 exactly where
  // the ray meets the radius-r tube around the axis. h depends on the ray and
  // axis only, not on where on the (round or flat) surface Embree put the
  // hit, and is computed in double so a distant origin costs no precision.
  // It is 0 for a ray parallel to the fiber (undefined there).
  float h = 0.0f;
  float radius = 0.0f;     // fiber radius at c
  float segment_u = 0.0f;  // parameter of c on `segment`, in [0, 1]
  int strand = -1;         // index into the groom's strands
  // Segment within the strand that holds c: points [segment, segment + 1].
  // Usually the primitive Embree hit; a neighbour when an oblique ray enters
  // one segment's tube and passes closest to the next one's axis.
  int segment = -1;
};

struct FiberRay {
  Eigen::Vector3f origin;
  Eigen::Vector3f dir;  // need not be unit; t is in units of |dir|
  float tnear = 0.0f;
  float tfar = std::numeric_limits<float>::infinity();
};

// An Embree device + scene built from a groom. Immutable after construction;
// Intersect/Occluded may be called concurrently from any number of threads
// (each call uses its own RTCIntersectContext on the stack, and rtcIntersect1
// on a committed scene is thread-safe). Rays and hits are in groom units.
class FiberScene {
 public:
  explicit FiberScene(Groom groom, const FiberSceneOptions& options = {});
  ~FiberScene();
  FiberScene(const FiberScene&) = delete;
  FiberScene& operator=(const FiberScene&) = delete;

  std::optional<FiberHit> Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                                    float tnear = 0.0f,
                                    float tfar = std::numeric_limits<float>::infinity()) const;
  bool Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear = 0.0f,
                float tfar = std::numeric_limits<float>::infinity()) const;
  std::optional<FiberHit> Intersect(const FiberRay& ray) const {
    return Intersect(ray.origin, ray.dir, ray.tnear, ray.tfar);
  }

  // Traces rays in parallel (TBB); (*hits)[i] answers rays[i].
  void IntersectMany(const std::vector<FiberRay>& rays, std::vector<std::optional<FiberHit>>* hits) const;
  // (*occluded)[i] = Occluded(rays[i]); char rather than bool for thread-safe writes.
  void OccludedMany(const std::vector<FiberRay>& rays, std::vector<char>* occluded) const;

  const Groom& groom() const { return groom_; }
  const FiberSceneOptions& options() const { return options_; }
  // Embree's bounds of the committed scene.
  Eigen::AlignedBox3f bounds() const;
  // Wall time of rtcCommitScene (the BVH build), seconds.
  double build_seconds() const;
  // Bytes Embree had allocated for this device after the build (geometry
  // buffers + BVH), from its memory monitor callback.
  std::ptrdiff_t embree_bytes() const;

 private:
  struct Impl;
  FiberHit MakeHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t, unsigned prim_id,
                   float u, const Eigen::Vector3f& ng) const;
  int ClosestLinearSegment(int strand, int segment, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                           double* s) const;

  Groom groom_;
  FiberSceneOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hairceres
