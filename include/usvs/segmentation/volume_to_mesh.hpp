#pragma once
/// Volumes -> closed surface meshes (CGAL Mesh_3 on the grey-level image, behind this header).
#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "usvs/core/errors.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::segmentation {

/// What the object is, and the surface criteria (0: the defaults below).
struct MeshOptions {
  /// The object is where the trilinearly interpolated value is above `iso` (`below`: below it).
  double iso = std::numeric_limits<double>::quiet_NaN();
  bool below = false;
  /// Or, instead of `iso`: the voxels equal to `label` (a labelled image with several values);
  /// the surface is then the 1/2 level of the object's interpolated indicator.
  std::optional<double> label;
  double facet_size_mm = 0;      ///< Mesh_3 facet_size; 0: default_facet_size
  double facet_distance_mm = 0;  ///< Mesh_3 facet_distance; 0: default_facet_distance
  /// Refinement stops (MeshingError) past this many Delaunay vertices: a surface finer than
  /// the criteria can follow (white noise at a mid-grey iso) instead of running for ever.
  std::size_t max_vertices = 4'000'000;
  /// And past this many seconds of refinement (checked every 2 s; 0: no limit). Bounds the
  /// time on any input; a finished mesh does not depend on it (docs/benchmarks.md for times).
  int max_seconds = 120;
};

/// Mesh_3 could not mesh a valid volume with these settings (CGAL failure, vertex limit). It is
/// an InputError (one line, exit 2 in the CLI): another iso, label or facet size is the remedy.
class MeshingError : public core::InputError {
 public:
  using core::InputError::InputError;
};

/// The object as a field: a volume of the same geometry whose trilinear interpolant is > 0
/// exactly inside the object (value - iso; iso - value for `below`; indicator - 1/2 for a
/// label). Throws InputError when no voxel is inside, or when neither or both of iso and
/// label are given, or iso is not finite.
[[nodiscard]] core::Volume object_field(const core::Volume& v, const MeshOptions& o);

/// The boundary of the object in a volume, as a closed, welded, outward-oriented triangle mesh
/// in the volume's physical coordinates (origin, spacing and direction honoured; mm).
///
/// The object is `object_field(v, o) > 0`, docs/cli.md's rule; beyond the voxel centres' box
/// counts as background, so an object that touches the box is closed along it. Every connected
/// piece is kept (each seeded from its own voxels, so small ones are not missed; keep_pieces
/// filters them); a cavity gives an inner, inward-facing shell.
///
/// Mesh_3 surface criteria: facet_size, facet_distance (defaults below), facet_angle = 30 deg;
/// manifold surface; no exude, no perturb (they only move tetrahedra). Sequential, hence
/// deterministic, unless built with USVS_MESH3_PARALLEL.
///
/// `progress` receives stage messages ("seeded N connected pieces", "refined: F faces"...)
/// and, while Mesh_3 works, "meshing, N s" every two seconds from a helper thread (calls
/// are never concurrent). Throws InputError as object_field does and when the volume is
/// thinner than two voxels along an axis, std::invalid_argument for a non-positive or
/// non-finite facet size or distance, and MeshingError when Mesh_3 fails or stops.
[[nodiscard]] core::TriMesh volume_to_mesh(const core::Volume& v, const MeshOptions& o,
                                           const std::function<void(const std::string&)>& progress = {});

/// The same with an iso value (the object above `iso`, or below it for `below`).
[[nodiscard]] core::TriMesh volume_to_mesh(const core::Volume& v, double iso, bool below, double facet_size_mm,
                                           const std::function<void(const std::string&)>& progress = {});

/// The facet size used when none is given: 1 mm, or two voxels where they are coarser (finer
/// facets add no information then, only time; docs/benchmarks.md).
[[nodiscard]] double default_facet_size(const core::Volume& v);

/// The facet distance used when none is given: half the largest voxel spacing, or a twentieth
/// of the facet size where that is coarser. Below half a voxel the refinement chases the
/// voxel staircase and the noise of real images instead of the organ's surface.
[[nodiscard]] double default_facet_distance(const core::Volume& v, double facet_size_mm);

}  // namespace usvs::segmentation
