// Groom file formats. Both formats are little-endian binary; we read the whole
// file into memory (grooms are a few MB) and parse it with bounds-checked
// reads, so that no count in a corrupt file can make us read or allocate past
// what the file actually holds.
//
// Cem Yuksel's .hair format (http://www.cemyuksel.com/research/hairmodels/):
//
//   offset  size  field
//        0     4  magic "HAIR"
//        4     4  uint32  number of strands
//        8     4  uint32  total number of points (over all strands)
//       12     4  uint32  flags: bit 0 segments array present
//                                bit 1 points array present
//                                bit 2 thickness array present
//                                bit 3 transparency array present
//                                bit 4 colour array present (bits 5-31: 0)
//       16     4  uint32  default number of segments per strand
//       20     4  float   default thickness
//       24     4  float   default transparency
//       28    12  float[3] default colour
//       40    88  char[88] free-form file information
//      128        arrays, each present only if its flag is set, in order:
//                 uint16   segments[num_strands]   (points = segments + 1)
//                 float[3] points[num_points]
//                 float    thickness[num_points]
//                 float    transparency[num_points]
//                 float[3] colour[num_points]
//
// Thickness is a diameter. Without a segments array every strand has the
// default segment count; without a thickness array every point has the
// default thickness. A file without a points array has no geometry and is
// rejected. Strands with zero segments (a single point) cannot be drawn as
// fibers and are dropped with a warning.
//
// The TressFX .tfx layout (as the shared grooms' README documents it):
// a 160-byte header {float version; uint32 numHairStrands,
// numVerticesPerStrand, offsetVertexPosition, offsetStrandUV, offsetVertexUV,
// offsetStrandThickness, offsetVertexColor; uint32 reserved[32]} and
// float4 positions (w = inverse mass, ignored) at offsetVertexPosition.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <glog/logging.h>

#include "render/atomic_file.h"
#include "render/groom.h"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "groom_io.cpp assumes a little-endian host"
#endif

namespace hairceres {
namespace {

constexpr size_t kHairHeaderSize = 128;
constexpr uint32_t kHairFlagSegments = 1u << 0;
constexpr uint32_t kHairFlagPoints = 1u << 1;
constexpr uint32_t kHairFlagThickness = 1u << 2;
constexpr uint32_t kHairFlagTransparency = 1u << 3;
constexpr uint32_t kHairFlagColor = 1u << 4;

constexpr size_t kTfxHeaderSize = 160;
constexpr uint32_t kTfxMaxVerticesPerStrand = 1u << 16;

// Groom indexes points with int; keep every count well inside that.
constexpr uint64_t kMaxPoints = static_cast<uint64_t>(std::numeric_limits<int32_t>::max()) / 4;

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw GroomError(path + ": " + problem);
}

// a * b, or Fail() on overflow of uint64 (cannot happen for 32-bit counts and
// small element sizes, but the guard is cheap and keeps the reasoning local).
uint64_t CheckedMul(uint64_t a, uint64_t b, const std::string& path) {
  if (a != 0 && b > std::numeric_limits<uint64_t>::max() / a) Fail(path, "size overflow in header counts");
  return a * b;
}
uint64_t CheckedAdd(uint64_t a, uint64_t b, const std::string& path) {
  if (b > std::numeric_limits<uint64_t>::max() - a) Fail(path, "size overflow in header counts");
  return a + b;
}

std::vector<unsigned char> ReadFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) Fail(path, "is a folder, not a groom file");
  if (!std::filesystem::is_regular_file(path, ec)) Fail(path, "no such file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) Fail(path, "cannot open for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) Fail(path, "cannot determine file size");
  std::vector<unsigned char> bytes(static_cast<size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) Fail(path, "read error");
  return bytes;
}

// Bounds-checked little-endian reads from a byte buffer.
class ByteReader {
 public:
  ByteReader(const std::vector<unsigned char>& bytes, const std::string& path) : bytes_(bytes), path_(path) {}

