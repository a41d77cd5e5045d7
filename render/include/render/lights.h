// Light sampling for next-event estimation with multiple importance sampling
// (luminance only), and the choice of one light among a view's lights.
//
// THE INTEGRATOR'S CONTRACT. Lights do not occlude one another or anything
// else: only fibres occlude, and the radiance of all lights adds up. Let
// f * cos be the BCSDF value times its projected-solid-angle factor (for
// render/bcsdf.h, whose lobes carry 1 / cos theta_i, that factor is
// cos theta_i), `beta` the path throughput, P_j = selector.Pmf(j) and p a
// shading point. Per scattering vertex:
//
//   Next-event estimation. j = selector.Pick(u0, &P_j); if
//   SampleLight(light_j, p, u1, u2, &s) is false, skip (no contribution).
//   Trace a shadow ray from p along s.wi up to s.distance (infinite for
//   directional and environment lights; shorten it by an epsilon for point
//   and sphere lights). If unoccluded:
//     s.is_delta:  L += beta * f(wo, s.wi) * cos * s.radiance / P_j
//                  (s.pdf is 1 and is not a density; s.radiance is the
//                  irradiance a surface facing the light receives: E for a
//                  directional light, I / d^2 for a point light)
//     otherwise:   w = PowerHeuristic(P_j * s.pdf, pdf_bcsdf(wo, s.wi))
//                  L += beta * f * cos * s.radiance * w / (P_j * s.pdf)
//
//   BCSDF sampling. Sample wi with density pdf_bcsdf (solid angle); trace the
//   ray (p, wi); t = distance to the nearest fibre hit, infinity if it
//   escapes. For EVERY light j of the view (not only the one picked above):
//     Le = LightRadiance(light_j, p, wi, t, nullptr);
//     if Le > 0:  w = PowerHeuristic(pdf_bcsdf, P_j * LightPdf(light_j, p, wi))
//                 L += beta * f * cos / pdf_bcsdf * Le * w
//   Delta lights give Le = 0 there (they are reached by NEE only, weight 1);
//   the environment only counts for escaping rays (t = infinity). Then the
//   path continues at the fibre hit, if any.
//
//   Camera rays: whether the camera sees lights directly is the integrator's
//   choice; if it does, LightRadiance(light_j, camera, dir, t, nullptr)
//   summed over the lights is that radiance (weight 1, no MIS). The scene's
//   constant background is separate from the lights.
//
// Sphere lights seen from outside are sampled uniformly in the cone of
// directions they subtend (pbrt's approach), so pdf = 1 / cone solid angle
// and radiance = L for every sample; from inside (or on) the sphere, points
// are sampled uniformly on its surface and the area density is converted to
// solid angle. The environment is sampled uniformly over the sphere of
// directions (pdf 1 / 4 pi).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "render/scene.h"

namespace hairceres {

struct LightSample {
  Eigen::Vector3d wi;  // unit, from the shading point toward the light
  double distance;     // to the sampled light point; infinity for directional / environment
  double radiance;     // incoming radiance along wi (delta lights: E or I / d^2, see above)
  double pdf;          // per unit solid angle; 1 for delta lights
  bool is_delta;       // directional or point light
};

// Draws a direction toward `light` from p with uniforms u1, u2 in [0, 1).
// Returns false if the sample carries no light (zero-strength light, p at a
// point light, degenerate geometry); *sample is then unspecified.
bool SampleLight(const Light& light, const Eigen::Vector3d& p, double u1, double u2, LightSample* sample);

// The solid-angle density with which SampleLight(light, p, ...) produces the
// unit direction wi; 0 for delta lights and for directions missing a sphere.
double LightPdf(const Light& light, const Eigen::Vector3d& p, const Eigen::Vector3d& wi);

// The radiance arriving at `origin` from direction -dir along the ray
// origin + t dir (dir unit), when the nearest fibre is at t = tmax (infinity
// if none): L for a sphere light hit at 0 < t < tmax (*t_hit = t), the
// environment's L if tmax is infinite (*t_hit = infinity), else 0
// (*t_hit = infinity). Always 0 for delta lights. t_hit may be null.
double LightRadiance(const Light& light, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                     double tmax, double* t_hit);

// Veach's power heuristic (beta = 2) weight of the strategy with density
// f_pdf against one with density g_pdf; 0 if both are 0.
inline double PowerHeuristic(double f_pdf, double g_pdf) {
  const double f2 = f_pdf * f_pdf, g2 = g_pdf * g_pdf;
  return f2 + g2 > 0.0 ? f2 / (f2 + g2) : 0.0;
}

// A power estimate for light selection: the light's fluence (radiance
// integrated over the whole sphere of directions) at `center`, the centre of
// the groom's bounds, with distances to point lights clamped to at least
// `radius`, the bounds' radius: E (directional), I / max(d, radius)^2
// (point), L times the solid angle the sphere subtends at `center` (4 pi L
// from inside), 4 pi L (environment).
double LightPowerEstimate(const Light& light, const Eigen::Vector3d& center, double radius);

// Chooses one of a view's lights with probability proportional to
// LightPowerEstimate (uniformly if every estimate is 0). Lights with a zero
// estimate while others are non-zero are never chosen; they emit nothing.
class LightSelector {
 public:
  LightSelector(const std::vector<Light>& lights, const Eigen::Vector3d& center, double radius);
  // From explicit non-negative weights, at least one.
  explicit LightSelector(const std::vector<double>& weights);

  // The light for a uniform u in [0, 1), and its probability.
  int Pick(double u, double* pmf) const;
  double Pmf(int i) const { return pmf_[i]; }
  int size() const { return static_cast<int>(pmf_.size()); }

 private:
  std::vector<double> pmf_;
  std::vector<double> cdf_;  // cdf_[i] = pmf_[0] + ... + pmf_[i]; back() == 1
};

}  // namespace hairceres
