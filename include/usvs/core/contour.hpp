#pragma once
/// A section of the object by an image plane: closed polygons in the plane's metric (x, y)
/// coordinates. Outer loops run counter-clockwise, holes clockwise (conventions.md), so that
/// Green's theorem gives the moments of the region by summing over loops.
#include <Eigen/Core>
#include <vector>

namespace usvs::core {

struct Loop {
  /// Polygon vertices; segment k runs from points[k] to points[(k + 1) % size].
  std::vector<Eigen::Vector2d> points;
  /// Outward surface normal along segment k, in the plane's frame (its z is the plane normal).
  /// Empty for contours without normals (segmented from images).
  std::vector<Eigen::Vector3d> normals;
};

struct Section {
  std::vector<Loop> loops;
  [[nodiscard]] bool empty() const { return loops.empty(); }
  [[nodiscard]] std::size_t num_segments() const;
  [[nodiscard]] bool has_normals() const;
};

}  // namespace usvs::core
