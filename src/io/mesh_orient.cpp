// Mesh reading (CGAL's polygon-soup readers) and the orientation of closed meshes (CGAL's
// polygon-mesh processing): the CGAL unit of io (INRIMAGE's ImageIO aside).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/OFF.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/IO/STL.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <iostream>
#include <sstream>

#include "mesh_formats.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"

namespace usvs::io {

namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

void detail::read_polygon_soup(const std::string& path, detail::MeshFormat format, std::vector<Eigen::Vector3d>& points,
                               std::vector<std::vector<std::size_t>>& polygons) {
  std::vector<K::Point_3> p;
  polygons.clear();
  bool ok = false;
  // The readers print to std::cerr / std::cout on some faults even when not verbose.
  std::ostringstream sink;
  auto* cerr = std::cerr.rdbuf(sink.rdbuf());
  auto* cout = std::cout.rdbuf(sink.rdbuf());
  try {
    const auto np = CGAL::parameters::verbose(false);
    switch (format) {
      case detail::MeshFormat::ply: ok = CGAL::IO::read_PLY(path, p, polygons, np); break;
      case detail::MeshFormat::off: ok = CGAL::IO::read_OFF(path, p, polygons, np); break;
      case detail::MeshFormat::obj: ok = CGAL::IO::read_OBJ(path, p, polygons, np); break;
      case detail::MeshFormat::stl: {
        std::vector<std::array<std::size_t, 3>> triangles;
        ok = CGAL::IO::read_STL(path, p, triangles, np);
        for (const auto& t : triangles) polygons.push_back({t[0], t[1], t[2]});
        break;
      }
      case detail::MeshFormat::unknown: break;
    }
  } catch (const std::exception& e) {
    std::cerr.rdbuf(cerr);
    std::cout.rdbuf(cout);
    throw core::InputError("mesh '" + path + "': cannot read: " + e.what());
  }
  std::cerr.rdbuf(cerr);
  std::cout.rdbuf(cout);
  if (!ok) throw core::InputError("mesh '" + path + "': cannot read (CGAL's reader refused the file)");
  points.clear();
  points.reserve(p.size());
  for (const auto& q : p) points.emplace_back(q.x(), q.y(), q.z());
}

bool orient_outward(core::TriMesh& m) {
  std::vector<K::Point_3> points;
  points.reserve(m.vertices.size());
  for (const auto& v : m.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> polygons;
  polygons.reserve(m.faces.size());
  for (const auto& f : m.faces) polygons.push_back({std::size_t(f[0]), std::size_t(f[1]), std::size_t(f[2])});
  const auto before = polygons;

  // Makes neighbouring faces agree; duplicates points (returns false) where it cannot.
  if (!PMP::orient_polygon_soup(points, polygons) || points.size() != m.vertices.size())
    throw core::InputError("faces cannot be oriented consistently (non-manifold vertex or not orientable)");
  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  if (!CGAL::is_closed(mesh)) throw core::InputError("not closed after orientation");
  // Each piece outward; a piece nested inside another (a cavity) inward.
  PMP::orient_to_bound_a_volume(mesh);

  core::TriMesh out;
  out.vertices.reserve(mesh.number_of_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : mesh.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) t[k++] = int(v);
    out.faces.push_back(t);
  }
  // Surface_mesh keeps the soup's vertex and face order, so only a face's turn may differ
  // (it may also start at another corner).
  bool changed = false;
  for (std::size_t i = 0; i < out.faces.size() && !changed; ++i) {
    const auto& a = out.faces[i];
    const auto& b = before[i];
    bool same = false;
    for (int r = 0; r < 3; ++r)
      same = same || (std::size_t(a[r]) == b[0] && std::size_t(a[(r + 1) % 3]) == b[1] && std::size_t(a[(r + 2) % 3]) == b[2]);
    changed = !same;
  }
  m = std::move(out);
  return changed;
}

}  // namespace usvs::io
