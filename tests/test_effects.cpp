// Effects a scene switches off: the render is bit-identical (same seed) to the
// full simulation where the effect contributes nothing, the disabled effects'
// counters and energies stay zero, and "auto" decides from the parameters and
// a pilot render.
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render/effects.h"
#include "render/render_image.h"
#include "render/scene_setup.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Every effect on, fixed: no pilot.
json AllOn(int max_depth = 3) {
  json effects = json::parse(R"({"medulla": "on", "shadow_rays": "on",
      "lobes": {"R": "on", "TT": "on", "TRT": "on", "TTs": "on", "TRTs": "on"},
      "lights": {"directional": "on", "point": "on", "sphere": "on", "environment": "on"}})");
  effects["max_depth"] = max_depth;
  return effects;
}

class EffectsTest : public testing::TempDirTest {
 protected:
  // A straight swatch of `strands` strands seen face-on under a sphere light,
  // a directional light and an environment (radiances as given).
  std::string WriteScene(const std::string& name, const json& effects, int strands = 48,
                         double environment = 0.05, double sphere = 20.0) {
    return WriteScene(name, effects, strands,
                      {{{"type", "sphere"}, {"center", {0.6, 1.3, 1.0}}, {"radius", 0.2}, {"radiance", sphere}},
                       {{"type", "directional"}, {"direction", {-0.3, 0.2, 1.0}}, {"irradiance", 0.5}},
                       {{"type", "environment"}, {"radiance", environment}}});
  }
  std::string WriteScene(const std::string& name, const json& effects, int strands, const json& lights) {
    json scene = {
        {"groom",
         {{"procedural", "swatch"},
          {"options",
           {{"num_strands", strands}, {"points_per_strand", 4}, {"length", 1.0}, {"width", 0.5},
            {"depth", 0.05}, {"radius", 0.01}, {"seed", 3}}}}},
        {"views",
         {{{"camera",
            {{"position", {0.0, 0.5, 1.5}}, {"look_at", {0.0, 0.5, 0.0}}, {"fov_deg", 25.0},
             {"width", 12}, {"height", 12}}},
           {"lights", lights}}}},
        {"effects", effects}};
    const fs::path path = dir_ / (name + ".json");
    std::ofstream(path) << scene.dump(2);
    return path.string();
  }

  // `defensive` overrides the config's defensive share: it follows the
  // medulla's scattered lobes (BcsdfConfig), so renders with and without
  // them sample differently, and comparing their images bit for bit needs
  // the same sampling.
  static ImageRenderResult Render(const SceneSetup& s, const FurParams<double>& p, int spp = 4,
                                  std::optional<double> defensive = std::nullopt) {
    BcsdfConfig config = s.config;
    if (defensive) config.defensive_fraction = *defensive;
    const PathTracer tracer(*s.fibers, s.scene.views[0], 0, s.scene.background, config,
                            s.render_settings);
    ImageRenderOptions options;
    options.spp = spp;
    options.seed = 11;
    options.threads = 2;
    return RenderViewImage(tracer, p, config, options);
  }

  static SceneSetup Setup(const std::string& path, const FurParams<double>& p) {
    return SetUpScene(path, 2, DefaultMedullaRange(), KnownParams::All(p));
  }
};

bool SameImage(const Image& a, const Image& b) { return a.pixels == b.pixels; }

double Sum(const Image& image) {
  double s = 0.0;
  for (float v : image.pixels) s += v;
  return s;
}

