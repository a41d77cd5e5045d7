// Which effects a render simulates: the scene's "effects" switches resolved
// against what is known of the parameters and, for what is left "auto", a
// short pilot render that measures each effect's share of the image energy.
//
// What "auto" decides (thresholds chosen by measurement,
// docs/experiments/2026-12-14-effects.md):
//   medulla      off if kappa is known to be 0 (a fixed kappa of 0, a render's
//                parameters) or if no lobe that crosses the medulla is on
//                (only R); else on.
//   TTs, TRTs    off without the medulla or if sigma_m_s is known to be 0
//                (nothing scatters); else as every lobe:
//   each lobe    off if its energy (what vanishes without it) is below
//                kAutoLobeShare of the pilot's image energy and all the
//                parameters it depends on are known (a render; in an
//                estimate a free parameter may make it show).
//   max_depth    the smallest depth whose deeper vertices carry at most
//                kAutoDepthResidual of the pilot's energy (the pilot traces to
//                kPilotDepth): the groom's density and the lights decide it.
//   shadow_rays  off if fibres block less than kAutoShadowShare of the light
//                that next-event estimation would bring without them.
//   each light   off if the scene has no light of that type with power, or if
//   type         the type brings less than kAutoLightShare of the energy.
// Every decision carries its reason, for the reports.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "render/bcsdf.h"
#include "render/fiber_scene.h"
#include "render/path_record.h"
#include "render/path_tracer.h"
#include "render/scene.h"

namespace hairceres {

inline constexpr double kAutoLobeShare = 1e-3;
inline constexpr double kAutoDepthResidual = 5e-3;
inline constexpr double kAutoShadowShare = 1e-3;
inline constexpr double kAutoLightShare = 1e-3;
inline constexpr int kPilotDepth = 8;
inline constexpr int kPilotPathsPerView = 1 << 14;
inline constexpr int kPilotMaxSide = 64;  // the pilot renders each view at most 64 pixels wide

// What is known of the parameters before rendering: a render knows them all,
// an estimate only the fixed ones (and a kappa of 0 in its start or truth).
// `values` are also the pilot's parameters.
struct KnownParams {
  FurParams<double> values = SeedTruth();
  std::array<bool, kNumFurParams> known{};

  static KnownParams All(const FurParams<double>& p);
  bool Is(int param, double value) const { return known[param] && values[param] == value; }
};

struct ActiveEffects {
  LobeMask lobes = kAllLobes;
  bool medulla = true;
  int max_depth = 4;
  bool shadow_rays = true;
  unsigned light_types = 0xf;  // bit LightType
  // Why each effect is as it is, by name: "R" ... "TRTs", "medulla",
  // "max_depth", "shadow_rays", "lights.<type>".
  std::map<std::string, std::string> reasons;
  std::optional<EffectEnergy> pilot;  // the pilot's energy, when one ran
  double pilot_seconds = 0.0;

  BcsdfConfig Config(const MedullaProfiles* medulla) const {
    return BcsdfConfig{medulla ? medulla : nullptr, lobes};
  }
  RenderSettings Settings() const;
  // "R TT TRT TTs TRTs medulla depth 4 shadows; lights sphere environment"
  std::string Summary() const;
};

// The scene's switches and what the known parameters decide; the effects
// left to the pilot are set on (depth: kPilotDepth) and have no reason yet.
ActiveEffects ResolveStaticEffects(const SceneDescription& scene, const KnownParams& known);

// Whether some effect is left to the pilot.
bool NeedsPilot(const ActiveEffects& effects);

// The pilot's parameters: the known values, and the free absorptions
// (sigma_c_a, sigma_m_a) at 0, where fibres pass on the most light, so that
// depth and shadows are decided for the deepest paths an estimate can reach.
FurParams<double> PilotParams(const KnownParams& known);

// Renders each view at reduced size at PilotParams(known) with `effects`
// (which ResolveStaticEffects gave) and decides what is left; `medulla` is
// null when the medulla is off. A lobe whose parameters are not all known
// stays on: its share changes with them. Throws Interruption once
// `cancelled` returns true.
void RunPilot(const FiberScene& fibers, const SceneDescription& scene,
              const MedullaProfiles* medulla, const KnownParams& known, int threads,
              ActiveEffects* effects, const CancelCheck& cancelled = CancelCheck());

// The parameters that the image of these effects depends on: those of no
// enabled lobe (and, without the medulla, kappa, sigma_m_s, sigma_m_a and g)
// cannot be estimated.
std::array<bool, kNumFurParams> ParametersShown(LobeMask lobes, bool medulla);

// The effects, each with its reason and, from `energy`, its share of the
// image energy (null where not measured).
nlohmann::json EffectsToJson(const ActiveEffects& effects, const EffectEnergy* energy);

}  // namespace hairceres
