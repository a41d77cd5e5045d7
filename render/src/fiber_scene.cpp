#include "render/fiber_scene.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>

#include <embree3/rtcore.h>
#include <glog/logging.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace hairceres {
namespace {

RTCGeometryType EmbreeType(FiberCurveType type) {
  switch (type) {
    case FiberCurveType::kRoundLinear: return RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE;
    case FiberCurveType::kConeLinear: return RTC_GEOMETRY_TYPE_CONE_LINEAR_CURVE;
    case FiberCurveType::kFlatLinear: return RTC_GEOMETRY_TYPE_FLAT_LINEAR_CURVE;
    case FiberCurveType::kRoundCatmullRom: return RTC_GEOMETRY_TYPE_ROUND_CATMULL_ROM_CURVE;
    case FiberCurveType::kFlatCatmullRom: return RTC_GEOMETRY_TYPE_FLAT_CATMULL_ROM_CURVE;
    case FiberCurveType::kRoundBSpline: return RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE;
    case FiberCurveType::kFlatBSpline: return RTC_GEOMETRY_TYPE_FLAT_BSPLINE_CURVE;
  }
  LOG(FATAL) << "unknown curve type " << static_cast<int>(type);
  return RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE;
}

RTCBuildQuality EmbreeQuality(FiberBuildQuality q) {
  switch (q) {
    case FiberBuildQuality::kLow: return RTC_BUILD_QUALITY_LOW;
    case FiberBuildQuality::kMedium: return RTC_BUILD_QUALITY_MEDIUM;
    case FiberBuildQuality::kHigh: return RTC_BUILD_QUALITY_HIGH;
  }
  return RTC_BUILD_QUALITY_MEDIUM;
}

// Embree's curve intersectors compare some quantities with absolute
// epsilons (the round linear one tests dot(p - p0, p1 - p0), a squared
// length, against float ulp), which breaks down for fibres as thin as real
// hair in metres: hits well off the axis at joints
// (docs/experiments/2026-12-14-curve-type.md). So hand Embree the groom in
// units where the median segment is about 1 long, by a power of two so the
// scaling is exact. Test: FiberScene.ThinBentFiberHasExactSilhouette.
float EmbreeScale(const Groom& groom) {
  std::vector<float> lengths;
  lengths.reserve(groom.num_segments());
  for (int s = 0; s < groom.num_strands(); ++s) {
    for (int i = groom.strand_begin(s); i + 1 < groom.strand_end(s); ++i) {
      const float length = (groom.point(i + 1) - groom.point(i)).norm();
      if (length > 0.0f) lengths.push_back(length);
    }
  }
  float typical = 100.0f * groom.MaxRadius();  // all segments degenerate: any sane unit
  if (!lengths.empty()) {
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    typical = lengths[lengths.size() / 2];
  }
  if (!(typical > 0.0f) || !std::isfinite(typical)) return 1.0f;
  return std::exp2(std::round(-std::log2(typical)));
}

const char* EmbreeErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "RTC_ERROR_NONE";
    case RTC_ERROR_UNKNOWN: return "RTC_ERROR_UNKNOWN";
    case RTC_ERROR_INVALID_ARGUMENT: return "RTC_ERROR_INVALID_ARGUMENT";
    case RTC_ERROR_INVALID_OPERATION: return "RTC_ERROR_INVALID_OPERATION";
    case RTC_ERROR_OUT_OF_MEMORY: return "RTC_ERROR_OUT_OF_MEMORY";
    case RTC_ERROR_UNSUPPORTED_CPU: return "RTC_ERROR_UNSUPPORTED_CPU";
    case RTC_ERROR_CANCELLED: return "RTC_ERROR_CANCELLED";
  }
  return "RTC_ERROR_?";
}

}  // namespace

