#include "usvs/core/volume.hpp"

#include <cmath>

namespace usvs::core {

double Volume::sample(const Eigen::Vector3d& world, double outside) const {
  const Eigen::Vector3d p = to_index(world);
  if (!(p.minCoeff() >= 0) || p.x() > size.x() - 1 || p.y() > size.y() - 1 || p.z() > size.z() - 1) return outside;
  const int i = std::min(int(p.x()), size.x() - 2), j = std::min(int(p.y()), size.y() - 2), k = std::min(int(p.z()), size.z() - 2);
  if (i < 0 || j < 0 || k < 0) return at(std::max(i, 0), std::max(j, 0), std::max(k, 0));  // a one-voxel-thick axis
  const double fx = p.x() - i, fy = p.y() - j, fz = p.z() - k;
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  const double c00 = lerp(at(i, j, k), at(i + 1, j, k), fx), c10 = lerp(at(i, j + 1, k), at(i + 1, j + 1, k), fx);
  const double c01 = lerp(at(i, j, k + 1), at(i + 1, j, k + 1), fx), c11 = lerp(at(i, j + 1, k + 1), at(i + 1, j + 1, k + 1), fx);
  return lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz);
}

}  // namespace usvs::core
