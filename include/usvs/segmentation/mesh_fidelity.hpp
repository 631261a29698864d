#pragma once
/// How faithful a mesh is to the iso-surface it was made from: the distance from its vertices
/// and face centroids to the trilinear iso-surface of the volume.
#include <cstddef>

#include "usvs/core/mesh.hpp"
#include "usvs/core/volume.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::segmentation {

struct IsoDistance {
  double mean_mm = 0, max_mm = 0;
  std::size_t points = 0;
  std::size_t unresolved = 0;  ///< points with no iso-surface within two voxels along the search line
};

struct MeshFidelity {
  IsoDistance vertices, centroids;
  double voxel_mm = 0;  ///< the largest voxel spacing: "half a voxel" is half of it
};

/// For each vertex and each face centroid of `m`: the distance to the surface
/// object_field(v, o) = 0 (the trilinear interpolant; background beyond the voxel centres'
/// box), measured along two lines through the point, the field's gradient and the mesh normal
/// (vertex: area-weighted): the nearest sign change within two voxels on each, refined by
/// bisection to 1e-6 voxel, the smaller of the two. A distance along a line bounds the
/// distance to the surface from above.
[[nodiscard]] MeshFidelity mesh_fidelity(const core::Volume& v, const MeshOptions& o, const core::TriMesh& m);

}  // namespace usvs::segmentation
