#include "usvs/core/mesh.hpp"

#include "usvs/core/contour.hpp"

namespace usvs::core {

Eigen::Vector3d TriMesh::face_normal(std::size_t f) const {
  const auto& [a, b, c] = faces[f];
  const Eigen::Vector3d n = (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

double TriMesh::signed_volume() const {
  double v6 = 0;  // divergence theorem: sum of det(a, b, c) / 6 over faces
  for (const auto& [a, b, c] : faces) v6 += vertices[a].dot(vertices[b].cross(vertices[c]));
  return v6 / 6.0;
}

double TriMesh::surface_area() const {
  double s = 0;
  for (const auto& [a, b, c] : faces) s += 0.5 * (vertices[b] - vertices[a]).cross(vertices[c] - vertices[a]).norm();
  return s;
}

Eigen::Vector3d TriMesh::bbox_min() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMin(v);
  return m;
}

Eigen::Vector3d TriMesh::bbox_max() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMax(v);
  return m;
}

std::size_t Section::num_segments() const {
  std::size_t n = 0;
  for (const auto& l : loops) n += l.points.size();
  return n;
}

bool Section::has_normals() const {
  for (const auto& l : loops)
    if (l.normals.size() != l.points.size()) return false;
  return !loops.empty();
}

}  // namespace usvs::core
