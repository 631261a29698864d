#include "slicing/cgal_reference_slicer.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_slicer.h>
#include <CGAL/Surface_mesh.h>

namespace usvs::slicing {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

struct CgalReferenceSlicer::Impl {
  Mesh mesh;
  std::unique_ptr<CGAL::Polygon_mesh_slicer<Mesh, K>> slicer;
};

CgalReferenceSlicer::CgalReferenceSlicer(const core::TriMesh& m) : impl_(std::make_unique<Impl>()) {
  std::vector<Mesh::Vertex_index> vs;
  for (const auto& v : m.vertices) vs.push_back(impl_->mesh.add_vertex(K::Point_3(v.x(), v.y(), v.z())));
  for (const auto& f : m.faces) impl_->mesh.add_face(vs[f[0]], vs[f[1]], vs[f[2]]);
  impl_->slicer = std::make_unique<CGAL::Polygon_mesh_slicer<Mesh, K>>(impl_->mesh);
}

CgalReferenceSlicer::~CgalReferenceSlicer() = default;

namespace {
double signed_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return a / 2;
}

bool inside(const Eigen::Vector2d& q, const std::vector<Eigen::Vector2d>& p) {
  bool in = false;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++)
    if ((p[i].y() > q.y()) != (p[j].y() > q.y()) &&
        q.x() < (p[j].x() - p[i].x()) * (q.y() - p[i].y()) / (p[j].y() - p[i].y()) + p[i].x())
      in = !in;
  return in;
}
}  // namespace

core::Section CgalReferenceSlicer::slice(const core::Pose& O_T_plane) const {
  const Eigen::Vector3d n = O_T_plane.linear().col(2), o = O_T_plane.translation();
  std::vector<std::vector<K::Point_3>> polylines;
  (*impl_->slicer)(K::Plane_3(n.x(), n.y(), n.z(), -n.dot(o)), std::back_inserter(polylines));

  const core::Pose P_T_O = O_T_plane.inverse();
  core::Section s;
  for (const auto& pl : polylines) {
    core::Loop l;
    for (const auto& p : pl) l.points.push_back((P_T_O * Eigen::Vector3d(p.x(), p.y(), p.z())).head<2>());
    if (l.points.size() > 1 && (l.points.front() - l.points.back()).norm() == 0) l.points.pop_back();  // closed polyline
    if (l.points.size() >= 3) s.loops.push_back(std::move(l));
  }
  for (auto& l : s.loops) {
    int depth = 0;
    for (const auto& other : s.loops)
      if (&other != &l && inside(l.points.front(), other.points)) ++depth;
    if ((signed_area(l.points) > 0) != (depth % 2 == 0)) std::reverse(l.points.begin(), l.points.end());
  }
  return s;
}

}  // namespace usvs::slicing
