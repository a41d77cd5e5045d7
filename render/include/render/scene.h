// The JSON scene description: which groom, seen from which cameras under
// which lights, and the loader that validates it.
//
// SCENE FILE SCHEMA (all lengths in the groom's units; all radiometric
// quantities are luminance, scalars >= 0):
//
//   {
//     "groom":      GROOM,                      required
//     "views":      [VIEW, ...],                required, at least one
//     "background": number >= 0,                optional, default 0: the constant
//                                               radiance seen by camera rays that
//                                               hit neither a fibre nor a light
//     "effects":    EFFECTS                     optional: what is simulated
//   }
//
//   EFFECTS (every key optional; SWITCH is "on", "off" or "auto", default
//   "auto": decided from the scene and the parameters, see render/effects.h):
//     {"max_depth": int in [1, 1000] | "auto",  scattering events on fibres per
//                                               path (1: no scattering between fibres)
//      "lobes": {"R": SWITCH, "TT": SWITCH, "TRT": SWITCH, "TTs": SWITCH, "TRTs": SWITCH},
//      "medulla": SWITCH,                       off: kappa = 0, no scattered lobes
//                                               ("TTs"/"TRTs" "on" is then an error)
//      "shadow_rays": SWITCH,                   off: lights are never occluded
//      "lights": {"directional": SWITCH, "point": SWITCH, "sphere": SWITCH,
//                 "environment": SWITCH}}       off: the view's lights of that type
//                                               emit nothing
//
//   GROOM is one of
//     {"file": "path.hair" | "path.tfx",        relative to the scene file's folder
//      "radius": number > 0}                    optional: replaces every fibre radius
//                                               (in the file's units, i.e. before
//                                               the transform)
//     {"procedural": "swatch" | "furball",
//      "options": {...}}                        optional; the fields of
//                                               StraightSwatchOptions / FurBallOptions
//                                               (render/groom.h) by name, each optional
//                                               (default: the struct's default):
//        swatch:  num_strands >= 1, points_per_strand >= 2, length > 0, width > 0,
//                 depth >= 0, radius > 0, jitter in [0, 1], seed (integer >= 0)
//        furball: num_strands >= 1, points_per_strand >= 2, sphere_radius > 0,
//                 length > 0, length_jitter in [0, 1), radius > 0, curl >= 0,
//                 curl_turns >= 0, clumping in [0, 1], num_clumps >= 1,
//                 lean_deg in [0, 90] (strands lean toward -y, as combed fur),
//                 seed (integer >= 0)
//        (num_strands * points_per_strand <= 1e8)
//   plus, optionally, at most one of
//      "transform": {"scale": number > 0,        default 1
//                    "rotate_deg": [rx, ry, rz], default [0, 0, 0], degrees,
//                                                right-handed about the axes
//                    "translate": [x, y, z]}     default [0, 0, 0]
//                   applied as p' = T * Rz * Ry * Rx * (scale * p): scale, then
//                   rotate about X, then Y, then Z, then translate;
//      "matrix": [16 numbers]                   row-major 4x4 affine matrix (last
//                                               row 0 0 0 1, invertible linear part);
//                                               p' = M * p
//   Fibre radii follow the transform (Groom::Transform: times cbrt |det|).
//
//   VIEW:
//     {"name": string,                          optional, default "view<i>"; unique
//                                               among the views, characters
//                                               [A-Za-z0-9_.-] (used in file names)
//      "camera": CAMERA,                        required
//      "lights": [LIGHT, ...],                  required, at least one
//      "target": "image path",                  optional: the measured image to fit,
//                                               relative to the scene file's folder
//                                               (not opened by the loader)
//      "color_space": "srgb" | "linear",        optional: how the target's integer
//                                               values decode (default: as the file
//                                               declares; an integer image that
//                                               declares nothing is an error)
//      "mask": "image path",                    optional: same size as the view;
//                                               nonzero (first channel) = the pixel
//                                               counts, zero = it is not fur
//      "exposure": number > 0 | "fit",          optional, default 1: the rendered
//                                               view is scaled by it before it meets
//                                               the target; "fit" estimates it
//      "exposure_group": string}                optional, with "fit": views of one
//                                               group share one fitted exposure
//                                               (default: each view its own)
//
//   CAMERA is either the look-at form
//     {"position": [x, y, z],                   required
//      "look_at":  [x, y, z],                   required, != position
//      "up":       [x, y, z],                   optional, default [0, 1, 0]; not
//                                               parallel to look_at - position
//      "fov_deg":  number in (0, 180),          required, the vertical field of view
//      "width":  int in [1, 16384],             required, pixels
//      "height": int in [1, 16384]}             required, pixels
//   or a calibrated pinhole camera (OpenCV's convention: camera axes x right,
//   y down, z forward; pixel (u, v) = (0, 0) is the centre of the top-left
//   pixel; for COLMAP's cameras.txt, whose top-left pixel centre is (0.5,
//   0.5), subtract 0.5 from cx and cy)
//     {"intrinsics": [fx, fy, cx, cy],          required; fx, fy > 0, in pixels
//      "world_to_camera": [16 numbers]          exactly one of the two: a row-major
//      | "camera_to_world": [16 numbers],       rigid 4x4 matrix (rotation with
//                                               det +1, last row 0 0 0 1)
//      "width": int, "height": int}             required, pixels
//   A camera point X_c = (x, y, z) projects to u = fx x / z + cx,
//   v = fy y / z + cy.
//
//   LIGHT is one of
//     {"type": "directional", "direction": [x, y, z], "irradiance": E}
//         direction points toward the light (normalised on load, must be
//         non-zero); E is the irradiance on a surface facing the light.
//     {"type": "point", "position": [x, y, z], "intensity": I}
//         isotropic; irradiance I / d^2 at distance d.
//     {"type": "sphere", "center": [x, y, z], "radius": r > 0, "radiance": L}
//         a uniformly emitting sphere, seen from outside (and from inside) with
//         radiance L. It does not occlude other lights or fibres.
//     {"type": "environment", "radiance": L}
//         constant radiance L from every direction not blocked by a fibre.
//   All keys of a light are required.
//
// Every object may also hold a "comment" key (any JSON value), which is
// ignored. Any other key not listed above is an error, as are wrong types
// (e.g. 4.5 or true for an int), non-finite numbers and missing required
// keys. Errors are thrown as SceneError with a one-line message
//   "<scene file>: <json path>: <problem>"
// e.g. "scenes/x.json: views[0].lights[1].radius: must be > 0".
#pragma once

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "render/groom.h"
#include "render/image_io.h"

