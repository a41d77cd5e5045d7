#include "render/scene.h"

#include "render/bcsdf.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <utility>

#include <glog/logging.h>
#include <nlohmann/json.hpp>

namespace hairceres {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxImageSide = 16384;
constexpr int kMaxDepth = 1000;
constexpr double kMaxGroomPoints = 1e8;
constexpr const char* kCommentKey = "comment";

std::string JsonTypeName(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "an integer";
    case json::value_t::number_float: return "a number";
    case json::value_t::string: return "a string";
    case json::value_t::array: return "an array";
    case json::value_t::object: return "an object";
    default: return "an unsupported value";
  }
}

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

// A JSON value together with where it is, for error messages.
class Node {
 public:
  Node(const json& value, std::string path, const std::string& source)
      : value_(&value), path_(std::move(path)), source_(&source) {}

  const json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  const std::string& source() const { return *source_; }

  [[noreturn]] void Fail(const std::string& problem) const {
    throw SceneError(*source_ + ": " + (path_.empty() ? "" : path_ + ": ") + problem);
  }
  [[noreturn]] void FailType(const std::string& expected) const {
    Fail("must be " + expected + ", got " + JsonTypeName(*value_) + " " + Abbreviated());
  }

  std::string ChildPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  Node Element(size_t i) const {
    return Node((*value_)[i], path_ + "[" + std::to_string(i) + "]", *source_);
  }

 private:
  // The value as JSON text, cut short so that messages stay one line.
  std::string Abbreviated() const {
    std::string text = value_->dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return text;
  }

  const json* value_;
  std::string path_;
  const std::string* source_;
};

// An object whose keys have been checked against the allowed ones.
class ObjectNode {
 public:
  ObjectNode(const Node& node, std::initializer_list<const char*> allowed) : node_(node) {
    if (!node.value().is_object()) node.FailType("an object");
    for (const auto& item : node.value().items()) {
      const std::string& key = item.key();
      if (key == kCommentKey) continue;
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
        std::string expected;
        for (const char* a : allowed) expected += std::string(expected.empty() ? "" : ", ") + a;
        Node(item.value(), node.ChildPath(key), node.source())
            .Fail("unknown key (expected " + (expected.empty() ? std::string("none") : expected) + ")");
      }
    }
  }

  bool Has(const std::string& key) const { return node_.value().contains(key); }
  Node Required(const std::string& key) const {
    if (!Has(key)) Node(node_.value(), node_.ChildPath(key), node_.source()).Fail("required key is missing");
    return Get(key);
  }
  std::optional<Node> Optional(const std::string& key) const {
    if (!Has(key)) return std::nullopt;
    return Get(key);
  }
  const Node& node() const { return node_; }

 private:
  Node Get(const std::string& key) const {
    return Node(node_.value().at(key), node_.ChildPath(key), node_.source());
  }
  Node node_;
};

// A real interval for range checks.
struct Interval {
  double lo = -kInf;
  bool lo_open = true;
  double hi = kInf;
  bool hi_open = true;

  bool Contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string Describe() const {
    std::ostringstream s;
    if (hi == kInf) {
      s << (lo_open ? "> " : ">= ") << lo;
    } else if (lo == -kInf) {
      s << (hi_open ? "< " : "<= ") << hi;
    } else {
      s << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    }
    return s.str();
  }
};
constexpr Interval kAnyReal{};
constexpr Interval kPositive{0.0, true, kInf, true};
constexpr Interval kNonNegative{0.0, false, kInf, true};
constexpr Interval kUnitClosed{0.0, false, 1.0, false};
constexpr Interval kLeanRange{0.0, false, 90.0, false};  // degrees
constexpr Interval kUnitHalfOpen{0.0, false, 1.0, true};
constexpr Interval kFov{0.0, true, 180.0, true};

double ReadNumber(const Node& node, const Interval& range = kAnyReal) {
  // json::is_number() is false for booleans, so true/false are rejected here.
  if (!node.value().is_number()) node.FailType("a number");
  const double v = node.value().get<double>();
  if (!std::isfinite(v)) node.Fail("must be finite");
  if (!range.Contains(v)) node.Fail("must be " + range.Describe() + ", got " + node.value().dump());
  return v;
}

