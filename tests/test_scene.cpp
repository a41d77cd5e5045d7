// The scene file: a valid scene's values, one SceneError per kind of mistake
// (naming the file and the JSON path), relative paths, groom building and
// transforms, the camera model, and the shipped default scene.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "render/groom.h"
#include "render/scene.h"
#include "test_support.h"

namespace hairceres {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const char* const kSource = "scenes/x.json";

json ValidScene() {
  return json::parse(R"({
    "comment": "a test scene",
    "groom": {"procedural": "furball",
              "options": {"num_strands": 50, "points_per_strand": 4, "radius": 0.003, "seed": 7},
              "transform": {"scale": 2, "rotate_deg": [0, 90, 0], "translate": [1, 2, 3]}},
    "views": [
      {"name": "front",
       "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "up": [0, 2, 0], "fov_deg": 30,
                  "width": 64, "height": 48},
       "lights": [
         {"type": "directional", "direction": [0, 0, 2], "irradiance": 1.5},
         {"type": "point", "position": [1, 2, 3], "intensity": 4},
         {"type": "sphere", "center": [2, 2, 2], "radius": 0.5, "radiance": 10, "comment": "key"},
         {"type": "environment", "radiance": 0.1}],
       "target": "targets/front.exr"},
      {"camera": {"position": [3, 0, 0], "look_at": [0, 0, 0], "fov_deg": 45, "width": 8, "height": 8},
       "lights": [{"type": "environment", "radiance": 1}]}
    ],
    "background": 0.25,
    "effects": {"max_depth": 7}
  })");
}

TEST(SceneParse, ValidSceneValues) {
  const SceneDescription s = ParseScene(ValidScene(), kSource, "/data/scenes");
  EXPECT_EQ(s.path, kSource);
  EXPECT_EQ(s.background, 0.25);
  EXPECT_EQ(s.effects.max_depth, 7);

  EXPECT_EQ(s.groom.kind, GroomSpec::Kind::kFurBall);
  EXPECT_EQ(s.groom.furball.num_strands, 50);
  EXPECT_EQ(s.groom.furball.points_per_strand, 4);
  EXPECT_EQ(s.groom.furball.radius, 0.003f);
  EXPECT_EQ(s.groom.furball.seed, 7u);
  EXPECT_EQ(s.groom.furball.sphere_radius, FurBallOptions{}.sphere_radius);  // default kept
  EXPECT_TRUE(s.groom.transform.isApprox(MakeGroomTransform(2, {0, 90, 0}, {1, 2, 3})));

  ASSERT_EQ(s.views.size(), 2u);
  const View& v = s.views[0];
  EXPECT_EQ(v.name, "front");
  EXPECT_EQ(v.target_path, "/data/scenes/targets/front.exr");
  EXPECT_EQ(v.camera.position, Eigen::Vector3d(0, 0, 3));
  EXPECT_EQ(v.camera.look_at, Eigen::Vector3d(0, 0, 0));
  EXPECT_TRUE(v.camera.up.isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_EQ(v.camera.fov_deg, 30);
  EXPECT_EQ(v.camera.width, 64);
  EXPECT_EQ(v.camera.height, 48);
  ASSERT_EQ(v.lights.size(), 4u);
  EXPECT_EQ(v.lights[0].type, LightType::kDirectional);
  EXPECT_TRUE(v.lights[0].direction.isApprox(Eigen::Vector3d(0, 0, 1)));  // normalised
  EXPECT_EQ(v.lights[0].irradiance, 1.5);
  EXPECT_EQ(v.lights[1].type, LightType::kPoint);
  EXPECT_EQ(v.lights[1].position, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(v.lights[1].intensity, 4);
  EXPECT_EQ(v.lights[2].type, LightType::kSphere);
  EXPECT_EQ(v.lights[2].position, Eigen::Vector3d(2, 2, 2));
  EXPECT_EQ(v.lights[2].radius, 0.5);
  EXPECT_EQ(v.lights[2].radiance, 10);
  EXPECT_EQ(v.lights[3].type, LightType::kEnvironment);
  EXPECT_EQ(v.lights[3].radiance, 0.1);

  const View& w = s.views[1];
  EXPECT_EQ(w.name, "view1");  // default name
  EXPECT_EQ(w.camera.up, Eigen::Vector3d(0, 1, 0));  // default up
  EXPECT_TRUE(w.target_path.empty());
}

TEST(SceneParse, DefaultsWhenOptionalKeysAreAbsent) {
  json doc = ValidScene();
  doc.erase("background");
  doc.erase("effects");
  doc["groom"] = json::parse(R"({"procedural": "swatch"})");
  const SceneDescription s = ParseScene(doc, kSource, "");
  EXPECT_EQ(s.background, 0.0);
  EXPECT_EQ(s.effects.max_depth, 0);  // auto
  for (EffectSwitch e : s.effects.lobes) EXPECT_EQ(e, EffectSwitch::kAuto);
  for (EffectSwitch e : s.effects.lights) EXPECT_EQ(e, EffectSwitch::kAuto);
  EXPECT_EQ(s.effects.medulla, EffectSwitch::kAuto);
  EXPECT_EQ(s.effects.shadow_rays, EffectSwitch::kAuto);
  EXPECT_EQ(s.groom.kind, GroomSpec::Kind::kSwatch);
  EXPECT_EQ(s.groom.swatch.num_strands, StraightSwatchOptions{}.num_strands);
  EXPECT_EQ(s.groom.transform, Eigen::Matrix4d::Identity());
  EXPECT_EQ(s.views[0].target_path, "targets/front.exr");  // empty base dir: as given
}

TEST(SceneParse, EffectSwitches) {
  json doc = ValidScene();
  doc["effects"] = json::parse(R"({"max_depth": "auto", "medulla": "off", "shadow_rays": "on",
      "lobes": {"R": "on", "TT": "off", "TTs": "off", "TRTs": "auto"},
      "lights": {"point": "off", "environment": "on"}})");
  const Effects e = ParseScene(doc, kSource, "").effects;
  EXPECT_EQ(e.max_depth, 0);
  EXPECT_EQ(e.medulla, EffectSwitch::kOff);
  EXPECT_EQ(e.shadow_rays, EffectSwitch::kOn);
  const std::array<EffectSwitch, 5> lobes = {EffectSwitch::kOn, EffectSwitch::kOff, EffectSwitch::kAuto,
                                             EffectSwitch::kOff, EffectSwitch::kAuto};
  EXPECT_EQ(e.lobes, lobes);
  const std::array<EffectSwitch, 4> lights = {EffectSwitch::kAuto, EffectSwitch::kOff, EffectSwitch::kAuto,
                                              EffectSwitch::kOn};
  EXPECT_EQ(e.lights, lights);
  // A scattered lobe cannot be on without the medulla.
  doc["effects"]["lobes"]["TRTs"] = "on";
  try {
    ParseScene(doc, kSource, "");
    ADD_FAILURE() << "no error";
  } catch (const SceneError& err) {
    EXPECT_EQ(std::string(err.what()), std::string(kSource) +
                                           ": effects.lobes.TRTs: \"on\" needs the medulla "
                                           "(effects.medulla is \"off\")");
  }
}

TEST(SceneParse, FileGroomAndMatrix) {
  json doc = ValidScene();
  doc["groom"] = json::parse(R"({"file": "../grooms/a.hair", "radius": 0.01,
      "matrix": [2, 0, 0, 1,  0, 2, 0, 2,  0, 0, 2, 3,  0, 0, 0, 1]})");
  const SceneDescription s = ParseScene(doc, kSource, "/data/scenes");
  EXPECT_EQ(s.groom.kind, GroomSpec::Kind::kFile);
  EXPECT_EQ(s.groom.file, "/data/grooms/a.hair");
  EXPECT_EQ(s.groom.radius, 0.01);
  Eigen::Matrix4d m;
  m << 2, 0, 0, 1, 0, 2, 0, 2, 0, 0, 2, 3, 0, 0, 0, 1;
  EXPECT_EQ(s.groom.transform, m);
}