namespace hairceres {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A ray with a unit direction.
struct Ray {
  Eigen::Vector3d origin;
  Eigen::Vector3d dir;
};

// A pinhole perspective camera. Image coordinates are continuous: pixel
// (i, j) covers [i, i + 1) x [j, j + 1), (0, 0) is the top-left corner of the
// image, x grows to the right and y downward; pixel centres are at
// (i + 0.5, j + 0.5), and (width / 2, height / 2) looks exactly at look_at.
struct Camera {
  Eigen::Vector3d position = Eigen::Vector3d(0, 0, 1);
  Eigen::Vector3d look_at = Eigen::Vector3d::Zero();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  double fov_deg = 40.0;  // vertical
  int width = 128;
  int height = 128;

  // A calibrated camera instead of the look-at form (position is then the
  // camera's centre; look_at, up and fov_deg are unused).
  struct Calibration {
    double fx = 1.0, fy = 1.0, cx = 0.0, cy = 0.0;  // OpenCV: (0, 0) is the top-left pixel's centre
    Eigen::Matrix3d camera_to_world = Eigen::Matrix3d::Identity();  // columns: camera x, y, z in the world
  };
  std::optional<Calibration> calibration;

  // The calibrated camera that makes the same rays as this look-at camera.
  Calibration AsCalibration() const;

  // The ray from the camera position through image point (px, py). Any
  // (px, py) is accepted (the corners are (0, 0) and (width, height)); the
  // direction is unit length.
  Ray GenerateRay(double px, double py) const;