// The groom options are floats: also reject values that overflow a float.
float ReadFloat(const Node& node, const Interval& range) {
  const double v = ReadNumber(node, range);
  if (std::abs(v) > std::numeric_limits<float>::max()) node.Fail("is out of the float range");
  return static_cast<float>(v);
}

int ReadInt(const Node& node, int lo, int hi) {
  if (!node.value().is_number_integer()) node.FailType("an integer");
  // Non-negative integers parse as unsigned and may exceed int64.
  const bool in_range = node.value().is_number_unsigned()
                            ? node.value().get<uint64_t>() <= static_cast<uint64_t>(hi) &&
                                  static_cast<int64_t>(node.value().get<uint64_t>()) >= lo
                            : node.value().get<int64_t>() >= lo && node.value().get<int64_t>() <= hi;
  if (!in_range) {
    node.Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
              node.value().dump());
  }
  return static_cast<int>(node.value().get<int64_t>());
}

uint64_t ReadSeed(const Node& node) {
  if (!node.value().is_number_integer()) node.FailType("an integer");
  if (!node.value().is_number_unsigned()) node.Fail("must be >= 0, got " + node.value().dump());
  return node.value().get<uint64_t>();
}

std::string ReadString(const Node& node) {
  if (!node.value().is_string()) node.FailType("a string");
  std::string s = node.value().get<std::string>();
  if (s.empty()) node.Fail("must not be empty");
  return s;
}

Eigen::Vector3d ReadVec3(const Node& node) {
  if (!node.value().is_array() || node.value().size() != 3) node.FailType("an array of 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = ReadNumber(node.Element(i));
  return v;
}

// Unit vector of a non-zero (and not absurdly small or large) input.
Eigen::Vector3d ReadDirection(const Node& node) {
  const Eigen::Vector3d v = ReadVec3(node);
  const double norm = v.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) node.Fail("must be a non-zero vector");
  return v / norm;
}

std::string ResolvePath(const std::string& path, const std::string& base_dir) {
  const fs::path p(path);
  if (p.is_absolute() || base_dir.empty()) return p.lexically_normal().string();
  return (fs::path(base_dir) / p).lexically_normal().string();
}

// ---------------------------------------------------------------------------
// groom

void ReadOptional(const ObjectNode& o, const char* key, const Interval& range, float* out) {
  if (auto n = o.Optional(key)) *out = ReadFloat(*n, range);
}
void ReadOptional(const ObjectNode& o, const char* key, int lo, int hi, int* out) {
  if (auto n = o.Optional(key)) *out = ReadInt(*n, lo, hi);
}
void ReadOptionalSeed(const ObjectNode& o, uint64_t* out) {
  if (auto n = o.Optional("seed")) *out = ReadSeed(*n);
}

constexpr int kMaxCount = 100000000;

void CheckPointCount(const ObjectNode& o, int num_strands, int points_per_strand) {
  if (static_cast<double>(num_strands) * points_per_strand > kMaxGroomPoints) {
    o.node().Fail("num_strands * points_per_strand = " +
                  std::to_string(static_cast<int64_t>(num_strands) * points_per_strand) +
                  " exceeds 1e8 points");
  }
}

StraightSwatchOptions ParseSwatchOptions(const Node& node) {
  const ObjectNode o(node, {"num_strands", "points_per_strand", "length", "width", "depth", "radius",
                            "jitter", "seed"});
  StraightSwatchOptions s;
  ReadOptional(o, "num_strands", 1, kMaxCount, &s.num_strands);
  ReadOptional(o, "points_per_strand", 2, kMaxCount, &s.points_per_strand);
  ReadOptional(o, "length", kPositive, &s.length);
  ReadOptional(o, "width", kPositive, &s.width);
  ReadOptional(o, "depth", kNonNegative, &s.depth);
  ReadOptional(o, "radius", kPositive, &s.radius);
  ReadOptional(o, "jitter", kUnitClosed, &s.jitter);
  ReadOptionalSeed(o, &s.seed);
  CheckPointCount(o, s.num_strands, s.points_per_strand);
  return s;
}