// --- errors ----------------------------------------------------------------

struct ErrorCase {
  std::string name;
  std::function<void(json&)> mutate;
  std::string path;     // expected JSON path in the message
  std::string problem;  // expected fragment of the problem
};

std::function<void(json&)> Set(const std::string& pointer, json value) {
  return [pointer, value](json& doc) { doc[json::json_pointer(pointer)] = value; };
}
std::function<void(json&)> Erase(const std::string& pointer) {
  return [pointer](json& doc) {
    const json::json_pointer p(pointer);
    doc[p.parent_pointer()].erase(p.back());
  };
}
std::function<void(json&)> SetGroom(const std::string& groom_json) {
  return Set("/groom", json::parse(groom_json));
}

std::vector<ErrorCase> ErrorCases() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  return {
      // top level
      {"unknown_top_key", Set("/view", json::array()), "view", "unknown key"},
      {"missing_groom", Erase("/groom"), "groom", "required key is missing"},
      {"missing_views", Erase("/views"), "views", "required key is missing"},
      {"views_not_array", Set("/views", json::object()), "views", "must be an array"},
      {"empty_views", Set("/views", json::array()), "views", "at least one view"},
      {"background_negative", Set("/background", -1), "background", "must be >= 0"},
      {"background_string", Set("/background", "dark"), "background", "must be a number"},
      {"background_nan", Set("/background", nan), "background", "must be finite"},
      {"background_bool", Set("/background", true), "background", "must be a number"},
      {"effects_not_object", Set("/effects", 3), "effects", "must be an object"},
      {"effects_unknown", Set("/effects/depth", 3), "effects.depth", "unknown key"},
      {"max_depth_zero", Set("/effects/max_depth", 0), "effects.max_depth", "must be in [1, 1000]"},
      {"max_depth_float", Set("/effects/max_depth", 2.5), "effects.max_depth", "must be an integer"},
      {"max_depth_negative", Set("/effects/max_depth", -3), "effects.max_depth", "must be in [1, 1000]"},
      {"max_depth_word", Set("/effects/max_depth", "deep"), "effects.max_depth", "an integer or \"auto\""},
      {"medulla_bool", Set("/effects/medulla", false), "effects.medulla", "must be \"on\", \"off\" or \"auto\""},
      {"medulla_word", Set("/effects/medulla", "none"), "effects.medulla", "must be \"on\", \"off\" or \"auto\""},
      {"shadows_number", Set("/effects/shadow_rays", 1), "effects.shadow_rays", "must be \"on\""},
      {"lobes_not_object", Set("/effects/lobes", "R"), "effects.lobes", "must be an object"},
      {"lobe_unknown", Set("/effects/lobes/TRRT", "on"), "effects.lobes.TRRT", "unknown key"},
      {"lobe_word", Set("/effects/lobes/TT", "yes"), "effects.lobes.TT", "must be \"on\""},
      {"light_unknown", Set("/effects/lights/area", "off"), "effects.lights.area", "unknown key"},
      {"light_word", Set("/effects/lights/sphere", 0), "effects.lights.sphere", "must be \"on\""},
      // groom
      {"groom_not_object", Set("/groom", "fur.hair"), "groom", "must be an object"},
      {"groom_file_and_procedural", Set("/groom/file", "a.hair"), "groom", "exactly one"},
      {"groom_neither", SetGroom(R"({"options": {}})"), "groom", "exactly one"},
      {"groom_unknown_key", Set("/groom/scale", 2), "groom.scale", "unknown key"},
      {"procedural_unknown", Set("/groom/procedural", "cube"), "groom.procedural",
       "unknown procedural groom \"cube\""},
      {"procedural_not_string", Set("/groom/procedural", 1), "groom.procedural", "must be a string"},
      {"procedural_radius", Set("/groom/radius", 0.1), "groom.radius", "only allowed with \"file\""},
      {"options_unknown", Set("/groom/options/num_hairs", 5), "groom.options.num_hairs", "unknown key"},
      {"options_swatch_key_in_furball", Set("/groom/options/width", 5), "groom.options.width", "unknown key"},
      {"options_not_object", Set("/groom/options", json::array()), "groom.options", "must be an object"},
      {"options_radius_zero", Set("/groom/options/radius", 0), "groom.options.radius", "must be > 0"},
      {"options_num_strands_zero", Set("/groom/options/num_strands", 0), "groom.options.num_strands",
       "must be in [1,"},
      {"options_points_one", Set("/groom/options/points_per_strand", 1), "groom.options.points_per_strand",
       "must be in [2,"},
      {"options_length_jitter_one", Set("/groom/options/length_jitter", 1), "groom.options.length_jitter",
       "must be in [0, 1)"},
      {"options_clumping", Set("/groom/options/clumping", 1.5), "groom.options.clumping", "must be in [0, 1]"},
      {"options_curl_negative", Set("/groom/options/curl", -0.1), "groom.options.curl", "must be >= 0"},
      {"options_num_clumps_zero", Set("/groom/options/num_clumps", 0), "groom.options.num_clumps",
       "must be in [1,"},
      {"options_seed_negative", Set("/groom/options/seed", -1), "groom.options.seed", "must be >= 0"},
      {"options_seed_float", Set("/groom/options/seed", 1.5), "groom.options.seed", "must be an integer"},
      {"options_float_overflow", Set("/groom/options/length", 1e300), "groom.options.length", "float range"},
      {"options_too_many_points", Set("/groom/options/num_strands", 30000000), "groom.options", "exceeds 1e8"},
      {"swatch_width_zero", SetGroom(R"({"procedural": "swatch", "options": {"width": 0}})"),
       "groom.options.width", "must be > 0"},
      {"swatch_jitter", SetGroom(R"({"procedural": "swatch", "options": {"jitter": 2}})"),
       "groom.options.jitter", "must be in [0, 1]"},
      {"swatch_furball_key", SetGroom(R"({"procedural": "swatch", "options": {"sphere_radius": 1}})"),
       "groom.options.sphere_radius", "unknown key"},
      {"file_empty", SetGroom(R"({"file": ""})"), "groom.file", "must not be empty"},
      {"file_not_string", SetGroom(R"({"file": 3})"), "groom.file", "must be a string"},
      {"file_radius_negative", SetGroom(R"({"file": "a.hair", "radius": -1})"), "groom.radius", "must be > 0"},
      {"file_with_options", SetGroom(R"({"file": "a.hair", "options": {}})"), "groom.options",
       "only allowed with \"procedural\""},
      {"transform_scale_zero", Set("/groom/transform/scale", 0), "groom.transform.scale", "must be > 0"},
      {"transform_unknown", Set("/groom/transform/rotate", json::array({0, 0, 0})), "groom.transform.rotate",
       "unknown key"},
      {"transform_translate_short", Set("/groom/transform/translate", json::array({1, 2})),
       "groom.transform.translate", "must be an array of 3 numbers"},
      {"transform_rotate_string", Set("/groom/transform/rotate_deg/1", "ninety"), "groom.transform.rotate_deg[1]",
       "must be a number"},
      {"transform_and_matrix", Set("/groom/matrix", json::array({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1})),
       "groom.matrix", "not allowed together with \"transform\""},
      {"matrix_short", SetGroom(R"({"procedural": "swatch", "matrix": [1, 0, 0]})"), "groom.matrix",
       "must be an array of 16 numbers"},
      {"matrix_projective", SetGroom(R"({"procedural": "swatch",
                                         "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]})"),
       "groom.matrix", "last row must be [0, 0, 0, 1]"},
      {"matrix_singular", SetGroom(R"({"procedural": "swatch",
                                       "matrix": [1,0,0,0, 0,1,0,0, 0,0,0,0, 0,0,0,1]})"),
       "groom.matrix", "singular"},
      {"matrix_inf", Set("/groom", json{{"procedural", "swatch"},
                                        {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, inf, 0, 0, 0, 1}}}),
       "groom.matrix[11]", "must be finite"},
      // views
      {"view_not_object", Set("/views/0", 1), "views[0]", "must be an object"},
      {"view_unknown_key", Set("/views/0/light", json::array()), "views[0].light", "unknown key"},
      {"view_name_empty", Set("/views/0/name", ""), "views[0].name", "must not be empty"},
      {"view_name_chars", Set("/views/0/name", "front view"), "views[0].name", "may only contain"},
      {"view_name_duplicate", Set("/views/1/name", "front"), "views[1].name", "duplicate view name \"front\""},
      {"view_target_number", Set("/views/0/target", 5), "views[0].target", "must be a string"},
      {"missing_camera", Erase("/views/0/camera"), "views[0].camera", "required key is missing"},
      {"missing_lights", Erase("/views/0/lights"), "views[0].lights", "required key is missing"},
      {"no_lights", Set("/views/0/lights", json::array()), "views[0].lights", "at least one light"},
      {"lights_not_array", Set("/views/0/lights", json::object()), "views[0].lights", "must be an array"},
      // camera
      {"camera_unknown", Set("/views/0/camera/fov", 30), "views[0].camera.fov", "unknown key"},
      {"camera_missing_fov", Erase("/views/0/camera/fov_deg"), "views[0].camera.fov_deg",
       "required key is missing"},
      {"camera_missing_position", Erase("/views/1/camera/position"), "views[1].camera.position",
       "required key is missing"},
      {"fov_zero", Set("/views/0/camera/fov_deg", 0), "views[0].camera.fov_deg", "must be in (0, 180)"},
      {"fov_180", Set("/views/0/camera/fov_deg", 180), "views[0].camera.fov_deg", "must be in (0, 180)"},
      {"fov_negative", Set("/views/0/camera/fov_deg", -5), "views[0].camera.fov_deg", "must be in (0, 180)"},
      {"fov_string", Set("/views/0/camera/fov_deg", "30"), "views[0].camera.fov_deg", "must be a number"},
      {"fov_inf", Set("/views/0/camera/fov_deg", inf), "views[0].camera.fov_deg", "must be finite"},
      {"width_zero", Set("/views/0/camera/width", 0), "views[0].camera.width", "must be in [1, 16384]"},
      {"height_negative", Set("/views/0/camera/height", -1), "views[0].camera.height", "must be in [1, 16384]"},
      {"width_huge", Set("/views/0/camera/width", 100000), "views[0].camera.width", "must be in [1, 16384]"},
      {"width_float", Set("/views/0/camera/width", 64.5), "views[0].camera.width", "must be an integer"},
      {"width_integral_float", Set("/views/0/camera/width", 64.0), "views[0].camera.width", "must be an integer"},
      {"width_bool", Set("/views/0/camera/width", true), "views[0].camera.width", "must be an integer"},
      {"position_short", Set("/views/0/camera/position", json::array({0, 0})), "views[0].camera.position",
       "must be an array of 3 numbers"},
      {"position_element", Set("/views/0/camera/position/1", "y"), "views[0].camera.position[1]",
       "must be a number"},
      {"position_nan", Set("/views/0/camera/position/2", nan), "views[0].camera.position[2]", "must be finite"},
      {"look_at_is_position", Set("/views/0/camera/look_at", json::array({0, 0, 3})), "views[0].camera.look_at",
       "must differ from position"},
      {"up_zero", Set("/views/0/camera/up", json::array({0, 0, 0})), "views[0].camera.up", "non-zero"},
      // calibrated cameras
      {"calibrated_both_poses",
       Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5, 3.5], "width": 8, "height": 8,
           "world_to_camera": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
           "camera_to_world": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
       "views[1].camera", "exactly one of"},
      {"calibrated_no_pose", Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5, 3.5],
           "width": 8, "height": 8})")), "views[1].camera", "exactly one of"},
      {"calibrated_scaled_pose", Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5, 3.5],
           "width": 8, "height": 8, "camera_to_world": [2,0,0,0, 0,2,0,0, 0,0,2,0, 0,0,0,1]})")),
       "views[1].camera.camera_to_world", "must be a rotation"},
      {"calibrated_mirrored_pose", Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5, 3.5],
           "width": 8, "height": 8, "camera_to_world": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
       "views[1].camera.camera_to_world", "det +1"},
      {"calibrated_fx_zero", Set("/views/1/camera", json::parse(R"({"intrinsics": [0, 10, 3.5, 3.5],
           "width": 8, "height": 8, "camera_to_world": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
       "views[1].camera.intrinsics[0]", "must be > 0"},
      {"calibrated_short_intrinsics", Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5],
           "width": 8, "height": 8, "camera_to_world": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
       "views[1].camera.intrinsics", "must be an array [fx, fy, cx, cy]"},
      {"calibrated_with_fov", Set("/views/1/camera", json::parse(R"({"intrinsics": [10, 10, 3.5, 3.5],
           "width": 8, "height": 8, "fov_deg": 30, "camera_to_world": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})")),
       "views[1].camera.fov_deg", "unknown key"},
      // photographs: exposure, masks, colour space
      {"exposure_zero", Set("/views/0/exposure", 0), "views[0].exposure", "must be > 0"},
      {"exposure_word", Set("/views/0/exposure", "auto"), "views[0].exposure", "must be a number > 0 or \"fit\""},
      {"exposure_group_without_fit", Set("/views/0/exposure_group", "a"), "views[0].exposure_group",
       "only with \"exposure\": \"fit\""},
      {"mask_number", Set("/views/0/mask", 1), "views[0].mask", "must be a string"},
      {"color_space_unknown", Set("/views/0/color_space", "rec709"), "views[0].color_space",
       "must be \"srgb\" or \"linear\""},
      {"up_parallel", Set("/views/0/camera/up", json::array({0, 0, -1})), "views[0].camera.up", "parallel"},
      {"default_up_parallel", Set("/views/1/camera/position", json::array({0, 5, 0})), "views[1].camera.up",
       "parallel"},
      // lights
      {"light_not_object", Set("/views/0/lights/0", 1), "views[0].lights[0]", "must be an object"},
      {"light_missing_type", Erase("/views/0/lights/1/type"), "views[0].lights[1].type", "required key is missing"},
      {"light_unknown_type", Set("/views/0/lights/1/type", "spot"), "views[0].lights[1].type",
       "unknown light type \"spot\""},
      {"light_unknown_key", Set("/views/0/lights/3/color", json::array({1, 1, 1})), "views[0].lights[3].color",
       "unknown key"},
      {"light_other_types_key", Set("/views/0/lights/1/radius", 1), "views[0].lights[1].radius", "unknown key"},
      {"directional_zero", Set("/views/0/lights/0/direction", json::array({0, 0, 0})),
       "views[0].lights[0].direction", "non-zero"},
      {"directional_negative", Set("/views/0/lights/0/irradiance", -1), "views[0].lights[0].irradiance",
       "must be >= 0"},
      {"directional_missing_irradiance", Erase("/views/0/lights/0/irradiance"), "views[0].lights[0].irradiance",
       "required key is missing"},
      {"point_missing_intensity", Erase("/views/0/lights/1/intensity"), "views[0].lights[1].intensity",
       "required key is missing"},
      {"point_position_nan", Set("/views/0/lights/1/position/0", nan), "views[0].lights[1].position[0]",
       "must be finite"},
      {"sphere_radius_zero", Set("/views/0/lights/2/radius", 0), "views[0].lights[2].radius", "must be > 0"},
      {"sphere_radius_negative", Set("/views/0/lights/2/radius", -1), "views[0].lights[2].radius", "must be > 0"},
      {"sphere_missing_center", Erase("/views/0/lights/2/center"), "views[0].lights[2].center",
       "required key is missing"},
      {"sphere_radiance_negative", Set("/views/0/lights/2/radiance", -2), "views[0].lights[2].radiance",
       "must be >= 0"},
      {"environment_radiance_string", Set("/views/0/lights/3/radiance", "bright"), "views[0].lights[3].radiance",
       "must be a number"},
      {"environment_radiance_inf", Set("/views/0/lights/3/radiance", inf), "views[0].lights[3].radiance",
       "must be finite"},
  };
}