  template <typename T>
  T Read(uint64_t offset, const char* what) const {
    Require(offset, sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data() + offset, sizeof(T));
    return value;
  }
  // Fails unless [offset, offset + size) lies inside the file.
  void Require(uint64_t offset, uint64_t size, const char* what) const {
    if (offset > bytes_.size() || size > bytes_.size() - offset) {
      std::ostringstream msg;
      msg << "truncated file: " << what << " needs bytes [" << offset << ", " << offset + size
          << ") but the file has " << bytes_.size();
      Fail(path_, msg.str());
    }
  }
  const unsigned char* data(uint64_t offset) const { return bytes_.data() + offset; }
  uint64_t size() const { return bytes_.size(); }

 private:
  const std::vector<unsigned char>& bytes_;
  const std::string& path_;
};

void CheckFinite(const std::vector<float>& values, int stride, const char* what, const std::string& path) {
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream msg;
      msg << "non-finite " << what << " at point " << i / stride;
      Fail(path, msg.str());
    }
  }
}

void ValidateOrFail(const Groom& groom, const std::string& path) {
  const std::string problem = groom.Validate();
  if (!problem.empty()) Fail(path, problem);
}

void CheckTfxRadius(float radius, const std::string& path) {
  if (!std::isfinite(radius) || radius <= 0.0f) Fail(path, "invalid fiber radius " + std::to_string(radius));
}

std::string LowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

}  // namespace

Groom LoadHair(const std::string& path) { return ParseHair(ReadFile(path), path); }

Groom ParseHair(const std::vector<unsigned char>& bytes, const std::string& path) {
  const ByteReader in(bytes, path);
  if (bytes.size() < 4 || std::memcmp(bytes.data(), "HAIR", 4) != 0) Fail(path, "bad magic (expected \"HAIR\")");
  in.Require(0, kHairHeaderSize, "header");

  const uint32_t num_strands = in.Read<uint32_t>(4, "header");
  const uint32_t num_points = in.Read<uint32_t>(8, "header");
  const uint32_t flags = in.Read<uint32_t>(12, "header");
  const uint32_t default_segments = in.Read<uint32_t>(16, "header");
  const float default_thickness = in.Read<float>(20, "header");

  if (num_strands == 0) Fail(path, "zero strands");
  // Every strand has at least one point; without a segments array nothing
  // else bounds the strand count by the file's size (found by fuzz_hair).
  if (num_strands > num_points) {
    Fail(path, "corrupt header: " + std::to_string(num_strands) + " strands but only " +
                   std::to_string(num_points) + " points");
  }
  if (num_points > kMaxPoints) Fail(path, "corrupt header: point count " + std::to_string(num_points) + " too large");
  if (flags >> 5) Fail(path, "corrupt header: unknown flag bits set");
  if (!(flags & kHairFlagPoints)) Fail(path, "no points array (flag bit 1 clear)");

  // Array offsets, in file order; every size is checked against the file.
  uint64_t offset = kHairHeaderSize;
  const uint64_t segments_offset = offset;
  if (flags & kHairFlagSegments) offset = CheckedAdd(offset, CheckedMul(num_strands, 2, path), path);
  const uint64_t points_offset = offset;
  offset = CheckedAdd(offset, CheckedMul(num_points, 12, path), path);
  const uint64_t thickness_offset = offset;
  if (flags & kHairFlagThickness) offset = CheckedAdd(offset, CheckedMul(num_points, 4, path), path);
  if (flags & kHairFlagTransparency) offset = CheckedAdd(offset, CheckedMul(num_points, 4, path), path);
  if (flags & kHairFlagColor) offset = CheckedAdd(offset, CheckedMul(num_points, 12, path), path);
  if (offset > bytes.size()) {
    std::ostringstream msg;
    msg << "truncated file or counts exceed file size: " << num_strands << " strands and " << num_points
        << " points need " << offset << " bytes, file has " << bytes.size();
    Fail(path, msg.str());
  }

  // Points per strand.
  std::vector<uint32_t> strand_points(num_strands);
  uint64_t total_points = 0;
  for (uint32_t s = 0; s < num_strands; ++s) {
    const uint32_t segments =
        (flags & kHairFlagSegments) ? in.Read<uint16_t>(segments_offset + 2ull * s, "segments") : default_segments;
    strand_points[s] = segments + 1;  // default_segments may be huge; the total check below catches it
    total_points += static_cast<uint64_t>(segments) + 1;
  }
  if (total_points != num_points) {
    std::ostringstream msg;
    msg << "corrupt header: strands hold " << total_points << " points but the header says " << num_points;
    Fail(path, msg.str());
  }

  std::vector<float> positions(3 * static_cast<size_t>(num_points));
  std::memcpy(positions.data(), in.data(points_offset), positions.size() * sizeof(float));
  CheckFinite(positions, 3, "coordinate", path);

  std::vector<float> thickness;
  if (flags & kHairFlagThickness) {
    thickness.resize(num_points);
    std::memcpy(thickness.data(), in.data(thickness_offset), thickness.size() * sizeof(float));
    CheckFinite(thickness, 1, "thickness", path);
  } else if (!std::isfinite(default_thickness) || default_thickness <= 0.0f) {
    Fail(path, "invalid default thickness and no thickness array");
  }

  Groom groom;
  groom.default_radius = (std::isfinite(default_thickness) && default_thickness > 0.0f)
                             ? 0.5f * default_thickness
                             : 0.5f * *std::max_element(thickness.begin(), thickness.end());
  if (!(groom.default_radius > 0.0f)) groom.default_radius = 1.0f;  // all-zero thickness array; unused
  groom.positions.reserve(positions.size());
  groom.strand_offsets.reserve(num_strands + 1);
  groom.strand_offsets.push_back(0);
  if (!thickness.empty()) groom.radii.reserve(num_points);
  int dropped = 0;
  size_t first = 0;
  for (uint32_t s = 0; s < num_strands; ++s) {
    const size_t n = strand_points[s];
    if (n >= 2) {
      groom.positions.insert(groom.positions.end(), positions.begin() + 3 * first,
                             positions.begin() + 3 * (first + n));
      for (size_t i = first; i < first + n && !thickness.empty(); ++i) groom.radii.push_back(0.5f * thickness[i]);
      groom.strand_offsets.push_back(static_cast<uint32_t>(groom.positions.size() / 3));
    } else {
      ++dropped;
    }
    first += n;
  }
  if (groom.num_strands() == 0) Fail(path, "zero strands with two or more points");
  if (dropped > 0) LOG(WARNING) << path << ": dropped " << dropped << " single-point strands";
  ValidateOrFail(groom, path);
  return groom;
}

