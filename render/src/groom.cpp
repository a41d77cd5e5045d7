#include "render/groom.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <glog/logging.h>

namespace hairceres {

void Groom::AddStrand(const std::vector<Eigen::Vector3f>& points,
                      const std::vector<float>& point_radii) {
  CHECK_GE(points.size(), 2u) << "a strand needs at least two points";
  CHECK(point_radii.empty() || point_radii.size() == points.size());
  CHECK_LT(positions.size() / 3 + points.size(),
           static_cast<size_t>(std::numeric_limits<int32_t>::max()));
  if (strand_offsets.empty()) strand_offsets.push_back(0);
  const bool had_radii = !radii.empty();
  // Switching from the default radius to per-point radii: materialise the
  // default for the points already stored.
  if (!point_radii.empty() && !had_radii) radii.assign(positions.size() / 3, default_radius);
  for (const Eigen::Vector3f& p : points) positions.insert(positions.end(), p.data(), p.data() + 3);
  if (!radii.empty()) {
    if (point_radii.empty()) {
      radii.insert(radii.end(), points.size(), default_radius);
    } else {
      radii.insert(radii.end(), point_radii.begin(), point_radii.end());
    }
  }
  strand_offsets.push_back(static_cast<uint32_t>(positions.size() / 3));
}

std::string Groom::Validate() const {
  std::ostringstream err;
  if (positions.size() % 3 != 0) return "positions size is not a multiple of 3";
  if (strand_offsets.size() < 2) return "zero strands";
  if (strand_offsets.front() != 0) return "strand_offsets does not start at 0";
  if (strand_offsets.back() != positions.size() / 3) {
    err << "strand_offsets ends at " << strand_offsets.back() << " but there are "
        << positions.size() / 3 << " points";
    return err.str();
  }
  for (size_t s = 0; s + 1 < strand_offsets.size(); ++s) {
    if (static_cast<uint64_t>(strand_offsets[s + 1]) < static_cast<uint64_t>(strand_offsets[s]) + 2) {
      err << "strand " << s << " has fewer than 2 points";
      return err.str();
    }
  }
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) {
      err << "non-finite coordinate at point " << i / 3;
      return err.str();
    }
  }
  if (!radii.empty() && radii.size() != positions.size() / 3) {
    err << "radii has " << radii.size() << " entries for " << positions.size() / 3 << " points";
    return err.str();
  }
  for (size_t i = 0; i < radii.size(); ++i) {
    // Zero is allowed (tapered tips in .hair files); negative is not.
    if (!std::isfinite(radii[i]) || radii[i] < 0.0f) {
      err << "invalid radius " << radii[i] << " at point " << i;
      return err.str();
    }
  }
  if (!std::isfinite(default_radius) || default_radius <= 0.0f) {
    err << "invalid default radius " << default_radius;
    return err.str();
  }
  return {};
}

void Groom::Transform(const Eigen::Matrix4f& m) {
  const Eigen::Matrix3f a = m.topLeftCorner<3, 3>();
  const Eigen::Vector3f t = m.topRightCorner<3, 1>();
  CHECK(m.row(3).isApprox(Eigen::RowVector4f(0, 0, 0, 1))) << "Transform expects an affine matrix";
  for (int i = 0; i < num_points(); ++i) point(i) = a * point(i) + t;
  const float radius_scale = std::cbrt(std::abs(a.determinant()));
  default_radius *= radius_scale;
  for (float& r : radii) r *= radius_scale;
}

void Groom::ScaleTranslate(float scale, const Eigen::Vector3f& translation) {
  for (int i = 0; i < num_points(); ++i) point(i) = scale * point(i) + translation;
  const float radius_scale = std::abs(scale);
  default_radius *= radius_scale;
  for (float& r : radii) r *= radius_scale;
}

float Groom::MaxRadius() const {
  if (radii.empty()) return default_radius;
  return *std::max_element(radii.begin(), radii.end());
}

Eigen::AlignedBox3f Groom::Bounds(bool include_radius) const {
  Eigen::AlignedBox3f box;  // constructed empty
  for (int i = 0; i < num_points(); ++i) box.extend(point(i));
  if (include_radius && !box.isEmpty()) {
    const Eigen::Vector3f r = Eigen::Vector3f::Constant(MaxRadius());
    box = Eigen::AlignedBox3f(box.min() - r, box.max() + r);
  }
  return box;
}

float Groom::StrandLength(int s) const {
  CHECK_GE(s, 0);
  CHECK_LT(s, num_strands());
  float length = 0.0f;
  for (int i = strand_begin(s); i + 1 < strand_end(s); ++i) length += (point(i + 1) - point(i)).norm();
  return length;
}

}  // namespace hairceres