class SceneErrors : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(SceneErrors, NamesFileAndPath) {
  const ErrorCase& c = GetParam();
  json doc = ValidScene();
  c.mutate(doc);
  try {
    ParseScene(doc, kSource, "/data/scenes");
    FAIL() << "no SceneError for " << c.name;
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(std::string(kSource) + ": " + c.path + ": "), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.problem), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(Scene, SceneErrors, ::testing::ValuesIn(ErrorCases()),
                         [](const ::testing::TestParamInfo<ErrorCase>& info) { return info.param.name; });

TEST(SceneParse, RootMustBeObject) {
  try {
    ParseScene(json::array(), kSource, "");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()), std::string(kSource) + ": must be a JSON object, got an array []");
  }
}

TEST(SceneParse, CommentKeysAreIgnoredEverywhere) {
  json doc = ValidScene();
  doc["groom"]["comment"] = "x";
  doc["groom"]["options"]["comment"] = 1;
  doc["groom"]["transform"]["comment"] = json::object();
  doc["views"][0]["comment"] = "x";
  doc["views"][0]["camera"]["comment"] = "x";
  doc["effects"]["comment"] = "x";
  EXPECT_NO_THROW(ParseScene(doc, kSource, ""));
}

// --- files -----------------------------------------------------------------

class SceneFiles : public testing::TempDirTest {
 protected:
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
  template <typename Fn>
  static std::string ErrorOf(Fn fn) {
    return testing::ErrorMessageOf<SceneError>(fn);
  }

};

