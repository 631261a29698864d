#pragma once
/// CGAL's Polygon_mesh_slicer (its AABB tree built once, at the first query), the reference for
/// tests and benchmarks. Not part of the public API.
#include <memory>

#include "usvs/core/contour.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"

namespace usvs::slicing {

class CgalReferenceSlicer {
 public:
  explicit CgalReferenceSlicer(const core::TriMesh& mesh);
  ~CgalReferenceSlicer();
  /// Loops in the plane's coordinates, without normals. CGAL's polylines are unoriented; each
  /// is oriented here by its nesting depth (even: counter-clockwise, odd: clockwise).
  [[nodiscard]] core::Section slice(const core::Pose& O_T_plane) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace usvs::slicing
