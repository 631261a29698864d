#include "usvs/phantoms/phantoms.hpp"

#include <cmath>

#include "usvs/core/shapes.hpp"

namespace usvs::phantoms {

std::vector<Sphere> four_spheres_layout() {
  return {{{0, 0, 0}, 12}, {{14, 3, -1}, 8}, {{-5, 12, 4}, 7}, {{3, -5, 12}, 5.5}};
}

core::TriMesh four_spheres(int n) {
  std::vector<core::TriMesh> pieces;
  for (const auto& s : four_spheres_layout())
    pieces.push_back(core::mapped_sphere(n, [&](const Eigen::Vector3d& u) -> Eigen::Vector3d { return s.centre + s.radius * u; }));
  return mesh_union(pieces);
}

core::TriMesh egg(int n) {
  // Radius along the axis: an ellipse profile widened towards +x, r(t) = sqrt(1 - t^2)(1 + k t),
  // t in [-1, 1]; its maximum is scaled to 9 mm, the half length is 19.5 mm.
  const double k = 0.2, L = 19.5, R = 9.0;
  double peak = 0;
  for (int i = 0; i <= 100000; ++i) {
    const double t = -1 + 2e-5 * i;
    peak = std::max(peak, std::sqrt(1 - t * t) * (1 + k * t));
  }
  return core::mapped_sphere(n, [&](const Eigen::Vector3d& u) -> Eigen::Vector3d {
    const double w = (1 + k * u.x()) * R / peak;  // scaling the circle of latitude at t = u.x
    return Eigen::Vector3d(L * u.x(), w * u.y(), w * u.z());
  });
}

}  // namespace usvs::phantoms
