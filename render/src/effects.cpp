#include "render/effects.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "render/render_image.h"

namespace hairceres {
namespace {

std::string Percent(double share) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g%%", 100.0 * share);
  return text;
}

std::string LightKey(int type) { return std::string("lights.") + LightTypeName(LightType(type)); }

// The reason of an effect the scene switches on or off; empty for "auto".
std::string SceneReason(EffectSwitch s) {
  return s == EffectSwitch::kAuto ? std::string() : std::string("scene: ") + EffectSwitchName(s);
}

void SetLobe(ActiveEffects* e, int lobe, bool on, const std::string& reason) {
  e->lobes = on ? (e->lobes | LobeBit(lobe)) : (e->lobes & ~LobeBit(lobe));
  e->reasons[std::string(kLobeNames[lobe])] = reason;
}

void SetLightType(ActiveEffects* e, int type, bool on, const std::string& reason) {
  e->light_types = on ? (e->light_types | (1u << type)) : (e->light_types & ~(1u << type));
  e->reasons[LightKey(type)] = reason;
}

// The medulla is invisible when only R (which never enters the fibre) is on.
constexpr LobeMask kLobesThroughTheMedulla = kAllLobes & ~LobeBit(kLobeR);

// An "auto" medulla that kappa did not rule out, once the lobes are known.
void DecideMedullaFromLobes(ActiveEffects* e) {
  if (!(e->lobes & kLobesThroughTheMedulla)) {
    e->medulla = false;
    e->reasons["medulla"] = "auto: no lobe crosses the fibre";
  } else {
    e->reasons["medulla"] = "auto: kappa is not known to be 0";
  }
}

}  // namespace

KnownParams KnownParams::All(const FurParams<double>& p) {
  KnownParams k;
  k.values = p;
  k.known.fill(true);
  return k;
}

RenderSettings ActiveEffects::Settings() const {
  RenderSettings s;
  s.max_depth = max_depth;
  s.shadow_rays = shadow_rays;
  s.light_types = light_types;
  return s;
}

std::string ActiveEffects::Summary() const {
  std::string s;
  for (int k = 0; k < kNumLobes; ++k) {
    if (lobes & LobeBit(k)) s += std::string(kLobeNames[k]) + " ";
  }
  s += medulla ? "medulla" : "no medulla";
  s += ", depth " + std::to_string(max_depth);
  s += shadow_rays ? ", shadows" : ", no shadows";
  s += "; lights:";
  for (int t = 0; t < kNumLightTypes; ++t) {
    if (light_types & (1u << t)) s += std::string(" ") + LightTypeName(LightType(t));
  }
  return s;
}

ActiveEffects ResolveStaticEffects(const SceneDescription& scene, const KnownParams& known) {
  const Effects& sw = scene.effects;
  ActiveEffects e;
  // Medulla.
  if (sw.medulla != EffectSwitch::kAuto) {
    e.medulla = sw.medulla == EffectSwitch::kOn;
    e.reasons["medulla"] = SceneReason(sw.medulla);
  } else if (known.Is(kKappa, 0.0)) {
    e.medulla = false;
    e.reasons["medulla"] = "auto: kappa = 0";
  }
  // Lobes: the scene's, then what the parameters rule out.
  for (int k = 0; k < kNumLobes; ++k) {
    if (sw.lobes[k] != EffectSwitch::kAuto) {
      SetLobe(&e, k, sw.lobes[k] == EffectSwitch::kOn, SceneReason(sw.lobes[k]));
    } else if (k >= kLobeTTs && !e.medulla) {
      SetLobe(&e, k, false, "auto: no medulla");
    } else if (k >= kLobeTTs && known.Is(kSigmaMS, 0.0)) {
      SetLobe(&e, k, false, "auto: sigma_m_s = 0 (the medulla does not scatter)");
    }
  }
  bool lobes_decided = true;
  for (int k = 0; k < kNumLobes; ++k) lobes_decided = lobes_decided && e.reasons.count(std::string(kLobeNames[k]));
  if (lobes_decided && !e.reasons.count("medulla")) DecideMedullaFromLobes(&e);
  // Depth and shadows: the scene's, else the pilot's.
  if (sw.max_depth > 0) {
    e.max_depth = sw.max_depth;
    e.reasons["max_depth"] = "scene: " + std::to_string(sw.max_depth);
  } else {
    e.max_depth = kPilotDepth;
  }
  if (sw.shadow_rays != EffectSwitch::kAuto) {
    e.shadow_rays = sw.shadow_rays == EffectSwitch::kOn;
    e.reasons["shadow_rays"] = SceneReason(sw.shadow_rays);
  }
  // Light types: those of no view, or whose lights have no power, are off.
  for (int t = 0; t < kNumLightTypes; ++t) {
    if (sw.lights[t] != EffectSwitch::kAuto) {
      SetLightType(&e, t, sw.lights[t] == EffectSwitch::kOn, SceneReason(sw.lights[t]));
      continue;
    }
    bool present = false, powered = false;
    for (const View& view : scene.views) {
      for (const Light& light : view.lights) {
        if (int(light.type) != t) continue;
        present = true;
        powered = powered || light.irradiance > 0.0 || light.intensity > 0.0 || light.radiance > 0.0;
      }
    }
    if (!present) {
      SetLightType(&e, t, false, std::string("auto: no ") + LightTypeName(LightType(t)) + " light");
    } else if (!powered) {
      SetLightType(&e, t, false, "auto: no power");
    }
  }
  return e;
}