const char* FiberCurveTypeName(FiberCurveType type) {
  switch (type) {
    case FiberCurveType::kRoundLinear: return "round_linear";
    case FiberCurveType::kConeLinear: return "cone_linear";
    case FiberCurveType::kFlatLinear: return "flat_linear";
    case FiberCurveType::kRoundCatmullRom: return "round_catmull_rom";
    case FiberCurveType::kFlatCatmullRom: return "flat_catmull_rom";
    case FiberCurveType::kRoundBSpline: return "round_bspline";
    case FiberCurveType::kFlatBSpline: return "flat_bspline";
  }
  return "unknown";
}

bool IsRound(FiberCurveType type) {
  return type == FiberCurveType::kRoundLinear || type == FiberCurveType::kConeLinear ||
         type == FiberCurveType::kRoundCatmullRom || type == FiberCurveType::kRoundBSpline;
}

bool IsLinear(FiberCurveType type) {
  return type == FiberCurveType::kRoundLinear || type == FiberCurveType::kConeLinear ||
         type == FiberCurveType::kFlatLinear;
}

// Owns the Embree objects. Errors reported by Embree's callback are stored
// here and turned into exceptions by ThrowIfError() after each setup call:
// throwing from inside the callback would unwind through Embree (and, during
// a build, through TBB worker threads).
struct FiberScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  RTCGeometry geometry = nullptr;  // kept for rtcInterpolate on cubic curves
  // Strand of each Embree primitive (= groom segment, numbered strand-major).
  std::vector<uint32_t> segment_strand;
  double build_seconds = 0.0;
  std::ptrdiff_t bytes_after_build = 0;
  // Embree sees groom coordinates as (p - center) * scale; see EmbreeScale().
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  float scale = 1.0f;

  std::mutex error_mutex;
  std::string error;  // first error since the last ThrowIfError
  std::atomic<std::ptrdiff_t> bytes{0};

  ~Impl() {
    if (geometry) rtcReleaseGeometry(geometry);
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  static void OnError(void* user, RTCError code, const char* message) {
    Impl* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->error.empty()) self->error = std::string(EmbreeErrorName(code)) + ": " + (message ? message : "");
  }
  static bool OnMemory(void* user, ssize_t bytes, bool /*post*/) {
    static_cast<Impl*>(user)->bytes += bytes;
    return true;  // never veto an allocation
  }

  void ThrowIfError(const char* call) {
    std::string message;
    {
      std::lock_guard<std::mutex> lock(error_mutex);
      message.swap(error);
    }
    // The device's error slot holds the same error (reading clears it); it
    // is the only report of errors raised before the callback was installed.
    if (device) {
      const RTCError code = rtcGetDeviceError(device);
      if (message.empty() && code != RTC_ERROR_NONE) message = EmbreeErrorName(code);
    }
    if (!message.empty()) throw FiberSceneError(std::string("Embree error in ") + call + ": " + message);
  }
};