void SaveHair(const Groom& groom, const std::string& path) {
  ValidateOrFail(groom, path);
  for (int s = 0; s < groom.num_strands(); ++s) {
    if (groom.strand_size(s) - 1 > std::numeric_limits<uint16_t>::max()) {
      Fail(path, "strand " + std::to_string(s) + " has more segments than .hair can store (65535)");
    }
  }
  const bool has_thickness = !groom.radii.empty();
  const uint32_t num_strands = static_cast<uint32_t>(groom.num_strands());
  const uint32_t num_points = static_cast<uint32_t>(groom.num_points());
  const uint32_t flags = kHairFlagSegments | kHairFlagPoints | (has_thickness ? kHairFlagThickness : 0u);
  const uint32_t default_segments = static_cast<uint32_t>(groom.strand_size(0) - 1);
  const float default_thickness = 2.0f * groom.default_radius;
  const float default_transparency = 0.0f;
  const float default_color[3] = {1.0f, 1.0f, 1.0f};
  char info[88] = {};
  std::strncpy(info, "written by hairceres", sizeof(info) - 1);

  const std::string folder_problem = OutputFolderProblem(path);
  if (!folder_problem.empty()) Fail(path, folder_problem);
  AtomicFile file(path);
  std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
  if (!out) Fail(path, "cannot open for writing");
  auto put = [&out](const void* data, size_t size) { out.write(static_cast<const char*>(data), size); };
  put("HAIR", 4);
  put(&num_strands, 4);
  put(&num_points, 4);
  put(&flags, 4);
  put(&default_segments, 4);
  put(&default_thickness, 4);
  put(&default_transparency, 4);
  put(default_color, 12);
  put(info, sizeof(info));
  std::vector<uint16_t> segments(num_strands);
  for (uint32_t s = 0; s < num_strands; ++s) segments[s] = static_cast<uint16_t>(groom.strand_size(s) - 1);
  put(segments.data(), segments.size() * sizeof(uint16_t));
  put(groom.positions.data(), groom.positions.size() * sizeof(float));
  if (has_thickness) {
    std::vector<float> thickness(groom.radii.size());
    for (size_t i = 0; i < thickness.size(); ++i) thickness[i] = 2.0f * groom.radii[i];
    put(thickness.data(), thickness.size() * sizeof(float));
  }
  out.close();
  if (!out) Fail(path, "write error");
  if (const std::error_code ec = file.Commit()) Fail(path, "cannot write: " + ec.message());
}