TEST_F(SceneFiles, RelativePathsResolveAgainstTheSceneFolder) {
  StraightSwatchOptions o;
  o.num_strands = 5;
  o.points_per_strand = 3;
  const Groom swatch = MakeStraightSwatch(o);
  fs::create_directories(dir_ / "grooms");
  SaveHair(swatch, (dir_ / "grooms" / "a.hair").string());
  json doc = ValidScene();
  doc["groom"] = json::parse(R"({"file": "../grooms/a.hair", "radius": 0.01})");
  const std::string path = Write("scenes/s.json", doc.dump(2));

  const SceneDescription s = LoadScene(path);
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(fs::path(s.groom.file), (dir_ / "grooms" / "a.hair").lexically_normal());
  EXPECT_EQ(fs::path(s.views[0].target_path), (dir_ / "scenes" / "targets" / "front.exr").lexically_normal());

  const Groom g = BuildGroom(s.groom);
  EXPECT_EQ(g.positions, swatch.positions);
  EXPECT_EQ(g.strand_offsets, swatch.strand_offsets);
  EXPECT_TRUE(g.radii.empty());
  EXPECT_EQ(g.default_radius, 0.01f);
}

TEST_F(SceneFiles, ErrorsNameTheFile) {
  const std::string missing = (dir_ / "nope.json").string();
  std::string msg = ErrorOf([&] { LoadScene(missing); });
  EXPECT_EQ(msg.rfind(missing + ": cannot open scene file", 0), 0u) << msg;

  const std::string bad = Write("bad.json", "{\"groom\": \n tru}");
  msg = ErrorOf([&] { LoadScene(bad); });
  EXPECT_EQ(msg.rfind(bad + ": invalid JSON", 0), 0u) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;

  const std::string overflow = Write("overflow.json", "{\"background\": 1e999}");
  msg = ErrorOf([&] { LoadScene(overflow); });
  EXPECT_EQ(msg.rfind(overflow + ": invalid JSON", 0), 0u) << msg;

  json doc = ValidScene();
  doc["views"][0]["lights"][2]["radius"] = 0;
  const std::string semantic = Write("semantic.json", doc.dump());
  msg = ErrorOf([&] { LoadScene(semantic); });
  EXPECT_EQ(msg, semantic + ": views[0].lights[2].radius: must be > 0, got 0");
}