FiberScene::FiberScene(Groom groom, const FiberSceneOptions& options)
    : groom_(std::move(groom)), options_(options), impl_(std::make_unique<Impl>()) {
  const std::string problem = groom_.Validate();
  if (!problem.empty()) throw FiberSceneError("FiberScene: invalid groom: " + problem);

  Impl& m = *impl_;
  m.device = rtcNewDevice(options_.device_config.empty() ? nullptr : options_.device_config.c_str());
  if (!m.device) {
    throw FiberSceneError(std::string("Embree error in rtcNewDevice(\"") + options_.device_config +
                          "\"): " + EmbreeErrorName(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(m.device, &Impl::OnError, &m);
  rtcSetDeviceMemoryMonitorFunction(m.device, &Impl::OnMemory, &m);

  m.scene = rtcNewScene(m.device);
  int scene_flags = RTC_SCENE_FLAG_NONE;
  if (options_.robust) scene_flags |= RTC_SCENE_FLAG_ROBUST;
  if (options_.compact) scene_flags |= RTC_SCENE_FLAG_COMPACT;
  rtcSetSceneFlags(m.scene, static_cast<RTCSceneFlags>(scene_flags));
  rtcSetSceneBuildQuality(m.scene, EmbreeQuality(options_.build_quality));
  m.ThrowIfError("rtcNewScene");

  const FiberCurveType type = options_.curve_type;
  const bool linear = IsLinear(type);
  const int num_strands = groom_.num_strands();
  const int num_segments = groom_.num_segments();
  // Cubic curves get one phantom control point at each end of every strand.
  const size_t num_vertices = static_cast<size_t>(groom_.num_points()) + (linear ? 0 : 2 * num_strands);

  m.geometry = rtcNewGeometry(m.device, EmbreeType(type));
  m.ThrowIfError("rtcNewGeometry");
  rtcSetGeometryBuildQuality(m.geometry, EmbreeQuality(options_.build_quality));
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                              RTC_FORMAT_FLOAT4, 4 * sizeof(float), num_vertices));
  auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_INDEX, 0,
                                                                RTC_FORMAT_UINT, sizeof(uint32_t), num_segments));
  unsigned char* flags = nullptr;
  if (linear) {
    // Tell Embree which segments continue a neighbour, so that round linear
    // curves do not render their inner end caps.
    flags = static_cast<unsigned char*>(rtcSetNewGeometryBuffer(m.geometry, RTC_BUFFER_TYPE_FLAGS, 0,
                                                               RTC_FORMAT_UCHAR, 1, num_segments));
  }
  m.ThrowIfError("rtcSetNewGeometryBuffer");
  CHECK(vertices && indices && (flags || !linear));

  m.segment_strand.resize(num_segments);
  size_t v = 0;    // next Embree vertex
  size_t seg = 0;  // next Embree primitive
  // Recentring also buys float precision for grooms far from the origin.
  const Eigen::AlignedBox3f box = groom_.Bounds(false);
  m.center = box.center();
  m.scale = EmbreeScale(groom_);
  auto put_vertex = [&](const Eigen::Vector3f& p, float r) {
    const Eigen::Vector3f q = (p - m.center) * m.scale;
    float* dst = vertices + 4 * v++;
    dst[0] = q.x(), dst[1] = q.y(), dst[2] = q.z(), dst[3] = r * m.scale;
  };
  for (int s = 0; s < num_strands; ++s) {
    const int begin = groom_.strand_begin(s), end = groom_.strand_end(s);
    const size_t strand_first_vertex = v;
    if (!linear) {
      put_vertex(2.0f * groom_.point(begin) - groom_.point(begin + 1), groom_.radius(begin));
    }
    for (int i = begin; i < end; ++i) put_vertex(groom_.point(i), groom_.radius(i));
    if (!linear) put_vertex(2.0f * groom_.point(end - 1) - groom_.point(end - 2), groom_.radius(end - 1));
    const int strand_segments = end - begin - 1;
    for (int k = 0; k < strand_segments; ++k, ++seg) {
      // Linear: segment k is vertices (k, k + 1); cubic: control points
      // (k .. k + 3) of the phantom-padded strand, i.e. groom points k-1..k+2.
      indices[seg] = static_cast<uint32_t>(strand_first_vertex + k);
      if (flags) {
        flags[seg] = (k > 0 ? RTC_CURVE_FLAG_NEIGHBOR_LEFT : 0) |
                     (k + 1 < strand_segments ? RTC_CURVE_FLAG_NEIGHBOR_RIGHT : 0);
      }
      m.segment_strand[seg] = static_cast<uint32_t>(s);
    }
  }
  CHECK_EQ(v, num_vertices);
  CHECK_EQ(seg, static_cast<size_t>(num_segments));

  rtcCommitGeometry(m.geometry);
  rtcAttachGeometry(m.scene, m.geometry);
  m.ThrowIfError("rtcCommitGeometry");

  const auto start = std::chrono::steady_clock::now();
  rtcCommitScene(m.scene);
  m.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.ThrowIfError("rtcCommitScene");
  m.bytes_after_build = m.bytes.load();
}

FiberScene::~FiberScene() = default;

double FiberScene::build_seconds() const { return impl_->build_seconds; }
std::ptrdiff_t FiberScene::embree_bytes() const { return impl_->bytes_after_build; }