Groom LoadTfx(const std::string& path, float radius) {
  CheckTfxRadius(radius, path);  // before reading a file that cannot be used
  return ParseTfx(ReadFile(path), path, radius);
}

Groom ParseTfx(const std::vector<unsigned char>& bytes, const std::string& path, float radius) {
  CheckTfxRadius(radius, path);
  const ByteReader in(bytes, path);
  if (bytes.size() < kTfxHeaderSize) {
    Fail(path, "truncated file: " + std::to_string(bytes.size()) + " bytes is shorter than the 160-byte header");
  }
  const float version = in.Read<float>(0, "header");
  const uint32_t num_strands = in.Read<uint32_t>(4, "header");
  const uint32_t verts_per_strand = in.Read<uint32_t>(8, "header");
  const uint32_t position_offset = in.Read<uint32_t>(12, "header");

  // TressFX files carry no magic; the version float is the closest thing.
  if (!std::isfinite(version) || version < 1.0f || version > 100.0f) {
    Fail(path, "corrupt header: implausible version " + std::to_string(version));
  }
  if (num_strands == 0) Fail(path, "zero strands");
  if (verts_per_strand < 2 || verts_per_strand > kTfxMaxVerticesPerStrand) {
    Fail(path, "corrupt header: " + std::to_string(verts_per_strand) + " vertices per strand");
  }
  if (position_offset < kTfxHeaderSize) {
    Fail(path, "corrupt header: vertex positions at offset " + std::to_string(position_offset) +
                   " overlap the header");
  }
  for (int field = 0; field < 4; ++field) {  // strand UV, vertex UV, thickness, colour
    const uint32_t o = in.Read<uint32_t>(16 + 4 * field, "header");
    if (o != 0 && (o < kTfxHeaderSize || o > bytes.size())) {
      Fail(path, "corrupt header: array offset " + std::to_string(o) + " outside the file");
    }
  }
  const uint64_t num_points = CheckedMul(num_strands, verts_per_strand, path);
  if (num_points > kMaxPoints) Fail(path, "corrupt header: " + std::to_string(num_points) + " points is too many");
  const uint64_t position_bytes = CheckedMul(num_points, 16, path);
  if (CheckedAdd(position_offset, position_bytes, path) > bytes.size()) {
    std::ostringstream msg;
    msg << "truncated file or counts exceed file size: " << num_strands << " x " << verts_per_strand
        << " vertices need " << position_offset + position_bytes << " bytes, file has " << bytes.size();
    Fail(path, msg.str());
  }

  Groom groom;
  groom.default_radius = radius;
  groom.positions.resize(3 * num_points);
  const unsigned char* src = in.data(position_offset);
  for (uint64_t i = 0; i < num_points; ++i) std::memcpy(&groom.positions[3 * i], src + 16 * i, 12);
  CheckFinite(groom.positions, 3, "coordinate", path);
  groom.strand_offsets.resize(num_strands + 1);
  for (uint32_t s = 0; s <= num_strands; ++s) groom.strand_offsets[s] = s * verts_per_strand;
  ValidateOrFail(groom, path);
  return groom;
}

Groom LoadGroom(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".hair") return LoadHair(path);
  if (ext == ".tfx") return LoadTfx(path);
  Fail(path, "unknown groom file extension \"" + ext + "\" (expected .hair or .tfx)");
}

}  // namespace hairceres