// The in-memory parser (the fuzz target's entry point) is the loader.
TEST_F(SceneFiles, ParseSceneTextMatchesLoadScene) {
  const std::string text = ValidScene().dump();
  const std::string path = Write("scenes/s.json", text);
  const SceneDescription from_file = LoadScene(path);
  const SceneDescription from_text = ParseSceneText(text, path, (dir_ / "scenes").string());
  EXPECT_EQ(from_text.views.size(), from_file.views.size());
  EXPECT_EQ(from_text.views[0].target_path, from_file.views[0].target_path);
  EXPECT_EQ(from_text.groom.transform, from_file.groom.transform);
  EXPECT_EQ(ErrorOf([&] { ParseSceneText("{\"views\": 1, \"views\": 2}", "mem", ""); }),
            "mem: views: duplicate key");
  EXPECT_EQ(ErrorOf([&] { LoadScene(dir_.string()); }), dir_.string() + ": is a folder, not a scene file");
}

TEST_F(SceneFiles, DuplicateKeysAreRejectedWithTheirPath) {
  std::string text = ValidScene().dump();
  // Duplicate "width" inside views[1].camera and a top-level duplicate.
  const std::string camera_key = "\"camera\":{";
  const size_t second_camera = text.find(camera_key, text.find(camera_key) + 1);
  ASSERT_NE(second_camera, std::string::npos);
  std::string dup = text;
  dup.insert(second_camera + camera_key.size(), "\"width\":3,\"width\":4,");
  std::string msg = ErrorOf([&] { LoadScene(Write("dup.json", dup)); });
  EXPECT_NE(msg.find("dup.json: views[1].camera.width: duplicate key"), std::string::npos) << msg;

  std::string top = text;
  top.insert(1, "\"background\":1,");
  msg = ErrorOf([&] { LoadScene(Write("top.json", top)); });
  EXPECT_NE(msg.find("top.json: background: duplicate key"), std::string::npos) << msg;

  // Same key in sibling objects is fine.
  EXPECT_NO_THROW(LoadScene(Write("ok.json", text)));
}