bool NeedsPilot(const ActiveEffects& e) {
  for (int k = 0; k < kNumLobes; ++k) {
    if (!e.reasons.count(std::string(kLobeNames[k]))) return true;
  }
  for (int t = 0; t < kNumLightTypes; ++t) {
    if (!e.reasons.count(LightKey(t))) return true;
  }
  return !e.reasons.count("medulla") || !e.reasons.count("max_depth") ||
         !e.reasons.count("shadow_rays");
}

FurParams<double> PilotParams(const KnownParams& known) {
  FurParams<double> p = known.values;
  for (int i : {kSigmaCA, kSigmaMA}) {
    if (!known.known[i]) p[i] = 0.0;
  }
  return p;
}

void RunPilot(const FiberScene& fibers, const SceneDescription& scene,
              const MedullaProfiles* medulla, const KnownParams& known, int threads,
              ActiveEffects* e, const CancelCheck& cancelled) {
  const FurParams<double> p = PilotParams(known);
  const auto start = std::chrono::steady_clock::now();
  RenderSettings settings = e->Settings();
  settings.record_occluded = settings.shadow_rays;
  EffectEnergy energy;
  for (size_t v = 0; v < scene.views.size(); ++v) {
    // The same view at a lower resolution: the same picture, fewer pixels.
    View view = scene.views[v];
    const int side = std::max(view.camera.width, view.camera.height);
    const int stride = (side + kPilotMaxSide - 1) / kPilotMaxSide;
    view.camera.width = std::max(1, view.camera.width / stride);
    view.camera.height = std::max(1, view.camera.height / stride);
    const int pixels = view.camera.width * view.camera.height;
    const PathTracer tracer(fibers, view, int(v), scene.background, e->Config(medulla), settings);
    ImageRenderOptions options;
    options.spp = std::max(1, kPilotPathsPerView / pixels);
    options.seed = 0x9170 + v;
    options.threads = threads;
    options.cancelled = cancelled;
    const ImageRenderResult pilot = RenderViewImage(tracer, p, e->Config(medulla), options);
    if (pilot.cancelled) throw Interruption("pilot render interrupted");
    energy.Add(pilot.energy);
  }
  e->pilot = energy;
  const auto pending = [&](const std::string& name) { return !e->reasons.count(name); };
  // A pilot with a non-finite pixel measures nothing: every effect left to it
  // stays on (the render itself reports the pixel).
  double sum = energy.total + energy.shadowed + energy.medulla;
  for (double x : energy.lobes) sum += x;
  for (double x : energy.depth) sum += x;
  if (!std::isfinite(sum)) {
    const std::string why = "auto: on (the pilot's energy is not finite)";
    for (int k = 0; k < kNumLobes; ++k) {
      if (pending(std::string(kLobeNames[k]))) SetLobe(e, k, true, why);
    }
    for (int t = 0; t < kNumLightTypes; ++t) {
      if (pending(LightKey(t))) SetLightType(e, t, true, why);
    }
    for (const char* name : {"medulla", "max_depth", "shadow_rays"}) {
      if (pending(name)) e->reasons[name] = why;
    }
    e->pilot_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return;
  }

  for (int k = 0; k < kNumLobes; ++k) {
    const std::string name(kLobeNames[k]);
    if (!pending(name)) continue;
    const double share = energy.Share(energy.lobes[k]);
    const std::array<bool, kNumFurParams> depends = ParametersShown(LobeBit(k), e->medulla);
    std::string free;
    for (int i = 0; i < kNumFurParams; ++i) {
      if (depends[i] && !known.known[i]) free += (free.empty() ? "" : ", ") + std::string(kFurParamNames[i]);
    }
    if (!free.empty()) {
      SetLobe(e, k, true, "auto: " + Percent(share) + " of the pilot's energy; depends on free " + free);
      continue;
    }
    const bool on = share >= kAutoLobeShare;
    SetLobe(e, k, on,
            "auto: " + Percent(share) + " of the pilot's energy" +
                (on ? "" : " (< " + Percent(kAutoLobeShare) + ")"));
  }
  if (pending("medulla")) DecideMedullaFromLobes(e);
  if (pending("max_depth")) {
    // Deepest first: the energy of the vertices beyond each depth.
    double beyond = 0.0;
    int depth = std::min(settings.max_depth, EffectEnergy::kDepths);
    for (; depth > 1; --depth) {
      if (beyond + energy.depth[depth - 1] > kAutoDepthResidual * energy.total) break;
      beyond += energy.depth[depth - 1];
    }
    e->max_depth = depth;
    e->reasons["max_depth"] = "auto: deeper vertices carry " + Percent(energy.Share(beyond)) +
                              " of the pilot's energy (<= " + Percent(kAutoDepthResidual) +
                              ", pilot depth " + std::to_string(settings.max_depth) + ")";
  }
  if (pending("shadow_rays")) {
    const double unshadowed = energy.total + energy.shadowed;
    const double share = unshadowed > 0.0 ? energy.shadowed / unshadowed : 0.0;
    e->shadow_rays = share >= kAutoShadowShare;
    e->reasons["shadow_rays"] = "auto: fibres block " + Percent(share) + " of the light" +
                                (e->shadow_rays ? "" : " (< " + Percent(kAutoShadowShare) + ")");
  }
  for (int t = 0; t < kNumLightTypes; ++t) {
    if (!pending(LightKey(t))) continue;
    const double share = energy.Share(energy.sources[t]);
    const bool on = share >= kAutoLightShare;
    SetLightType(e, t, on,
                 "auto: " + Percent(share) + " of the pilot's energy" +
                     (on ? "" : " (< " + Percent(kAutoLightShare) + ")"));
  }
  e->pilot_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::array<bool, kNumFurParams> ParametersShown(LobeMask lobes, bool medulla) {
  std::array<bool, kNumFurParams> shown{};
  const auto show = [&](std::initializer_list<int> params) {
    for (int i : params) shown[i] = true;
  };
  const bool unscattered_inside = lobes & (LobeBit(kLobeTT) | LobeBit(kLobeTRT));
  const bool scattered = medulla && (lobes & kScatteredLobes);
  // Every lobe: the cuticle (eta, l), the tilt (alpha; the scattered lobes'
  // entry is tilted). Only unscattered lobes have M and N (beta_m, beta_n).
  if (lobes & kAllLobes) show({kAlpha, kEta, kLayers});
  if (lobes & (LobeBit(kLobeR) | LobeBit(kLobeTT) | LobeBit(kLobeTRT))) show({kBetaM, kBetaN});
  // Lobes that cross the fibre: cortex absorption, and the medulla's extinction.
  if (unscattered_inside || scattered) show({kSigmaCA});
  if (medulla && (unscattered_inside || scattered)) show({kKappa, kSigmaMS, kSigmaMA});
  if (scattered) show({kG});
  return shown;
}

nlohmann::json EffectsToJson(const ActiveEffects& e, const EffectEnergy* energy) {
  using json = nlohmann::json;
  const auto share = [&](double x) { return energy ? json(energy->Share(x)) : json(nullptr); };
  const auto reason = [&](const std::string& name) {
    const auto it = e.reasons.find(name);
    return it == e.reasons.end() ? std::string() : it->second;
  };
  json lobes = json::object();
  for (int k = 0; k < kNumLobes; ++k) {
    const std::string name(kLobeNames[k]);
    lobes[name] = {{"on", bool(e.lobes & LobeBit(k))}, {"why", reason(name)},
                   {"share", share(energy ? energy->lobes[k] : 0.0)}};
  }
  json lights = json::object();
  for (int t = 0; t < kNumLightTypes; ++t) {
    lights[LightTypeName(LightType(t))] = {{"on", bool(e.light_types & (1u << t))},
                                           {"why", reason(LightKey(t))},
                                           {"share", share(energy ? energy->sources[t] : 0.0)}};
  }
  json depth = json::array();
  if (energy) {
    for (int d = 0; d < EffectEnergy::kDepths; ++d) depth.push_back(energy->Share(energy->depth[d]));
    while (!depth.empty() && depth.back().get<double>() == 0.0) depth.erase(depth.size() - 1);
  }
  json j = {
      {"summary", e.Summary()},
      {"lobes", lobes},
      {"medulla", {{"on", e.medulla}, {"why", reason("medulla")}, {"share", share(energy ? energy->medulla : 0.0)}}},
      {"max_depth", {{"value", e.max_depth}, {"why", reason("max_depth")},
                     {"share_by_depth", energy ? depth : json(nullptr)}}},
      {"shadow_rays", {{"on", e.shadow_rays}, {"why", reason("shadow_rays")}}},
      {"lights", lights},
      {"background_share", share(energy ? energy->sources[PathOp::kBackground] : 0.0)},
  };
  if (e.pilot) {
    const EffectEnergy& p = *e.pilot;
    json pilot_lobes = json::object();
    for (int k = 0; k < kNumLobes; ++k) pilot_lobes[std::string(kLobeNames[k])] = p.Share(p.lobes[k]);
    const double unshadowed = p.total + p.shadowed;
    j["pilot"] = {{"paths", p.paths},
                  {"seconds", e.pilot_seconds},
                  {"lobe_shares", pilot_lobes},
                  {"medulla_share", p.Share(p.medulla)},
                  {"shadowed_share", unshadowed > 0.0 ? p.shadowed / unshadowed : 0.0}};
  }
  return j;
}

}  // namespace hairceres
