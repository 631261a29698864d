#pragma once
// Private to usvs_io: mesh reading. load_mesh (mesh_io.cpp) checks a file's structure first
// (mesh_validate.cpp: counts against the file size, every number parsed with range checks,
// list lengths and face indices bounded, nothing missing or left over), then CGAL's polygon-soup
// readers read it in doubles (mesh_orient.cpp, the CGAL unit of io). docs/bad-inputs.md.
#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace usvs::io::detail {

enum class MeshFormat { ply, off, obj, stl, unknown };

[[nodiscard]] MeshFormat mesh_format_of(const std::string& path);

/// Walks the whole file without allocating for what it declares; throws InputError naming the
/// file and the fault.
void validate_mesh_file(const std::string& path, MeshFormat format);

/// CGAL::IO::read_PLY / read_OFF / read_OBJ / read_STL into a polygon soup; throws InputError
/// when CGAL refuses the file.
void read_polygon_soup(const std::string& path, MeshFormat format, std::vector<Eigen::Vector3d>& points,
                       std::vector<std::vector<std::size_t>>& polygons);

}  // namespace usvs::io::detail