TEST_F(SceneFiles, MissingGroomFileNamesTheGroomFile) {
  json doc = ValidScene();
  doc["groom"] = json::parse(R"({"file": "missing.hair"})");
  const SceneDescription s = LoadScene(Write("s.json", doc.dump()));
  try {
    BuildGroom(s.groom);
    FAIL();
  } catch (const GroomError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.hair"), std::string::npos) << e.what();
  }
}

// --- grooms and transforms ------------------------------------------------

TEST(SceneGroom, TransformOrderIsScaleRotateXYZTranslate) {
  // Rotating (0, 1, 0) by 90 degrees about X gives (0, 0, 1); then about Y, (1, 0, 0).
  const Eigen::Matrix4d m = MakeGroomTransform(2.0, {90, 90, 0}, {0, 0, 5});
  const Eigen::Vector4d p = m * Eigen::Vector4d(0, 1, 0, 1);
  EXPECT_TRUE(p.isApprox(Eigen::Vector4d(2, 0, 5, 1), 1e-12)) << p.transpose();
  // About Z last: (1, 0, 0) -> X: same -> Y(0): same -> Z(90): (0, 1, 0).
  const Eigen::Vector4d q = MakeGroomTransform(1.0, {90, 0, 90}, {1, 0, 0}) * Eigen::Vector4d(1, 0, 0, 1);
  EXPECT_TRUE(q.isApprox(Eigen::Vector4d(1, 1, 0, 1), 1e-12)) << q.transpose();
}

TEST(SceneGroom, BuildsTransformedProceduralGrooms) {
  const SceneDescription s = ParseScene(ValidScene(), kSource, "");
  const Groom built = BuildGroom(s.groom);
  Groom expected = MakeFurBall(s.groom.furball);
  expected.Transform(MakeGroomTransform(2, {0, 90, 0}, {1, 2, 3}).cast<float>());
  EXPECT_EQ(built, expected);
  EXPECT_NEAR(built.default_radius, 0.006f, 1e-7);

  json doc = ValidScene();
  doc["groom"] = json::parse(R"({"procedural": "swatch", "options": {"num_strands": 4, "points_per_strand": 2},
                                 "matrix": [1,0,0,10, 0,1,0,0, 0,0,1,0, 0,0,0,1]})");
  const Groom swatch = BuildGroom(ParseScene(doc, kSource, "").groom);
  StraightSwatchOptions o;
  o.num_strands = 4;
  o.points_per_strand = 2;
  const Groom plain = MakeStraightSwatch(o);
  ASSERT_EQ(swatch.num_points(), plain.num_points());
  for (int i = 0; i < plain.num_points(); ++i) {
    EXPECT_EQ(swatch.point(i), plain.point(i) + Eigen::Vector3f(10, 0, 0));
  }
}

TEST(SceneGroom, BadProgrammaticTransformThrows) {
  GroomSpec spec;
  spec.kind = GroomSpec::Kind::kSwatch;
  spec.swatch.num_strands = 2;
  spec.scene_path = "code";
  spec.transform(3, 2) = 1.0;
  EXPECT_THROW(BuildGroom(spec), SceneError);
}

// --- camera ----------------------------------------------------------------

Camera TestCamera() {
  Camera c;
  c.position = Eigen::Vector3d(1, 2, 3);
  c.look_at = Eigen::Vector3d(-1, 0.5, -2);
  c.up = Eigen::Vector3d(0.1, 1, 0);
  c.fov_deg = 35;
  c.width = 96;
  c.height = 64;
  return c;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / kPi;
}

