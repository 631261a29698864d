#pragma once
/// A triangle mesh: vertex positions (mm, object frame) and faces as vertex-index triples,
/// counter-clockwise about the outward normal.
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace usvs::core {

struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;

  [[nodiscard]] Eigen::Vector3d face_normal(std::size_t f) const;  ///< unit, zero if degenerate
  [[nodiscard]] double signed_volume() const;                      ///< > 0 when outward
  [[nodiscard]] double surface_area() const;
  [[nodiscard]] Eigen::Vector3d bbox_min() const;
  [[nodiscard]] Eigen::Vector3d bbox_max() const;
};

}  // namespace usvs::core