// At eta = 2 and sigma_c_a = 1e4 every crossing of the cortex is at least
// sqrt(1 - 1/eta^2) radii long, so that TT, TRT, TTs and TRTs vanish exactly
// (exp underflows): only R shows.
TEST_F(EffectsTest, LobesOffRenderAsTheFullModelWhereTheyVanish) {
  FurParams<double> p = SeedTruth();
  p[kEta] = 2.0;
  p[kSigmaCA] = 1e4;
  json only_r = AllOn();
  only_r["lobes"] = {{"R", "on"}, {"TT", "off"}, {"TRT", "off"}, {"TTs", "off"}, {"TRTs", "off"}};
  only_r["medulla"] = "auto";  // no lobe crosses the fibre: off
  const SceneSetup full = Setup(WriteScene("full", AllOn()), p);
  const SceneSetup r = Setup(WriteScene("r", only_r), p);
  EXPECT_FALSE(r.effects.medulla);
  EXPECT_EQ(r.medulla, nullptr);  // the profiles are not built
  EXPECT_EQ(r.effects.lobes, LobeBit(kLobeR));
  const ImageRenderResult a = Render(full, p, 4, 0.0), b = Render(r, p, 4, 0.0);
  EXPECT_GT(Sum(a.radiance), 0.0);
  EXPECT_TRUE(SameImage(a.radiance, b.radiance));
  for (int k = kLobeTT; k < kNumLobes; ++k) {
    EXPECT_EQ(b.counters.lobe_samples[k], 0u) << kLobeNames[k];
    EXPECT_EQ(b.energy.lobes[k], 0.0) << kLobeNames[k];
  }
  EXPECT_EQ(b.energy.medulla, 0.0);
  EXPECT_DOUBLE_EQ(b.energy.lobes[kLobeR], b.energy.total);
  // Where the lobes do show, switching them off changes the image.
  const FurParams<double> truth = SeedTruth();
  EXPECT_FALSE(SameImage(Render(full, truth).radiance, Render(r, truth).radiance));
}

// The medulla switched off is kappa = 0; with all absorption and scattering
// at 0 an index-matched medulla shows nothing either (F = 0 exactly at s = 0).
TEST_F(EffectsTest, MedullaOffRendersAsAMedullaThatDoesNothing) {
  FurParams<double> p = SeedTruth();
  p[kSigmaCA] = p[kSigmaMS] = p[kSigmaMA] = 0.0;
  json off = AllOn();
  off["medulla"] = "off";
  off["lobes"]["TTs"] = off["lobes"]["TRTs"] = "auto";
  const SceneSetup with = Setup(WriteScene("with", AllOn()), p);
  const SceneSetup without = Setup(WriteScene("without", off), p);
  ASSERT_NE(with.medulla, nullptr);
  EXPECT_EQ(without.medulla, nullptr);
  EXPECT_EQ(without.effects.lobes, kAllLobes & ~kScatteredLobes);
  const ImageRenderResult a = Render(with, p, 4, 0.0), b = Render(without, p, 4, 0.0);
  EXPECT_TRUE(SameImage(a.radiance, b.radiance));
  EXPECT_EQ(b.energy.medulla, 0.0);
  EXPECT_EQ(b.counters.lobe_samples[kLobeTTs] + b.counters.lobe_samples[kLobeTRTs], 0u);
  // At the seed truth the medulla scatters: on and off differ.
  const ImageRenderResult c = Render(with, SeedTruth());
  EXPECT_GT(c.energy.medulla, 0.0);
  EXPECT_FALSE(SameImage(c.radiance, Render(without, SeedTruth()).radiance));
}

// A light type switched off renders as its lights at zero power.
TEST_F(EffectsTest, LightTypeOffRendersAsItsLightsAtZeroPower) {
  const FurParams<double> p = SeedTruth();
  json off = AllOn();
  off["lights"]["environment"] = "off";
  const SceneSetup dark = Setup(WriteScene("dark", AllOn(), 48, 0.0), p);
  const SceneSetup switched = Setup(WriteScene("switched", off), p);
  const ImageRenderResult a = Render(dark, p), b = Render(switched, p);
  EXPECT_TRUE(SameImage(a.radiance, b.radiance));
  EXPECT_EQ(b.energy.sources[int(LightType::kEnvironment)], 0.0);
  EXPECT_GT(b.energy.sources[int(LightType::kSphere)], 0.0);
  const ImageRenderResult lit = Render(Setup(WriteScene("lit", AllOn()), p), p);
  EXPECT_GT(lit.energy.sources[int(LightType::kEnvironment)], 0.0);
  EXPECT_FALSE(SameImage(a.radiance, lit.radiance));
}