TEST(SceneCamera, CentreLooksAtLookAt) {
  const Camera c = TestCamera();
  const Ray r = c.GenerateRay(c.width / 2.0, c.height / 2.0);
  EXPECT_EQ(r.origin, c.position);
  EXPECT_NEAR(r.dir.norm(), 1.0, 1e-14);
  EXPECT_LT((r.dir - (c.look_at - c.position).normalized()).norm(), 1e-14);
}

TEST(SceneCamera, EdgesSpanTheFieldOfView) {
  const Camera c = TestCamera();
  const double w = c.width, h = c.height;
  const Ray top = c.GenerateRay(w / 2, 0), bottom = c.GenerateRay(w / 2, h);
  const Ray left = c.GenerateRay(0, h / 2), right = c.GenerateRay(w, h / 2);
  EXPECT_NEAR(AngleDeg(top.dir, bottom.dir), c.fov_deg, 1e-10);
  const double fov_x = 2.0 * std::atan(std::tan(0.5 * c.fov_deg * kPi / 180.0) * w / h) * 180.0 / kPi;
  EXPECT_NEAR(AngleDeg(left.dir, right.dir), fov_x, 1e-10);
  // The corners: the diagonal half-angle of the image plane.
  const Ray tl = c.GenerateRay(0, 0), br = c.GenerateRay(w, h);
  const double diag = std::hypot(c.TanHalfFovX(), c.TanHalfFovY());
  EXPECT_NEAR(AngleDeg(tl.dir, br.dir), 2.0 * std::atan(diag) * 180.0 / kPi, 1e-10);
  EXPECT_NEAR(AngleDeg(tl.dir, c.Forward()), std::atan(diag) * 180.0 / kPi, 1e-10);
}

TEST(SceneCamera, TopLeftIsUpAndLeft) {
  const Camera c = TestCamera();
  const Ray tl = c.GenerateRay(0, 0);
  EXPECT_GT(tl.dir.dot(c.TrueUp()), 0.0);
  EXPECT_LT(tl.dir.dot(c.Right()), 0.0);
  const Ray br = c.GenerateRay(c.width, c.height);
  EXPECT_LT(br.dir.dot(c.TrueUp()), 0.0);
  EXPECT_GT(br.dir.dot(c.Right()), 0.0);
  // The frame is orthonormal and right-handed with forward = -z (as in OpenGL).
  EXPECT_NEAR(c.Right().dot(c.Forward()), 0.0, 1e-14);
  EXPECT_NEAR(c.TrueUp().dot(c.Forward()), 0.0, 1e-14);
  EXPECT_LT((c.Right().cross(c.TrueUp()) + c.Forward()).norm(), 1e-14);
  // The up vector's tilt is kept: true up lies in the plane of up and forward.
  EXPECT_NEAR(c.TrueUp().dot(c.Forward().cross(c.up)), 0.0, 1e-14);
}

TEST(SceneCamera, PixelCentresAreEvenlySpacedOnTheImagePlane) {
  const Camera c = TestCamera();
  // Image-plane coordinates of the ray through pixel centre (i + 0.5, j + 0.5).
  for (int j : {0, 17, 63}) {
    for (int i : {0, 40, 95}) {
      const Ray r = c.GenerateRay(i + 0.5, j + 0.5);
      const double x = r.dir.dot(c.Right()) / r.dir.dot(c.Forward());
      const double y = r.dir.dot(c.TrueUp()) / r.dir.dot(c.Forward());
      EXPECT_NEAR(x, ((i + 0.5) / c.width * 2 - 1) * c.TanHalfFovX(), 1e-12);
      EXPECT_NEAR(y, (1 - (j + 0.5) / c.height * 2) * c.TanHalfFovY(), 1e-12);
    }
  }
}

// A calibrated camera (OpenCV's convention) built from a look-at camera's
// frame and intrinsics makes the same rays, to 1e-12, over the whole image;
// also through the scene file, as world_to_camera and as camera_to_world.
TEST(SceneCamera, CalibratedCameraMatchesTheLookAtCamera) {
  testing::TestRng rng(5);
  for (int trial = 0; trial < 8; ++trial) {
    Camera look;
    look.position = Eigen::Vector3d(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(2, 5));
    look.look_at = Eigen::Vector3d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5));
    look.up = Eigen::Vector3d(rng.Uniform(-0.3, 0.3), 1.0, rng.Uniform(-0.3, 0.3));
    look.fov_deg = rng.Uniform(10, 90);
    look.width = 8 + 13 * trial;
    look.height = 6 + 7 * trial;
    const Camera::Calibration k = look.AsCalibration();
    // OpenCV's pose: X_c = R X_w + t, R's rows the camera's axes.
    const Eigen::Matrix3d r = k.camera_to_world.transpose();
    const Eigen::Vector3d t = -r * look.position;
    json w2c = json::array(), c2w = json::array();
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) {
        w2c.push_back(i == 3 ? (j == 3 ? 1.0 : 0.0) : (j == 3 ? t(i) : r(i, j)));
        c2w.push_back(i == 3 ? (j == 3 ? 1.0 : 0.0) : (j == 3 ? look.position(i) : k.camera_to_world(i, j)));
      }
    }
    for (const auto& [key, pose] : {std::pair<std::string, json>{"world_to_camera", w2c}, {"camera_to_world", c2w}}) {
      json doc = ValidScene();
      doc["views"][1]["camera"] = {{"intrinsics", {k.fx, k.fy, k.cx, k.cy}}, {key, pose},
                                   {"width", look.width}, {"height", look.height}};
      const Camera calibrated = ParseScene(doc, kSource, "").views[1].camera;
      ASSERT_TRUE(calibrated.calibration.has_value());
      for (double py : {0.0, 0.5, 3.25, double(look.height)}) {
        for (double px : {0.0, 0.5, 5.75, double(look.width)}) {
          const Ray a = look.GenerateRay(px, py), b = calibrated.GenerateRay(px, py);
          EXPECT_LT((a.origin - b.origin).norm(), 1e-12) << key;
          EXPECT_LT((a.dir - b.dir).norm(), 1e-12) << key << " trial " << trial << " at " << px << ", " << py;
        }
      }
    }
  }
}

