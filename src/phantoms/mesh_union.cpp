// Boolean union by CGAL's corefinement (the only CGAL unit of the phantoms stage).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Surface_mesh.h>

#include <stdexcept>

#include "usvs/phantoms/phantoms.hpp"

namespace usvs::phantoms {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

namespace {
Mesh to_cgal(const core::TriMesh& m) {
  Mesh out;
  std::vector<Mesh::Vertex_index> vs;
  for (const auto& v : m.vertices) vs.push_back(out.add_vertex(K::Point_3(v.x(), v.y(), v.z())));
  for (const auto& f : m.faces) out.add_face(vs[f[0]], vs[f[1]], vs[f[2]]);
  return out;
}
}  // namespace

core::TriMesh mesh_union(const std::vector<core::TriMesh>& pieces) {
  if (pieces.empty()) return {};
  Mesh acc = to_cgal(pieces[0]);
  for (std::size_t i = 1; i < pieces.size(); ++i) {
    Mesh b = to_cgal(pieces[i]), out;
    if (!CGAL::Polygon_mesh_processing::corefine_and_compute_union(acc, b, out))
      throw std::runtime_error("mesh_union: the union is not a closed mesh");
    acc = std::move(out);
  }
  acc.collect_garbage();
  core::TriMesh m;
  for (auto v : acc.vertices()) m.vertices.emplace_back(acc.point(v).x(), acc.point(v).y(), acc.point(v).z());
  for (auto f : acc.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(acc.halfedge(f), acc)) t[k++] = int(v);
    m.faces.push_back(t);
  }
  return m;
}

}  // namespace usvs::phantoms