  // The camera frame of the look-at form: forward (unit, toward look_at),
  // right and up (unit, orthogonal; up is `up` made orthogonal to forward).
  // The image plane at distance 1 spans [-tan_half_x, tan_half_x] x
  // [-tan_half_y, tan_half_y].
  Eigen::Vector3d Forward() const;
  Eigen::Vector3d Right() const;
  Eigen::Vector3d TrueUp() const;
  double TanHalfFovY() const;
  double TanHalfFovX() const;  // TanHalfFovY() * width / height
};

enum class LightType { kDirectional, kPoint, kSphere, kEnvironment };
const char* LightTypeName(LightType type);

// A light as a tagged struct: the fields a type does not use stay zero.
struct Light {
  LightType type = LightType::kEnvironment;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // directional: unit, toward the light
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   // point: position; sphere: centre
  double radius = 0.0;      // sphere
  double irradiance = 0.0;  // directional: E
  double intensity = 0.0;   // point: I
  double radiance = 0.0;    // sphere, environment: L

  bool is_delta() const { return type == LightType::kDirectional || type == LightType::kPoint; }

  // `direction` is normalised here.
  static Light Directional(const Eigen::Vector3d& direction, double irradiance);
  static Light Point(const Eigen::Vector3d& position, double intensity);
  static Light Sphere(const Eigen::Vector3d& center, double radius, double radiance);
  static Light Environment(double radiance);
};

struct View {
  std::string name;
  Camera camera;
  std::vector<Light> lights;
  std::string target_path;  // resolved; empty if the view has no target
  TargetColorSpace color_space = TargetColorSpace::kFromFile;
  std::string mask_path;    // resolved; empty: every pixel counts
  double exposure = 1.0;    // the rendered view's scale (the start, when fitted)
  bool fit_exposure = false;
  std::string exposure_group;  // with fit_exposure: views of a group share one exposure
};

struct GroomSpec {
  enum class Kind { kFile, kSwatch, kFurBall };
  Kind kind = Kind::kFurBall;
  std::string file;     // kFile: resolved path
  double radius = 0.0;  // kFile: > 0 replaces every radius; 0 keeps the file's
  StraightSwatchOptions swatch;  // kSwatch
  FurBallOptions furball;        // kFurBall
  // Applied after loading/generating (identity by default); affine.
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  std::string scene_path;  // for error messages
};

inline constexpr int kNumLightTypes = 4;  // LightType's values
inline constexpr int kNumSceneLobes = 5;  // R, TT, TRT, TTs, TRTs (render/bcsdf.h's Lobe)

enum class EffectSwitch { kAuto, kOn, kOff };
const char* EffectSwitchName(EffectSwitch s);

// The scene's "effects" section as written: what render/effects.h resolves.
struct Effects {
  int max_depth = 0;  // 0: "auto"
  std::array<EffectSwitch, kNumSceneLobes> lobes{};
  EffectSwitch medulla = EffectSwitch::kAuto;
  EffectSwitch shadow_rays = EffectSwitch::kAuto;
  std::array<EffectSwitch, kNumLightTypes> lights{};  // by LightType
};

struct SceneDescription {
  std::string path;  // the scene file (or the source name given to ParseScene)
  GroomSpec groom;
  std::vector<View> views;
  double background = 0.0;
  Effects effects;
};

// Reads and validates a scene file; relative paths in it resolve against its
// folder. Throws SceneError.
SceneDescription LoadScene(const std::string& path);

// Parses and validates a scene file's text (LoadScene without the file).
SceneDescription ParseSceneText(const std::string& text, const std::string& source_name,
                                const std::string& base_dir);

// Validates an already parsed document. `source_name` prefixes error messages
// and becomes SceneDescription::path; relative paths resolve against
// `base_dir` (empty: the current directory).
SceneDescription ParseScene(const nlohmann::json& doc, const std::string& source_name,
                            const std::string& base_dir);

// Loads or generates the groom, applies the radius override and the
// transform. GroomError from the groom loader propagates unchanged (its
// message names the groom file); a groom that fails Groom::Validate() after
// the transform throws SceneError naming the scene file.
Groom BuildGroom(const GroomSpec& spec);

// The transform of a "transform" object: T(translate) * Rz * Ry * Rx * S(scale).
Eigen::Matrix4d MakeGroomTransform(double scale, const Eigen::Vector3d& rotate_deg,
                                   const Eigen::Vector3d& translate);

}  // namespace hairceres