// OpenCV's axes: x right, y down, z forward; (cx, cy) is the centre of the
// top-left pixel's offset, u = fx x / z + cx.
TEST(SceneCamera, CalibratedCameraProjectsAsOpenCvDoes) {
  Camera c;
  c.width = 20;
  c.height = 10;
  c.position = Eigen::Vector3d(1, 2, 3);
  Camera::Calibration k;
  k.fx = 40, k.fy = 30, k.cx = 9.5, k.cy = 4.0;
  c.calibration = k;  // identity rotation: the camera looks along +z, y down
  const Eigen::Vector3d point(1.5, 2.25, 5.0);  // in the camera frame (0.5, 0.25, 2)
  const double u = k.fx * 0.5 / 2.0 + k.cx, v = k.fy * 0.25 / 2.0 + k.cy;
  const Ray ray = c.GenerateRay(u + 0.5, v + 0.5);  // our coordinates: OpenCV's plus half a pixel
  EXPECT_LT((ray.dir - (point - c.position).normalized()).norm(), 1e-14);
}

TEST(SceneParse, PhotographKeys) {
  json doc = ValidScene();
  doc["views"][0]["exposure"] = "fit";
  doc["views"][0]["exposure_group"] = "both";
  doc["views"][0]["mask"] = "masks/front.png";
  doc["views"][0]["color_space"] = "linear";
  doc["views"][1]["exposure"] = 0.25;
  const SceneDescription s = ParseScene(doc, kSource, "/data/scenes");
  EXPECT_TRUE(s.views[0].fit_exposure);
  EXPECT_EQ(s.views[0].exposure_group, "both");
  EXPECT_EQ(s.views[0].mask_path, "/data/scenes/masks/front.png");
  EXPECT_EQ(s.views[0].color_space, TargetColorSpace::kLinear);
  EXPECT_FALSE(s.views[1].fit_exposure);
  EXPECT_EQ(s.views[1].exposure, 0.25);
  EXPECT_EQ(s.views[1].color_space, TargetColorSpace::kFromFile);
  EXPECT_TRUE(s.views[1].mask_path.empty());
  // A fitted view without a group is a group of its own.
  doc["views"][0].erase("exposure_group");
  EXPECT_EQ(ParseScene(doc, kSource, "").views[0].exposure_group, "front");
}

// --- the shipped default scene --------------------------------------------

TEST(SceneDefault, ParsesAndFramesTheFurBall) {
  const SceneDescription s = LoadScene(std::string(HAIRCERES_SOURCE_DIR) + "/data/scenes/default.json");
  EXPECT_EQ(s.groom.kind, GroomSpec::Kind::kFurBall);
  ASSERT_EQ(s.views.size(), 1u);
  const View& v = s.views[0];
  EXPECT_EQ(v.camera.width, 128);
  EXPECT_EQ(v.camera.height, 128);
  int spheres = 0, environments = 0;
  for (const Light& l : v.lights) {
    spheres += l.type == LightType::kSphere;
    environments += l.type == LightType::kEnvironment;
  }
  EXPECT_GE(spheres, 2);
  EXPECT_EQ(environments, 1);

  // The groom's extent on the image: about 70% of the frame.
  const Groom groom = BuildGroom(s.groom);
  const Camera& c = v.camera;
  double x_min = 1e9, x_max = -1e9, y_min = 1e9, y_max = -1e9;
  for (int i = 0; i < groom.num_points(); ++i) {
    const Eigen::Vector3d d = groom.point(i).cast<double>() - c.position;
    const double x = d.dot(c.Right()) / d.dot(c.Forward()) / c.TanHalfFovX();
    const double y = d.dot(c.TrueUp()) / d.dot(c.Forward()) / c.TanHalfFovY();
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    y_min = std::min(y_min, y), y_max = std::max(y_max, y);
  }
  EXPECT_GT((x_max - x_min) / 2, 0.6);
  EXPECT_LT((x_max - x_min) / 2, 0.8);
  EXPECT_GT((y_max - y_min) / 2, 0.6);
  EXPECT_LT((y_max - y_min) / 2, 0.8);
  // Sphere lights stay out of the frame (the camera would see them directly):
  // no point of their surface projects into it.
  for (const Light& l : v.lights) {
    if (l.type != LightType::kSphere) continue;
    for (int i = 0; i <= 64; ++i) {
      for (int j = 0; j < 128; ++j) {
        const double theta = kPi * i / 64, phi = 2 * kPi * j / 128;
        const Eigen::Vector3d q =
            l.position + l.radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                                    std::sin(theta) * std::sin(phi), std::cos(theta));
        const Eigen::Vector3d d = q - c.position;
        const double x = d.dot(c.Right()) / d.dot(c.Forward()) / c.TanHalfFovX();
        const double y = d.dot(c.TrueUp()) / d.dot(c.Forward()) / c.TanHalfFovY();
        ASSERT_TRUE(d.dot(c.Forward()) <= 0 || std::abs(x) > 1 || std::abs(y) > 1)
            << "sphere light at " << l.position.transpose() << " is in the frame";
      }
    }
  }
}

}  // namespace
}  // namespace hairceres