FurBallOptions ParseFurBallOptions(const Node& node) {
  const ObjectNode o(node, {"num_strands", "points_per_strand", "sphere_radius", "length", "length_jitter",
                            "radius", "curl", "curl_turns", "clumping", "num_clumps", "lean_deg", "seed"});
  FurBallOptions f;
  ReadOptional(o, "num_strands", 1, kMaxCount, &f.num_strands);
  ReadOptional(o, "points_per_strand", 2, kMaxCount, &f.points_per_strand);
  ReadOptional(o, "sphere_radius", kPositive, &f.sphere_radius);
  ReadOptional(o, "length", kPositive, &f.length);
  ReadOptional(o, "length_jitter", kUnitHalfOpen, &f.length_jitter);
  ReadOptional(o, "radius", kPositive, &f.radius);
  ReadOptional(o, "curl", kNonNegative, &f.curl);
  ReadOptional(o, "curl_turns", kNonNegative, &f.curl_turns);
  ReadOptional(o, "clumping", kUnitClosed, &f.clumping);
  ReadOptional(o, "lean_deg", kLeanRange, &f.lean_deg);
  ReadOptional(o, "num_clumps", 1, kMaxCount, &f.num_clumps);
  ReadOptionalSeed(o, &f.seed);
  CheckPointCount(o, f.num_strands, f.points_per_strand);
  return f;
}

Eigen::Matrix4d ParseTransform(const Node& node) {
  const ObjectNode o(node, {"scale", "rotate_deg", "translate"});
  double scale = 1.0;
  Eigen::Vector3d rotate = Eigen::Vector3d::Zero(), translate = Eigen::Vector3d::Zero();
  if (auto n = o.Optional("scale")) scale = ReadNumber(*n, kPositive);
  if (auto n = o.Optional("rotate_deg")) rotate = ReadVec3(*n);
  if (auto n = o.Optional("translate")) translate = ReadVec3(*n);
  return MakeGroomTransform(scale, rotate, translate);
}

// Empty if `m` is an affine matrix Groom::Transform accepts.
std::string AffineProblem(const Eigen::Matrix4d& m) {
  if (!m.allFinite()) return "has non-finite entries";
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) return "last row must be [0, 0, 0, 1]";
  const Eigen::Matrix3d a = m.topLeftCorner<3, 3>();
  const double scale = a.cwiseAbs().maxCoeff();
  // Relative test: radii scale by cbrt |det|, which must not vanish.
  if (!(std::abs(a.determinant()) > 1e-12 * scale * scale * scale)) return "linear part is singular";
  return {};
}

Eigen::Matrix4d ParseMatrix(const Node& node) {
  if (!node.value().is_array() || node.value().size() != 16) node.FailType("an array of 16 numbers");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = ReadNumber(node.Element(i));
  const std::string problem = AffineProblem(m);
  if (!problem.empty()) node.Fail(problem);
  return m;
}

GroomSpec ParseGroom(const Node& node, const std::string& base_dir) {
  const ObjectNode o(node, {"file", "radius", "procedural", "options", "transform", "matrix"});
  GroomSpec spec;
  spec.scene_path = node.source();
  if (o.Has("file") == o.Has("procedural")) node.Fail("needs exactly one of \"file\" and \"procedural\"");
  if (o.Has("file")) {
    if (auto n = o.Optional("options")) n->Fail("only allowed with \"procedural\"");
    spec.kind = GroomSpec::Kind::kFile;
    spec.file = ResolvePath(ReadString(o.Required("file")), base_dir);
    if (auto n = o.Optional("radius")) spec.radius = ReadNumber(*n, kPositive);
  } else {
    if (auto n = o.Optional("radius")) n->Fail("only allowed with \"file\" (use options.radius)");
    const Node kind = o.Required("procedural");
    const std::string name = ReadString(kind);
    const json empty = json::object();
    const std::optional<Node> options = o.Optional("options");
    const Node opts = options ? *options : Node(empty, node.ChildPath("options"), node.source());
    if (name == "swatch") {
      spec.kind = GroomSpec::Kind::kSwatch;
      spec.swatch = ParseSwatchOptions(opts);
    } else if (name == "furball") {
      spec.kind = GroomSpec::Kind::kFurBall;
      spec.furball = ParseFurBallOptions(opts);
    } else {
      kind.Fail("unknown procedural groom " + Quote(name) + " (expected \"swatch\" or \"furball\")");
    }
  }
  if (o.Has("transform") && o.Has("matrix")) {
    o.Required("matrix").Fail("not allowed together with \"transform\"");
  }
  if (auto n = o.Optional("transform")) spec.transform = ParseTransform(*n);
  if (auto n = o.Optional("matrix")) spec.transform = ParseMatrix(*n);
  return spec;
}