Eigen::AlignedBox3f FiberScene::bounds() const {
  RTCBounds b;
  rtcGetSceneBounds(impl_->scene, &b);
  const float inv = 1.0f / impl_->scale;
  return Eigen::AlignedBox3f(Eigen::Vector3f(b.lower_x, b.lower_y, b.lower_z) * inv + impl_->center,
                             Eigen::Vector3f(b.upper_x, b.upper_y, b.upper_z) * inv + impl_->center);
}

namespace {

// A ray in Embree's units: origin (o - center) * scale, same direction, so
// t_embree = scale * t.
void InitRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear, float tfar,
             const Eigen::Vector3f& center, float scale, RTCRay* ray) {
  const Eigen::Vector3f o = (origin - center) * scale;
  ray->org_x = o.x();
  ray->org_y = o.y();
  ray->org_z = o.z();
  ray->dir_x = dir.x();
  ray->dir_y = dir.y();
  ray->dir_z = dir.z();
  ray->tnear = tnear * scale;
  ray->tfar = tfar * scale;  // inf stays inf
  ray->time = 0.0f;
  ray->mask = 0xFFFFFFFFu;
  ray->id = 0;
  ray->flags = 0;
}

// Parameter s in [0, 1] of the point of segment p0 + s e closest to the line
// o + t d (d unit). The squared distance, minimised over t, is a convex
// quadratic in s, so clamping the unconstrained minimum is exact.
double ClosestSegmentParameter(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& p0,
                               const Eigen::Vector3d& e) {
  const Eigen::Vector3d w0 = p0 - o;
  const double b = e.dot(d);
  const double denominator = e.squaredNorm() - b * b;  // |e x d|^2
  if (!(denominator > 1e-30 * e.squaredNorm())) return 0.5;  // parallel: every s is as close
  return std::clamp((b * d.dot(w0) - e.dot(w0)) / denominator, 0.0, 1.0);
}

// Distance from the axis point c to the ray line (o, unit d), signed by the
// side: positive along cross(d, tangent). Where c is the closest point of a
// smooth stretch of axis, the offset is parallel to that cross product and
// this is plain dot(o - c, normalize(cross(d, tangent))); at a joint or an end
// cap it stays the true distance, so |h| <= 1 exactly where the ray meets the
// radius-r tube around the polyline.
double SignedOffset(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                    const Eigen::Vector3d& tangent) {
  Eigen::Vector3d w = o - c;
  w -= w.dot(d) * d;
  const Eigen::Vector3d side = d.cross(tangent);
  const double side_norm = side.norm();
  if (!(side_norm > 1e-9)) return 0.0;  // ray along the fiber: h undefined
  return std::copysign(w.norm(), w.dot(side));
}