// A single straight strand lit along the view cannot shadow itself, nor
// reach itself by reflection (R): without shadow rays and with depth 1 it
// renders as with both, and traces no shadow ray. (Lobes that cross the fibre
// can re-hit it: the tracer's exit offset of 2.1 radii is shorter than chords
// at grazing theta.)
TEST_F(EffectsTest, ShadowsAndDepthOffOnAStrandThatCannotOccludeItself) {
  const FurParams<double> p = SeedTruth();
  json full_effects = AllOn(4);
  full_effects["lobes"] = {{"R", "on"}, {"TT", "off"}, {"TRT", "off"}, {"TTs", "off"}, {"TRTs", "off"}};
  json bare = full_effects;
  bare["max_depth"] = 1;
  bare["shadow_rays"] = "off";
  const json frontal = {{{"type", "directional"}, {"direction", {0.0, 0.0, 1.0}}, {"irradiance", 2.0}}};
  const SceneSetup full = Setup(WriteScene("full", full_effects, 1, frontal), p);
  const SceneSetup reduced = Setup(WriteScene("reduced", bare, 1, frontal), p);
  const ImageRenderResult a = Render(full, p, 64), b = Render(reduced, p, 64);
  EXPECT_GT(Sum(a.radiance), 0.0);
  EXPECT_EQ(a.counters.occluded_shadow_rays, 0u);
  for (int d = 1; d < EffectEnergy::kDepths; ++d) EXPECT_EQ(a.energy.depth[d], 0.0) << d;
  EXPECT_TRUE(SameImage(a.radiance, b.radiance));
  EXPECT_GT(a.counters.shadow_rays, 0u);
  EXPECT_EQ(b.counters.shadow_rays, 0u);
  EXPECT_LT(b.counters.rays(), a.counters.rays());
  for (int d = 1; d < EffectEnergy::kDepths; ++d) EXPECT_EQ(b.energy.depth[d], 0.0) << d;
  // The dense swatch does shadow and scatter between its fibres.
  const ImageRenderResult dense = Render(Setup(WriteScene("dense", AllOn(4)), p), p, 16);
  EXPECT_GT(dense.counters.occluded_shadow_rays, 0u);
  EXPECT_GT(dense.energy.depth[1], 0.0);
}

// "auto" by the pilot: a lone straight strand lit along the view needs no
// shadow rays and no scattering between fibres; in the dense swatch the
// fibres shadow one another and paths go deeper.
TEST_F(EffectsTest, AutoDecidesDepthAndShadowsFromThePilot) {
  const FurParams<double> p = SeedTruth();
  json r_only = json::object();
  r_only["lobes"] = {{"R", "on"}, {"TT", "off"}, {"TRT", "off"}, {"TTs", "off"}, {"TRTs", "off"}};
  const json frontal = {{{"type", "directional"}, {"direction", {0.0, 0.0, 1.0}}, {"irradiance", 2.0}}};
  const SceneSetup lone = Setup(WriteScene("lone", r_only, 1, frontal), p);
  ASSERT_TRUE(lone.effects.pilot.has_value());
  EXPECT_EQ(lone.effects.max_depth, 1) << lone.effects.reasons.at("max_depth");
  EXPECT_FALSE(lone.effects.shadow_rays) << lone.effects.reasons.at("shadow_rays");
  EXPECT_EQ(lone.effects.light_types, 1u << int(LightType::kDirectional));
  const SceneSetup dense = Setup(WriteScene("dense", json::object()), p);
  EXPECT_GT(dense.effects.max_depth, 1) << dense.effects.reasons.at("max_depth");
  EXPECT_TRUE(dense.effects.shadow_rays) << dense.effects.reasons.at("shadow_rays");
  EXPECT_EQ(dense.effects.lobes, kAllLobes);
  EXPECT_EQ(dense.render_settings.max_depth, dense.effects.max_depth);
}

// The energy tally: lobe energies add up to the total on one-vertex paths,
// and the sources and depths always do.
TEST_F(EffectsTest, EnergiesAddUp) {
  const FurParams<double> p = SeedTruth();
  const ImageRenderResult one = Render(Setup(WriteScene("one", AllOn(1)), p), p, 8);
  double lobes = 0.0, sources = 0.0;
  for (double e : one.energy.lobes) lobes += e;
  for (double e : one.energy.sources) sources += e;
  EXPECT_NEAR(lobes, one.energy.total, 1e-9 * one.energy.total);
  EXPECT_NEAR(sources, one.energy.total, 1e-9 * one.energy.total);
  EXPECT_NEAR(one.energy.medulla, one.energy.lobes[kLobeTTs] + one.energy.lobes[kLobeTRTs],
              1e-9 * one.energy.total);
  EXPECT_NEAR(one.energy.total, Sum(one.radiance), 1e-5 * one.energy.total);
  const ImageRenderResult deep = Render(Setup(WriteScene("deep", AllOn(4)), p), p, 8);
  double depths = 0.0;
  for (double e : deep.energy.depth) depths += e;
  EXPECT_NEAR(depths, deep.energy.total, 1e-9 * deep.energy.total);
  for (int d = 4; d < EffectEnergy::kDepths; ++d) EXPECT_EQ(deep.energy.depth[d], 0.0);
}

