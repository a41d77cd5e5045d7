// A groom: a set of hair/fur strands stored as polylines, plus loaders for
// Cem Yuksel's .hair and AMD TressFX .tfx files, a .hair writer, and
// deterministic procedural grooms for tests and synthetic experiments.
//
// Storage is flat (structure of arrays) so that it maps directly onto Embree
// vertex buffers and can be compared byte for byte:
//   positions       3 floats (x, y, z) per point, strand-major, root first;
//   strand_offsets  num_strands + 1 point indices; strand s owns points
//                   [strand_offsets[s], strand_offsets[s + 1]);
//   radii           empty (every point uses default_radius) or one radius
//                   per point.
// Invariants (checked by Validate()): at least one strand, every strand has at
// least two points, all coordinates and radii finite, per-point radii >= 0 and
// default_radius > 0.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace hairceres {

// Thrown by loaders, the writer and Validate() on bad input. The message is a
// single line "<file>: <problem>".
class GroomError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Groom {
  std::vector<float> positions;          // 3 per point
  std::vector<uint32_t> strand_offsets;  // num_strands + 1, starts with 0
  std::vector<float> radii;              // empty, or 1 per point
  float default_radius = 3e-5f;          // used when radii is empty

  int num_strands() const {
    return strand_offsets.empty() ? 0 : static_cast<int>(strand_offsets.size()) - 1;
  }
  int num_points() const { return static_cast<int>(positions.size() / 3); }
  int num_segments() const { return num_points() - num_strands(); }
  int strand_begin(int s) const { return static_cast<int>(strand_offsets[s]); }
  int strand_end(int s) const { return static_cast<int>(strand_offsets[s + 1]); }
  int strand_size(int s) const { return strand_end(s) - strand_begin(s); }

  Eigen::Map<const Eigen::Vector3f> point(int i) const {
    return Eigen::Map<const Eigen::Vector3f>(&positions[3 * static_cast<size_t>(i)]);
  }
  Eigen::Map<Eigen::Vector3f> point(int i) {
    return Eigen::Map<Eigen::Vector3f>(&positions[3 * static_cast<size_t>(i)]);
  }
  float radius(int i) const { return radii.empty() ? default_radius : radii[i]; }

  // Appends one strand. Points must number at least two.
  void AddStrand(const std::vector<Eigen::Vector3f>& points, const std::vector<float>& point_radii = {});

  // Returns an empty string if the invariants above hold, else a description
  // of the first violation.
  std::string Validate() const;

  // Applies p <- M * p (homogeneous, M affine). Radii are scaled by
  // cbrt(|det A|) of the 3x3 linear part A: exact for similarity transforms,
  // the volume-preserving average otherwise.
  void Transform(const Eigen::Matrix4f& m);
  // p <- scale * p + translation; radii <- |scale| * radii.
  void ScaleTranslate(float scale, const Eigen::Vector3f& translation);

  // Bounds of the points, optionally grown by the largest radius so that they
  // enclose the fiber surfaces. Empty box for an empty groom.
  Eigen::AlignedBox3f Bounds(bool include_radius = true) const;
  float MaxRadius() const;
  // Length of strand s along its polyline.
  float StrandLength(int s) const;

  bool operator==(const Groom& o) const {
    return positions == o.positions && strand_offsets == o.strand_offsets && radii == o.radii &&
           default_radius == o.default_radius;
  }
  bool operator!=(const Groom& o) const { return !(*this == o); }
};

// ---------------------------------------------------------------------------
// File I/O (groom_io.cpp). All loaders throw GroomError on malformed input.

// Cem Yuksel's .hair format. Thickness in the file is a diameter; the groom
// stores radius = thickness / 2. Transparency and colour arrays are skipped.
Groom LoadHair(const std::string& path);
// Writes segments, points and (if the groom has per-point radii) thickness.
void SaveHair(const Groom& groom, const std::string& path);

// AMD TressFX .tfx (layout in groom_io.cpp). The files carry no
// usable radius, so every point gets `radius` (default: 3e-5, i.e. 60 um
// hair in a metre-scale file).
inline constexpr float kDefaultTfxRadius = 3e-5f;
Groom LoadTfx(const std::string& path, float radius = kDefaultTfxRadius);

// The same parsers on a file's bytes already in memory (the fuzz targets use
// them); `source` names the bytes in error messages.
Groom ParseHair(const std::vector<unsigned char>& bytes, const std::string& source);
Groom ParseTfx(const std::vector<unsigned char>& bytes, const std::string& source,
               float radius = kDefaultTfxRadius);

// Dispatches on the (case-insensitive) extension: .hair or .tfx.
Groom LoadGroom(const std::string& path);

// ---------------------------------------------------------------------------
// Procedural grooms (groom_procedural.cpp). Deterministic for a given seed on
// every platform that shares this build's libm: the random numbers come from a
// fixed SplitMix64 generator, not from std:: distributions.
//
// The defaults are sized for a ~128x128 render that frames the groom's
// bounding box: unit-scale scenes, fibers about one pixel wide, dense enough
// to be mostly opaque (so TT and TRT matter) yet straight/smooth enough over
// large areas that the R, TT and TRT lobes show as distinct highlights.

// Parallel straight strands along +y in a flat swatch: x in [-width/2,
// width/2], y in [0, length], z in [-depth/2, depth/2]. Strand roots are
// evenly spaced in x with random jitter; z is random in the slab.
struct StraightSwatchOptions {
  int num_strands = 256;
  int points_per_strand = 8;
  float length = 1.0f;
  float width = 1.0f;
  float depth = 0.05f;
  float radius = 0.004f;
  // Root x jitter as a fraction of the strand spacing (0 = regular comb).
  float jitter = 0.5f;
  uint64_t seed = 1;
};
Groom MakeStraightSwatch(const StraightSwatchOptions& options = {});

// Strands rooted uniformly on a sphere centred at the origin, growing along
// the normal, with helical curl and clumping toward a few guide strands.
struct FurBallOptions {
  int num_strands = 6000;
  int points_per_strand = 16;
  float sphere_radius = 0.35f;
  float length = 0.12f;          // mean strand length
  float length_jitter = 0.2f;    // relative, uniform in [1 - j, 1 + j]
  float radius = 0.002f;
  float curl = 0.08f;            // helix radius as a fraction of strand length
  float curl_turns = 1.5f;       // helix turns over the strand length
  float clumping = 0.5f;         // 0: none, 1: tips collapse onto the guide
  int num_clumps = 300;
  // Strands lean from the surface normal toward the south pole (-y) by this
  // many degrees, as combed fur lies; 0 grows them straight out.
  float lean_deg = 0.0f;
  uint64_t seed = 1;
};
Groom MakeFurBall(const FurBallOptions& options = {});

}  // namespace hairceres
