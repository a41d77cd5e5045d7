#include "render/path_tracer.h"

#include <algorithm>
#include <cmath>

#include <glog/logging.h>

namespace hairceres {
namespace {

Eigen::Vector3f ToFloat(const Eigen::Vector3d& v) { return v.cast<float>(); }

std::vector<Light> EnabledLights(const View& view, unsigned light_types) {
  std::vector<Light> lights;
  for (const Light& light : view.lights) {
    if (light_types & (1u << int(light.type))) lights.push_back(light);
  }
  return lights;
}

std::optional<LightSelector> MakeSelector(const FiberScene& fibers, const std::vector<Light>& lights) {
  if (lights.empty()) return std::nullopt;
  const Eigen::AlignedBox3f box = fibers.bounds();
  const Eigen::Vector3d center = box.isEmpty() ? Eigen::Vector3d::Zero()
                                               : Eigen::Vector3d(box.center().cast<double>());
  const double radius = box.isEmpty() ? 1.0 : 0.5 * double(box.diagonal().norm());
  return LightSelector(lights, center, radius);
}

}  // namespace

void RenderCounters::Add(const RenderCounters& o) {
  paths += o.paths;
  camera_rays += o.camera_rays;
  continuation_rays += o.continuation_rays;
  shadow_rays += o.shadow_rays;
  fiber_vertices += o.fiber_vertices;
  light_connections += o.light_connections;
  emission_hits += o.emission_hits;
  for (size_t k = 0; k < lobe_samples.size(); ++k) lobe_samples[k] += o.lobe_samples[k];
  occluded_shadow_rays += o.occluded_shadow_rays;
}

void EffectEnergy::Add(const EffectEnergy& o) {
  total += o.total;
  for (int k = 0; k < kNumLobes; ++k) lobes[k] += o.lobes[k];
  medulla += o.medulla;
  for (int k = 0; k < kDepths; ++k) depth[k] += o.depth[k];
  for (size_t k = 0; k < sources.size(); ++k) sources[k] += o.sources[k];
  shadowed += o.shadowed;
  paths += o.paths;
}

FiberFrame FiberFrame::At(const Eigen::Vector3d& tangent, const Eigen::Vector3d& toward_arrival) {
  FiberFrame f;
  f.u = tangent.normalized();
  Eigen::Vector3d perp = toward_arrival - toward_arrival.dot(f.u) * f.u;
  if (perp.squaredNorm() < 1e-20) {
    // Arriving along the fibre: any normal-plane direction serves as phi_i = 0.
    perp = f.u.unitOrthogonal();
  }
  f.e1 = perp.normalized();
  f.e2 = f.u.cross(f.e1);
  return f;
}

double FiberFrame::Theta(const Eigen::Vector3d& d) const {
  return std::asin(std::clamp(d.dot(u), -1.0, 1.0));
}

double FiberFrame::Phi(const Eigen::Vector3d& d) const { return std::atan2(d.dot(e2), d.dot(e1)); }

Eigen::Vector3d FiberFrame::Direction(double theta, double phi) const {
  return std::sin(theta) * u + std::cos(theta) * (std::cos(phi) * e1 + std::sin(phi) * e2);
}

PathTracer::PathTracer(const FiberScene& fibers, const View& view, int view_index,
                       double background, const BcsdfConfig& config,
                       const RenderSettings& settings)
    : fibers_(fibers),
      view_(view),
      view_index_(view_index),
      background_(background),
      config_(config),
      settings_(settings),
      lights_(EnabledLights(view, settings.light_types)),
      light_selector_(MakeSelector(fibers, lights_)) {
  CHECK_GE(settings_.max_depth, 1);
}

bool PathTracer::TracePixel(int x, int y, const FurParams<double>& p, int spp, uint64_t seed,
                            PathRecord* record, RenderCounters* counters,
                            const CancelCheck& cancelled) const {
  CHECK_GE(spp, 1);
  for (int k = 0; k < spp; ++k) {
    if (k % kCancelGrain == kCancelGrain - 1 && IsCancelled(cancelled)) return false;
    Rng rng(HashSeed(seed, {uint64_t(view_index_), uint64_t(y), uint64_t(x), uint64_t(k)}));
    const double px = x + rng.Uniform();
    const double py = y + rng.Uniform();
    TracePath(p, rng, px, py, record, counters);
  }
  return true;
}

void PathTracer::TracePath(const FurParams<double>& p, Rng& rng, double px, double py,
                           PathRecord* record, RenderCounters* counters) const {
  const Ray camera_ray = view_.camera.GenerateRay(px, py);
  ++counters->paths;
  ++counters->camera_rays;
  ++record->num_paths;
  std::vector<PathOp>& ops = record->ops;

  std::optional<FiberHit> hit = fibers_.Intersect(ToFloat(camera_ray.origin), ToFloat(camera_ray.dir));
  Eigen::Vector3d dir = camera_ray.dir;
  if (!hit) {
    // Camera rays that miss the groom see the background (not the lights).
    if (background_ > 0.0) ops.push_back(PathOp::Emit(background_, PathOp::kBackground));
    record->EndPath();
    return;
  }

  for (int depth = 0; depth < settings_.max_depth && hit; ++depth) {
    ++counters->fiber_vertices;
    const Eigen::Vector3d position = hit->position.cast<double>();
    const FiberFrame frame = FiberFrame::At(hit->tangent.cast<double>(), -dir);
    const double theta_i = frame.Theta(-dir);
    const double h = std::clamp(-double(hit->h), -1.0, 1.0);
    const double cos_i = std::max(std::cos(theta_i), kMinCosTheta);
    const float exit_t = float(settings_.exit_radii * hit->radius);
    // Light sampling's MIS weight and the continuation share one sampler.
    const BcsdfSampler sampler(p, config_, theta_i, h);
    // The vertex is recorded before its first outgoing direction.
    bool vertex_recorded = false;
    const auto record_vertex = [&] {
      if (!vertex_recorded) ops.push_back(PathOp::AtVertex(theta_i, h));
      vertex_recorded = true;
    };

    // Next-event estimation: one light, MIS against BCSDF sampling.
    if (light_selector_) {
      double pmf = 0.0;
      const int light_index = light_selector_->Pick(rng.Uniform(), &pmf);
      const Light& light = lights_[light_index];
      LightSample ls;
      const double u1 = rng.Uniform(), u2 = rng.Uniform();
      if (pmf > 0.0 && SampleLight(light, position, u1, u2, &ls) && ls.radiance > 0.0) {
        const float tfar = std::isinf(ls.distance) ? std::numeric_limits<float>::infinity()
                                                   : float(ls.distance * (1.0 - 1e-6));
        bool occluded = false;
        if (tfar > exit_t && settings_.shadow_rays) {
          ++counters->shadow_rays;
          occluded = fibers_.Occluded(ToFloat(position), ToFloat(ls.wi), exit_t, tfar);
          counters->occluded_shadow_rays += occluded;
        }
        if (tfar > exit_t && (!occluded || settings_.record_occluded)) {
          const double theta_o = frame.Theta(ls.wi), phi = frame.Phi(ls.wi);
          double weight = 1.0;
          if (!ls.is_delta) weight = PowerHeuristic(pmf * ls.pdf, sampler.Pdf(theta_o, phi));
          const double factor = ls.radiance * cos_i * weight / (pmf * ls.pdf);
          if (factor > 0.0) {
            record_vertex();
            ops.push_back(PathOp::Connect(theta_o, phi, factor, uint8_t(light.type),
                                          occluded ? PathOp::kOccluded : 0));
            if (!occluded) ++counters->light_connections;
          }
        }
      }
    }

    // BCSDF sampling: the continuation, and the lights it reaches.
    BcsdfSample s;
    const std::array<double, 4> u = {rng.Uniform(), rng.Uniform(), rng.Uniform(), rng.Uniform()};
    if (!sampler.Sample(u, &s)) break;
    ++counters->lobe_samples[s.lobe];
    record_vertex();
    ops.push_back(PathOp::Continue(s.theta_o, s.phi, cos_i / s.pdf));
    dir = frame.Direction(s.theta_o, s.phi).normalized();

    ++counters->continuation_rays;
    hit = fibers_.Intersect(ToFloat(position), ToFloat(dir), exit_t);
    const double t_fiber = hit ? double(hit->t) : std::numeric_limits<double>::infinity();
    for (int j = 0; j < int(lights_.size()); ++j) {
      const Light& light = lights_[j];
      if (light.is_delta()) continue;
      double t_light = 0.0;
      const double radiance = LightRadiance(light, position, dir, t_fiber, &t_light);
      if (radiance <= 0.0) continue;
      const double weight =
          PowerHeuristic(s.pdf, light_selector_->Pmf(j) * LightPdf(light, position, dir));
      ops.push_back(PathOp::Emit(radiance * weight, uint8_t(light.type)));
      ++counters->emission_hits;
    }
  }
  record->EndPath();
}

}  // namespace hairceres