// ---------------------------------------------------------------------------
// views

// A rigid 4x4 row-major matrix: rotation with det +1 (to 1e-6), last row 0 0 0 1.
Eigen::Matrix4d ReadRigid(const Node& node) {
  if (!node.value().is_array() || node.value().size() != 16) node.FailType("an array of 16 numbers");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = ReadNumber(node.Element(i));
  if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) node.Fail("last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 || r.determinant() < 0.0) {
    node.Fail("the top-left 3x3 must be a rotation (orthonormal, det +1)");
  }
  return m;
}

Camera ParseCalibratedCamera(const Node& node) {
  const ObjectNode o(node, {"intrinsics", "world_to_camera", "camera_to_world", "width", "height"});
  Camera c;
  const Node k = o.Required("intrinsics");
  if (!k.value().is_array() || k.value().size() != 4) k.FailType("an array [fx, fy, cx, cy]");
  Camera::Calibration cal;
  cal.fx = ReadNumber(k.Element(0), kPositive);
  cal.fy = ReadNumber(k.Element(1), kPositive);
  cal.cx = ReadNumber(k.Element(2));
  cal.cy = ReadNumber(k.Element(3));
  const auto w2c = o.Optional("world_to_camera");
  const auto c2w = o.Optional("camera_to_world");
  if (w2c.has_value() == c2w.has_value()) node.Fail("give exactly one of \"world_to_camera\" and \"camera_to_world\"");
  const Eigen::Matrix4d m = ReadRigid(w2c ? *w2c : *c2w);
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = m.topRightCorner<3, 1>();
  // world_to_camera: X_c = R X_w + t, so the centre is -R^T t and the camera's axes are R's rows.
  cal.camera_to_world = w2c ? Eigen::Matrix3d(r.transpose()) : r;
  c.position = w2c ? Eigen::Vector3d(-r.transpose() * t) : t;
  c.calibration = cal;
  c.width = ReadInt(o.Required("width"), 1, kMaxImageSide);
  c.height = ReadInt(o.Required("height"), 1, kMaxImageSide);
  return c;
}

Camera ParseCamera(const Node& node) {
  if (node.value().is_object() && node.value().contains("intrinsics")) return ParseCalibratedCamera(node);
  const ObjectNode o(node, {"position", "look_at", "up", "fov_deg", "width", "height"});
  Camera c;
  c.position = ReadVec3(o.Required("position"));
  const Node look_at = o.Required("look_at");
  c.look_at = ReadVec3(look_at);
  const Eigen::Vector3d forward = c.look_at - c.position;
  if (!(forward.norm() > 0.0) || !std::isfinite(forward.norm())) look_at.Fail("must differ from position");
  if (auto n = o.Optional("up")) {
    c.up = ReadDirection(*n);
    // Nearly parallel up vectors give an ill-defined roll.
    if (forward.normalized().cross(c.up).norm() < 1e-6) n->Fail("must not be parallel to look_at - position");
  } else if (forward.normalized().cross(c.up).norm() < 1e-6) {
    Node(node.value(), node.ChildPath("up"), node.source())
        .Fail("the default [0, 1, 0] is parallel to look_at - position; give \"up\"");
  }
  c.fov_deg = ReadNumber(o.Required("fov_deg"), kFov);
  c.width = ReadInt(o.Required("width"), 1, kMaxImageSide);
  c.height = ReadInt(o.Required("height"), 1, kMaxImageSide);
  return c;
}

Light ParseLight(const Node& node) {
  if (!node.value().is_object()) node.FailType("an object");
  // The type decides which keys are allowed, so it is read first.
  if (!node.value().contains("type")) {
    Node(node.value(), node.ChildPath("type"), node.source()).Fail("required key is missing");
  }
  const Node type_node(node.value().at("type"), node.ChildPath("type"), node.source());
  const std::string type = ReadString(type_node);
  if (type == "directional") {
    const ObjectNode o(node, {"type", "direction", "irradiance"});
    return Light::Directional(ReadDirection(o.Required("direction")),
                              ReadNumber(o.Required("irradiance"), kNonNegative));
  }
  if (type == "point") {
    const ObjectNode o(node, {"type", "position", "intensity"});
    return Light::Point(ReadVec3(o.Required("position")), ReadNumber(o.Required("intensity"), kNonNegative));
  }
  if (type == "sphere") {
    const ObjectNode o(node, {"type", "center", "radius", "radiance"});
    return Light::Sphere(ReadVec3(o.Required("center")), ReadNumber(o.Required("radius"), kPositive),
                         ReadNumber(o.Required("radiance"), kNonNegative));
  }
  if (type == "environment") {
    const ObjectNode o(node, {"type", "radiance"});
    return Light::Environment(ReadNumber(o.Required("radiance"), kNonNegative));
  }
  type_node.Fail("unknown light type " + Quote(type) +
                 " (expected \"directional\", \"point\", \"sphere\" or \"environment\")");
}