// For cubic curves Embree's u is only near the closest approach to the ray.
// Newton steps on the squared ray-to-axis distance g(u) = |P (C(u) - o)|^2,
// P = I - d d^T, starting there, moving on to the neighbouring primitive of
// the same strand (ids first_prim..last_prim) when the minimum lies beyond
// either end. Returns the parameter and updates *prim_id. Without this, h
// is off by up to ~0.6 on curly fibers (BM_FiberHAccuracy).
double ClosestCurvePoint(RTCGeometry geometry, unsigned first_prim, unsigned last_prim, float u0,
                         const Eigen::Vector3d& o, const Eigen::Vector3d& d, unsigned* prim_id, Eigen::Vector3d* c,
                         Eigen::Vector3d* tangent, double* radius) {
  auto perp = [&d](const Eigen::Vector3d& v) -> Eigen::Vector3d { return v - v.dot(d) * d; };
  float p[4], dp[4], ddp[4];
  double u = u0;
  // As for linear curves, look no further than the neighbouring primitives.
  const unsigned lowest = std::max(first_prim, *prim_id > 0 ? *prim_id - 1 : 0u);
  const unsigned highest = std::min(last_prim, *prim_id + 1);
  int moves = 0;
  for (int iteration = 0; iteration < 12; ++iteration) {
    rtcInterpolate2(geometry, *prim_id, static_cast<float>(u), 0.0f, RTC_BUFFER_TYPE_VERTEX, 0, p, dp, nullptr, ddp,
                    nullptr, nullptr, 4);
    const Eigen::Vector3d w = perp(Eigen::Vector3d(p[0], p[1], p[2]) - o);
    const Eigen::Vector3d dw = perp(Eigen::Vector3d(dp[0], dp[1], dp[2]));
    const Eigen::Vector3d ddw = perp(Eigen::Vector3d(ddp[0], ddp[1], ddp[2]));
    const double g1 = w.dot(dw), g2 = dw.squaredNorm() + w.dot(ddw);
    // At an end with the slope pointing outward, continue on the neighbour.
    if (u == 1.0 && g1 < 0.0 && *prim_id < highest && moves < 2) {
      ++*prim_id, u = 0.0, ++moves;
      continue;
    }
    if (u == 0.0 && g1 > 0.0 && *prim_id > lowest && moves < 2) {
      --*prim_id, u = 1.0, ++moves;
      continue;
    }
    if (!(g2 > 0.0)) break;
    const double next = std::clamp(u - g1 / g2, 0.0, 1.0);
    const bool converged = std::abs(next - u) < 1e-7;
    u = next;
    if (converged) break;
  }
  rtcInterpolate1(geometry, *prim_id, static_cast<float>(u), 0.0f, RTC_BUFFER_TYPE_VERTEX, 0, p, dp, nullptr, 4);
  *c = Eigen::Vector3d(p[0], p[1], p[2]);
  *tangent = Eigen::Vector3d(dp[0], dp[1], dp[2]);
  *radius = p[3];
  return u;
}

}  // namespace

// The segment Embree reports is the one whose surface the ray met first. The
// ray's closest approach to the axis (which defines h) can lie on a
// neighbour: near a bend the distance has a local minimum on each side of the
// joint, and an oblique ray enters one segment's tube and passes closest to
// the next one's axis. So take the closest of the hit segment and its two
// neighbours (clamped to their ends). Going no further keeps h local to the
// hit for rays grazing along a strand, where it is ill-defined anyway.
int FiberScene::ClosestLinearSegment(int strand, int segment, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                     double* s) const {
  const int first = groom_.strand_begin(strand);
  const int num_segments = groom_.strand_size(strand) - 1;
  int best_segment = segment;
  double best_distance = std::numeric_limits<double>::infinity();
  for (int k = std::max(segment - 1, 0); k <= std::min(segment + 1, num_segments - 1); ++k) {
    const Eigen::Vector3d p0 = groom_.point(first + k).cast<double>();
    const Eigen::Vector3d e = groom_.point(first + k + 1).cast<double>() - p0;
    const double sk = ClosestSegmentParameter(o, d, p0, e);
    Eigen::Vector3d w = p0 + sk * e - o;
    const double distance = (w - w.dot(d) * d).squaredNorm();
    // Ties (the shared joint) keep the segment Embree reported.
    if (distance < best_distance || (distance == best_distance && k == segment)) {
      best_distance = distance, best_segment = k, *s = sk;
    }
  }
  return best_segment;
}

std::optional<FiberHit> FiberScene::Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                                              float tnear, float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit;
  InitRay(origin, dir, tnear, tfar, impl_->center, impl_->scale, &rayhit.ray);
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rayhit);
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return MakeHit(origin, dir, rayhit.ray.tfar / impl_->scale, rayhit.hit.primID, rayhit.hit.u,
                 Eigen::Vector3f(rayhit.hit.Ng_x, rayhit.hit.Ng_y, rayhit.hit.Ng_z));
}

bool FiberScene::Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear,
                          float tfar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  InitRay(origin, dir, tnear, tfar, impl_->center, impl_->scale, &ray);
  rtcOccluded1(impl_->scene, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();  // Embree's "occluded" marker
}

