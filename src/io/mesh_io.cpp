// Mesh files: read through CGAL's polygon-soup readers after a structure check (mesh_formats.hpp),
// written through assimp (and OFF by hand).
#include "usvs/io/mesh_io.hpp"

#include <assimp/Exporter.hpp>
#include <assimp/scene.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "mesh_formats.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/core/output_file.hpp"
#include "usvs/core/shapes.hpp"

namespace usvs::io {

MeshCheck check_mesh(const core::TriMesh& mesh) {
  MeshCheck c;
  const Eigen::Vector3d ext = mesh.bbox_max() - mesh.bbox_min();
  const double tiny = 1e-14 * ext.squaredNorm();
  struct HalfEdge {
    int lo, hi, from;
    bool operator<(const HalfEdge& o) const { return lo != o.lo ? lo < o.lo : hi < o.hi; }
  };
  std::vector<HalfEdge> he;
  he.reserve(3 * mesh.faces.size());
  const auto n = mesh.vertices.size();
  for (const auto& t : mesh.faces)
    for (int i : t)
      if (i < 0 || std::size_t(i) >= n)
        throw core::InputError("a face refers to vertex " + std::to_string(i) + " of " + std::to_string(n));
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).squaredNorm() <= tiny * tiny)
      ++c.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a != b) he.push_back({std::min(a, b), std::max(a, b), a});
    }
  }
  std::sort(he.begin(), he.end());
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
    if (j - i == 1) ++c.border_edges;
    else if (j - i > 2) ++c.nonmanifold_edges;
    else if (he[i].from == he[i + 1].from) ++c.misoriented_edges;
    i = j;
  }
  return c;
}

core::TriMesh load_mesh(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw core::InputError("mesh '" + path + "': no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw core::InputError("mesh '" + path + "': not a regular file");
  if (std::filesystem::file_size(path, ec) == 0) throw core::InputError("mesh '" + path + "': empty file");
  const detail::MeshFormat format = detail::mesh_format_of(path);
  // The structure first (counts, lengths, indices, numbers), then CGAL reads it in doubles.
  detail::validate_mesh_file(path, format);
  std::vector<Eigen::Vector3d> points;
  std::vector<std::vector<std::size_t>> polygons;
  detail::read_polygon_soup(path, format, points, polygons);

  core::TriMesh m;
  m.vertices = std::move(points);
  for (const auto& poly : polygons) {
    if (poly.size() < 3) throw core::InputError("mesh '" + path + "': a face with fewer than 3 vertices");
    for (std::size_t i : poly)
      if (i >= m.vertices.size())
        throw core::InputError("mesh '" + path + "': a face refers to vertex " + std::to_string(i) + " of " + std::to_string(m.vertices.size()));
    for (std::size_t k = 1; k + 1 < poly.size(); ++k)  // a fan: faces are taken as convex
      m.faces.push_back({int(poly[0]), int(poly[k]), int(poly[k + 1])});
  }
  if (m.faces.empty()) throw core::InputError("mesh '" + path + "': no triangles in the file");
  for (const auto& v : m.vertices)
    if (!v.allFinite()) throw core::InputError("mesh '" + path + "': a vertex coordinate is not finite");
  core::weld_vertices(m);  // identical positions (STL repeats them; PLY and OFF may)
  {  // vertices no face uses are dropped
    std::vector<int> id(m.vertices.size(), -1);
    std::vector<Eigen::Vector3d> used;
    for (auto& f : m.faces)
      for (int& i : f) {
        if (id[std::size_t(i)] < 0) id[std::size_t(i)] = int(used.size()), used.push_back(m.vertices[std::size_t(i)]);
        i = id[std::size_t(i)];
      }
    m.vertices = std::move(used);
  }

  MeshCheck c = check_mesh(m);
  if (c.degenerate_faces)
    throw core::InputError("mesh '" + path + "': " + std::to_string(c.degenerate_faces) +
                           " degenerate faces (repeated vertices or zero area)");
  if (c.border_edges)
    throw core::InputError("mesh '" + path + "': not closed (" + std::to_string(c.border_edges) + " border edges)");
  if (c.nonmanifold_edges)
    throw core::InputError("mesh '" + path + "': not manifold (" + std::to_string(c.nonmanifold_edges) +
                           " edges shared by more than two faces)");
  try {
    orient_outward(m);
  } catch (const core::InputError& e) {
    throw core::InputError("mesh '" + path + "': " + e.what());
  }
  if (check_mesh(m).misoriented_edges)
    throw core::InputError("mesh '" + path + "': faces cannot be oriented consistently (not orientable)");
  return m;
}

void save_mesh(const std::string& path, const core::TriMesh& mesh) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".off") {  // assimp reads OFF but has no OFF exporter; the format is four lines of header.
    core::write_file(path, [&](std::ostream& out) {
      out.precision(17);
      out << "OFF\n" << mesh.vertices.size() << ' ' << mesh.faces.size() << " 0\n";
      for (const auto& v : mesh.vertices) out << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
      for (const auto& f : mesh.faces) out << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
    });
    return;
  }
  const std::string format = ext == ".ply" ? "plyb" : ext == ".stl" ? "stlb" : ext == ".obj" ? "objnomtl" : "";
  if (format.empty()) throw core::InputError("mesh '" + path + "': unsupported extension (use .ply, .stl, .obj or .off)");

  aiScene scene;  // owns what is assigned below and frees it in its destructor
  scene.mRootNode = new aiNode();
  scene.mMaterials = new aiMaterial*[1]{new aiMaterial()};
  scene.mNumMaterials = 1;
  scene.mMeshes = new aiMesh*[1]{new aiMesh()};
  scene.mNumMeshes = 1;
  scene.mRootNode->mMeshes = new unsigned[1]{0};
  scene.mRootNode->mNumMeshes = 1;
  aiMesh* am = scene.mMeshes[0];
  am->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  am->mMaterialIndex = 0;
  am->mNumVertices = unsigned(mesh.vertices.size());
  am->mVertices = new aiVector3D[am->mNumVertices];
  for (unsigned i = 0; i < am->mNumVertices; ++i)
    am->mVertices[i] = aiVector3D(ai_real(mesh.vertices[i].x()), ai_real(mesh.vertices[i].y()), ai_real(mesh.vertices[i].z()));
  am->mNumFaces = unsigned(mesh.faces.size());
  am->mFaces = new aiFace[am->mNumFaces];
  for (unsigned f = 0; f < am->mNumFaces; ++f) {
    am->mFaces[f].mNumIndices = 3;
    am->mFaces[f].mIndices = new unsigned[3]{unsigned(mesh.faces[f][0]), unsigned(mesh.faces[f][1]), unsigned(mesh.faces[f][2])};
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(&scene, format);
  if (!blob || blob->next) throw core::InputError("mesh '" + path + "': cannot write: " + exporter.GetErrorString());
  core::write_file(path, std::string_view(static_cast<const char*>(blob->data), blob->size));  // whole or not at all
}

}  // namespace usvs::io