bool IsNameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '.';
}

View ParseView(const Node& node, int index, const std::string& base_dir) {
  const ObjectNode o(node, {"name", "camera", "lights", "target", "color_space", "mask", "exposure", "exposure_group"});
  View view;
  view.name = "view" + std::to_string(index);
  if (auto n = o.Optional("name")) {
    view.name = ReadString(*n);
    if (!std::all_of(view.name.begin(), view.name.end(), IsNameChar)) {
      n->Fail("may only contain letters, digits, '_', '-' and '.', got " + Quote(view.name));
    }
  }
  view.camera = ParseCamera(o.Required("camera"));
  const Node lights = o.Required("lights");
  if (!lights.value().is_array()) lights.FailType("an array");
  if (lights.value().empty()) lights.Fail("must hold at least one light");
  for (size_t i = 0; i < lights.value().size(); ++i) view.lights.push_back(ParseLight(lights.Element(i)));
  if (auto n = o.Optional("target")) view.target_path = ResolvePath(ReadString(*n), base_dir);
  if (auto n = o.Optional("color_space")) {
    const std::string space = ReadString(*n);
    if (space == "srgb") view.color_space = TargetColorSpace::kSrgb;
    else if (space == "linear") view.color_space = TargetColorSpace::kLinear;
    else n->Fail("must be \"srgb\" or \"linear\", got " + Quote(space));
  }
  if (auto n = o.Optional("mask")) view.mask_path = ResolvePath(ReadString(*n), base_dir);
  if (auto n = o.Optional("exposure")) {
    if (n->value().is_string()) {
      if (ReadString(*n) != "fit") n->Fail("must be a number > 0 or \"fit\", got " + Quote(ReadString(*n)));
      view.fit_exposure = true;
    } else {
      view.exposure = ReadNumber(*n, kPositive);
    }
  }
  if (auto n = o.Optional("exposure_group")) {
    if (!view.fit_exposure) n->Fail("only with \"exposure\": \"fit\"");
    view.exposure_group = ReadString(*n);
    if (view.exposure_group.empty()) n->Fail("must not be empty");
  }
  if (view.fit_exposure && view.exposure_group.empty()) view.exposure_group = view.name;
  return view;
}

std::vector<View> ParseViews(const Node& node, const std::string& base_dir) {
  if (!node.value().is_array()) node.FailType("an array");
  if (node.value().empty()) node.Fail("must hold at least one view");
  std::vector<View> views;
  for (size_t i = 0; i < node.value().size(); ++i) {
    const Node element = node.Element(i);
    views.push_back(ParseView(element, static_cast<int>(i), base_dir));
    for (size_t j = 0; j < i; ++j) {
      if (views[j].name == views[i].name) {
        Node(element.value(), element.ChildPath("name"), node.source())
            .Fail("duplicate view name " + Quote(views[i].name) + " (also views[" + std::to_string(j) + "])");
      }
    }
  }
  return views;
}

EffectSwitch ReadSwitch(const Node& node) {
  if (!node.value().is_string()) node.FailType("\"on\", \"off\" or \"auto\"");
  const std::string s = node.value().get<std::string>();
  for (EffectSwitch e : {EffectSwitch::kAuto, EffectSwitch::kOn, EffectSwitch::kOff}) {
    if (s == EffectSwitchName(e)) return e;
  }
  node.Fail("must be \"on\", \"off\" or \"auto\", got " + node.value().dump());
}

static_assert(kNumSceneLobes == kNumLobes);

