#pragma once
/// The phantoms that examples and tests use (meshes/README.md says how each was made).
#include <vector>

#include "usvs/core/mesh.hpp"

namespace usvs::phantoms {

/// The union of closed meshes (CGAL corefinement: the intersection curves are exact, the
/// vertices away from them stay where they were).
[[nodiscard]] core::TriMesh mesh_union(const std::vector<core::TriMesh>& pieces);

/// The paper's simulated object (section III.C): four overlapping spheres of different radii.
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};
[[nodiscard]] std::vector<Sphere> four_spheres_layout();
/// Their union, each sphere a geodesic sphere of frequency n (20 n^2 faces before the union).
[[nodiscard]] core::TriMesh four_spheres(int n = 24);

/// An egg like the CIRS 055 phantom's: 39 x 18 x 18 mm, a body of revolution about x with the
/// blunter end at +x, centred on its bounding box.
[[nodiscard]] core::TriMesh egg(int n = 32);

}  // namespace usvs::phantoms
