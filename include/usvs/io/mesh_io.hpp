#pragma once
/// Mesh files in and out, through assimp (STL ascii/binary, OBJ, PLY, OFF and the rest).
#include <string>

#include "usvs/core/mesh.hpp"

namespace usvs::io {

/// What check_mesh found; a mesh fit for slicing has all counts zero.
struct MeshCheck {
  std::size_t border_edges = 0;        ///< edges with one face: the mesh is open
  std::size_t nonmanifold_edges = 0;   ///< edges with more than two faces
  std::size_t misoriented_edges = 0;   ///< edges whose two faces run the same way along them
  std::size_t degenerate_faces = 0;    ///< repeated vertices or zero area
  [[nodiscard]] bool ok() const {
    return border_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate_faces == 0;
  }
};
[[nodiscard]] MeshCheck check_mesh(const core::TriMesh& mesh);

/// Turns every connected piece so that the mesh bounds a volume with outward normals
/// (nested shells: cavities point inward). CGAL's polygon-mesh processing; returns whether
/// anything was reversed. Throws InputError when the faces cannot be oriented consistently.
bool orient_outward(core::TriMesh& mesh);

/// Reads a mesh, triangulates, joins identical vertices, checks it (empty, open, not
/// manifold, degenerate faces: InputError naming the file and the fault) and orients it
/// outward when it is inside out.
[[nodiscard]] core::TriMesh load_mesh(const std::string& path);

/// Writes a mesh; the format follows the extension (.ply binary, .stl binary, .obj, .off).
void save_mesh(const std::string& path, const core::TriMesh& mesh);

}  // namespace usvs::io