Effects ParseEffects(const Node& node) {
  const ObjectNode o(node, {"max_depth", "lobes", "medulla", "shadow_rays", "lights"});
  Effects effects;
  if (auto n = o.Optional("max_depth")) {
    if (n->value().is_string()) {
      if (n->value().get<std::string>() != "auto") n->Fail("must be an integer or \"auto\", got " + n->value().dump());
    } else {
      effects.max_depth = ReadInt(*n, 1, kMaxDepth);
    }
  }
  if (auto n = o.Optional("medulla")) effects.medulla = ReadSwitch(*n);
  if (auto n = o.Optional("shadow_rays")) effects.shadow_rays = ReadSwitch(*n);
  if (auto n = o.Optional("lobes")) {
    const ObjectNode lobes(*n, {"R", "TT", "TRT", "TTs", "TRTs"});
    for (int k = 0; k < kNumSceneLobes; ++k) {
      if (auto l = lobes.Optional(std::string(kLobeNames[k]))) {
        effects.lobes[k] = ReadSwitch(*l);
        if (k >= 3 && effects.lobes[k] == EffectSwitch::kOn && effects.medulla == EffectSwitch::kOff) {
          l->Fail("\"on\" needs the medulla (effects.medulla is \"off\")");
        }
      }
    }
  }
  if (auto n = o.Optional("lights")) {
    const ObjectNode lights(*n, {"directional", "point", "sphere", "environment"});
    for (int k = 0; k < kNumLightTypes; ++k) {
      if (auto l = lights.Optional(LightTypeName(LightType(k)))) effects.lights[k] = ReadSwitch(*l);
    }
  }
  return effects;
}

// ---------------------------------------------------------------------------
// Duplicate keys: nlohmann::json keeps the last one silently, so the parser
// callback tracks the JSON path and rejects them.

class DuplicateKeyChecker {
 public:
  explicit DuplicateKeyChecker(const std::string& source) : source_(source) {}

  bool operator()(int /*depth*/, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        BeginElement();
        frames_.emplace_back(/*array=*/false);
        break;
      case json::parse_event_t::array_start:
        BeginElement();
        frames_.emplace_back(/*array=*/true);
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) throw SceneError(source_ + ": " + Path() + ": duplicate key");
        break;
      }
      case json::parse_event_t::value:
        BeginElement();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    explicit Frame(bool is_array) : array(is_array) {}
    bool array;
    long index = -1;
    std::string key;
    std::set<std::string> keys;
  };

  void BeginElement() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }
  std::string Path() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.array) {
        path += "[" + std::to_string(f.index) + "]";
      } else {
        path += (path.empty() ? "" : ".") + f.key;
      }
    }
    return path;
  }

  const std::string& source_;
  std::vector<Frame> frames_;
};

}  // namespace

// ---------------------------------------------------------------------------

Eigen::Vector3d Camera::Forward() const { return (look_at - position).normalized(); }
Eigen::Vector3d Camera::Right() const { return Forward().cross(up).normalized(); }
Eigen::Vector3d Camera::TrueUp() const { return Right().cross(Forward()); }
double Camera::TanHalfFovY() const { return std::tan(0.5 * fov_deg * kPi / 180.0); }
double Camera::TanHalfFovX() const { return TanHalfFovY() * width / height; }

Camera::Calibration Camera::AsCalibration() const {
  Calibration c;
  c.fy = 0.5 * height / TanHalfFovY();
  c.fx = 0.5 * width / TanHalfFovX();
  c.cx = 0.5 * width - 0.5;
  c.cy = 0.5 * height - 0.5;
  c.camera_to_world.col(0) = Right();
  c.camera_to_world.col(1) = -TrueUp();
  c.camera_to_world.col(2) = Forward();
  return c;
}

Ray Camera::GenerateRay(double px, double py) const {
  DCHECK_GT(width, 0);
  DCHECK_GT(height, 0);
  if (calibration) {
    // OpenCV's pixel coordinates are ours less half a pixel.
    const Calibration& c = *calibration;
    const Eigen::Vector3d d((px - 0.5 - c.cx) / c.fx, (py - 0.5 - c.cy) / c.fy, 1.0);
    return Ray{position, (c.camera_to_world * d).normalized()};
  }
  const Eigen::Vector3d forward = Forward();
  const Eigen::Vector3d right = forward.cross(up).normalized();
  const Eigen::Vector3d true_up = right.cross(forward);
  // Image point -> [-1, 1]^2 with y up, then onto the plane at distance 1.
  const double sx = (2.0 * px / width - 1.0) * TanHalfFovX();
  const double sy = (1.0 - 2.0 * py / height) * TanHalfFovY();
  return Ray{position, (forward + sx * right + sy * true_up).normalized()};
}