// A parameter that ParametersShown leaves out has an exactly zero derivative
// under those effects, and each one it keeps shows somewhere.
TEST(ParametersShown, MatchesTheBcsdfsDerivatives) {
  using Jet10 = ceres::Jet<double, kNumFurParams>;
  const MedullaProfiles& profiles = testing::DefaultTestProfiles();
  testing::TestRng rng(5);
  const std::vector<std::pair<LobeMask, bool>> cases = {
      {kAllLobes, true},           {kAllLobes & ~kScatteredLobes, true},
      {kAllLobes, false},          {LobeBit(kLobeR), false},
      {LobeBit(kLobeTTs), true},   {LobeBit(kLobeTT) | LobeBit(kLobeTRTs), true}};
  for (const auto& [lobes, medulla] : cases) {
    SCOPED_TRACE(::testing::Message() << "lobes " << lobes << " medulla " << medulla);
    const std::array<bool, kNumFurParams> shown = ParametersShown(lobes, medulla);
    const BcsdfConfig config{medulla ? &profiles : nullptr, lobes};
    std::array<double, kNumFurParams> largest{};
    for (int n = 0; n < 400; ++n) {
      const FurParams<double> p = testing::RandomParams(rng, 0.05);
      FurParams<Jet10> pj;
      for (int i = 0; i < kNumFurParams; ++i) pj[i] = Jet10(p[i], i);
      const BcsdfQuery q{rng.Uniform(-1.2, 1.2), rng.Uniform(-1.2, 1.2), rng.Uniform(-kPi, kPi),
                         rng.Uniform(-0.95, 0.95)};
      const Jet10 v = EvaluateBcsdf(pj, q, config).total;
      for (int i = 0; i < kNumFurParams; ++i) largest[i] = std::max(largest[i], std::abs(v.v[i]));
    }
    for (int i = 0; i < kNumFurParams; ++i) {
      if (shown[i]) {
        EXPECT_GT(largest[i], 0.0) << kFurParamNames[i];
      } else {
        EXPECT_EQ(largest[i], 0.0) << kFurParamNames[i];
      }
    }
  }
}

}  // namespace
}  // namespace hairceres

namespace hairceres {
namespace {

// "auto" from the parameters alone: a kappa known to be 0 switches the
// medulla off, a sigma_m_s known to be 0 the scattered lobes; unknown values
// decide nothing.
TEST(ResolveStaticEffects, KnownParametersSwitchEffectsOff) {
  SceneDescription scene;
  scene.views.resize(1);
  scene.views[0].lights = {Light::Sphere(Eigen::Vector3d(0, 0, 3), 0.5, 10.0)};
  KnownParams known;
  known.values[kKappa] = 0.0;
  EXPECT_TRUE(ResolveStaticEffects(scene, known).medulla);  // not known
  known.known[kKappa] = true;
  const ActiveEffects no_medulla = ResolveStaticEffects(scene, known);
  EXPECT_FALSE(no_medulla.medulla);
  EXPECT_EQ(no_medulla.lobes & kScatteredLobes, 0u);
  EXPECT_EQ(no_medulla.reasons.at("medulla"), "auto: kappa = 0");
  KnownParams no_scattering = KnownParams::All(SeedTruth());
  no_scattering.values[kSigmaMS] = 0.0;
  const ActiveEffects clear = ResolveStaticEffects(scene, no_scattering);
  EXPECT_TRUE(clear.medulla);
  EXPECT_EQ(clear.lobes, kAllLobes & ~kScatteredLobes);
  // Light types the view lacks are off; the sphere stays on for the pilot.
  EXPECT_EQ(clear.light_types, 1u << int(LightType::kSphere));
  EXPECT_EQ(clear.reasons.count("lights.sphere"), 0u);
  EXPECT_TRUE(NeedsPilot(clear));
}

}  // namespace
}  // namespace hairceres