FiberHit FiberScene::MakeHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t, unsigned prim_id,
                             float u, const Eigen::Vector3f& ng) const {
  CHECK_LT(prim_id, impl_->segment_strand.size());
  FiberHit hit;
  hit.t = t;
  hit.position = origin + t * dir;
  hit.strand = static_cast<int>(impl_->segment_strand[prim_id]);
  // Primitives are numbered strand-major, and strand s has (points - 1)
  // segments, so its first primitive is strand_begin(s) - s.
  hit.segment = static_cast<int>(prim_id) - (groom_.strand_begin(hit.strand) - hit.strand);
  // Axis point c closest to the ray, tangent and radius there, in double.
  const Eigen::Vector3d o = origin.cast<double>();
  const Eigen::Vector3d d = dir.cast<double>().normalized();
  Eigen::Vector3d c, tangent;
  double radius;
  if (IsLinear(options_.curve_type)) {
    double s;
    hit.segment = ClosestLinearSegment(hit.strand, hit.segment, o, d, &s);
    const int i0 = groom_.strand_begin(hit.strand) + hit.segment;
    const Eigen::Vector3d p0 = groom_.point(i0).cast<double>();
    tangent = groom_.point(i0 + 1).cast<double>() - p0;
    c = p0 + s * tangent;
    radius = (1.0 - s) * groom_.radius(i0) + s * groom_.radius(i0 + 1);
    hit.segment_u = static_cast<float>(s);
  } else {
    const unsigned first_prim = prim_id - hit.segment;
    const unsigned last_prim = first_prim + groom_.strand_size(hit.strand) - 2;
    unsigned prim = prim_id;
    // rtcInterpolate works in Embree's units.
    const double scale = impl_->scale;
    const Eigen::Vector3d center = impl_->center.cast<double>();
    hit.segment_u = static_cast<float>(ClosestCurvePoint(impl_->geometry, first_prim, last_prim, u,
                                                         (o - center) * scale, d, &prim, &c, &tangent, &radius));
    c = c / scale + center;
    radius /= scale;
    hit.segment = static_cast<int>(prim - first_prim);
  }
  double tangent_norm = tangent.norm();
  if (!(tangent_norm > 0.0)) {
    // Zero-length segment (they exist in real grooms): borrow the direction
    // of the whole strand, which is nonzero for any strand Embree can hit.
    tangent = (groom_.point(groom_.strand_end(hit.strand) - 1) - groom_.point(groom_.strand_begin(hit.strand)))
                  .cast<double>();
    tangent_norm = tangent.norm();
    if (!(tangent_norm > 0.0)) tangent = Eigen::Vector3d::UnitY(), tangent_norm = 1.0;
  }
  tangent /= tangent_norm;
  hit.tangent = tangent.cast<float>();
  hit.radius = static_cast<float>(radius);
  if (radius > 0.0) hit.h = static_cast<float>(std::clamp(SignedOffset(o, d, c, tangent) / radius, -1.0, 1.0));

  const float ng_norm = ng.norm();
  hit.normal = ng_norm > 0.0f ? Eigen::Vector3f(ng / ng_norm) : Eigen::Vector3f(-dir.normalized());
  // A ribbon has no outside; Embree's sign for it is arbitrary, so face the ray.
  if (!IsRound(options_.curve_type) && hit.normal.dot(dir) > 0.0f) hit.normal = -hit.normal;
  return hit;
}

void FiberScene::IntersectMany(const std::vector<FiberRay>& rays,
                               std::vector<std::optional<FiberHit>>* hits) const {
  CHECK(hits != nullptr);
  hits->assign(rays.size(), std::nullopt);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) (*hits)[i] = Intersect(rays[i]);
  });
}

void FiberScene::OccludedMany(const std::vector<FiberRay>& rays, std::vector<char>* occluded) const {
  CHECK(occluded != nullptr);
  occluded->assign(rays.size(), 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, rays.size(), 256), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const FiberRay& ray = rays[i];
      (*occluded)[i] = Occluded(ray.origin, ray.dir, ray.tnear, ray.tfar) ? 1 : 0;
    }
  });
}

}  // namespace hairceres