const char* LightTypeName(LightType type) {
  switch (type) {
    case LightType::kDirectional: return "directional";
    case LightType::kPoint: return "point";
    case LightType::kSphere: return "sphere";
    case LightType::kEnvironment: return "environment";
  }
  return "unknown";
}

const char* EffectSwitchName(EffectSwitch s) {
  switch (s) {
    case EffectSwitch::kAuto: return "auto";
    case EffectSwitch::kOn: return "on";
    case EffectSwitch::kOff: return "off";
  }
  return "unknown";
}

Light Light::Directional(const Eigen::Vector3d& direction, double irradiance) {
  CHECK_GT(direction.norm(), 0.0);
  CHECK_GE(irradiance, 0.0);
  Light l;
  l.type = LightType::kDirectional;
  l.direction = direction.normalized();
  l.irradiance = irradiance;
  return l;
}

Light Light::Point(const Eigen::Vector3d& position, double intensity) {
  CHECK_GE(intensity, 0.0);
  Light l;
  l.type = LightType::kPoint;
  l.position = position;
  l.intensity = intensity;
  return l;
}

Light Light::Sphere(const Eigen::Vector3d& center, double radius, double radiance) {
  CHECK_GT(radius, 0.0);
  CHECK_GE(radiance, 0.0);
  Light l;
  l.type = LightType::kSphere;
  l.position = center;
  l.radius = radius;
  l.radiance = radiance;
  return l;
}

Light Light::Environment(double radiance) {
  CHECK_GE(radiance, 0.0);
  Light l;
  l.type = LightType::kEnvironment;
  l.radiance = radiance;
  return l;
}

Eigen::Matrix4d MakeGroomTransform(double scale, const Eigen::Vector3d& rotate_deg,
                                   const Eigen::Vector3d& translate) {
  const Eigen::Vector3d r = rotate_deg * (kPi / 180.0);
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation * scale;
  m.topRightCorner<3, 1>() = translate;
  return m;
}

SceneDescription ParseScene(const nlohmann::json& doc, const std::string& source_name,
                            const std::string& base_dir) {
  const Node root(doc, "", source_name);
  if (!doc.is_object()) root.FailType("a JSON object");
  const ObjectNode o(root, {"groom", "views", "background", "effects"});
  SceneDescription scene;
  scene.path = source_name;
  scene.groom = ParseGroom(o.Required("groom"), base_dir);
  scene.views = ParseViews(o.Required("views"), base_dir);
  if (auto n = o.Optional("background")) scene.background = ReadNumber(*n, kNonNegative);
  if (auto n = o.Optional("effects")) scene.effects = ParseEffects(*n);
  return scene;
}

SceneDescription LoadScene(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw SceneError(path + ": is a folder, not a scene file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open scene file: " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SceneError(path + ": read error");
  return ParseSceneText(text.str(), path, fs::path(path).parent_path().string());
}

SceneDescription ParseSceneText(const std::string& text, const std::string& source_name,
                                const std::string& base_dir) {
  json doc;
  try {
    doc = json::parse(text, DuplicateKeyChecker(source_name));
  } catch (const json::exception& e) {
    throw SceneError(source_name + ": invalid JSON: " + e.what());
  }
  return ParseScene(doc, source_name, base_dir);
}

Groom BuildGroom(const GroomSpec& spec) {
  Groom groom;
  switch (spec.kind) {
    case GroomSpec::Kind::kFile:
      groom = LoadGroom(spec.file);
      if (spec.radius > 0.0) {
        groom.radii.clear();
        groom.default_radius = static_cast<float>(spec.radius);
      }
      break;
    case GroomSpec::Kind::kSwatch:
      groom = MakeStraightSwatch(spec.swatch);
      break;
    case GroomSpec::Kind::kFurBall:
      groom = MakeFurBall(spec.furball);
      break;
  }
  const std::string matrix_problem = AffineProblem(spec.transform);
  if (!matrix_problem.empty()) throw SceneError(spec.scene_path + ": groom transform: " + matrix_problem);
  if (spec.transform != Eigen::Matrix4d::Identity()) groom.Transform(spec.transform.cast<float>());
  const std::string problem = groom.Validate();
  if (!problem.empty()) throw SceneError(spec.scene_path + ": groom: " + problem);
  return groom;
}

}  // namespace hairceres
