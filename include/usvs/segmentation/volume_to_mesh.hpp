#pragma once
/// Volumes -> closed surface meshes (CGAL Mesh_3 on the grey-level image, behind this header).
#include <functional>
#include <string>

#include "usvs/core/mesh.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::segmentation {

/// The boundary of the object in a grey volume, as a closed, welded, outward-oriented
/// triangle mesh in the volume's physical coordinates (origin, spacing and direction
/// honoured; mm).
///
/// The object is where the trilinearly interpolated value is above `iso` (`below`: below
/// it), docs/cli.md's rule; beyond the voxel centres' box counts as background, so an object that
/// touches the box is closed along it. Every connected piece is kept (each seeded from its
/// own voxels, so small ones are not missed); a cavity gives an inner, inward-facing shell.
///
/// Mesh_3 surface criteria: facet_size = `facet_size_mm`, facet_distance = facet_size / 20
/// (for a labelled, two-valued image at least half the largest voxel spacing, so that it
/// does not chase the voxel staircase),
/// facet_angle = 30 deg; manifold surface; no exude, no perturb (they only move tetrahedra).
/// Sequential, hence deterministic, unless built with USVS_MESH3_PARALLEL.
///
/// `progress` receives a few stage messages ("N pieces seeded", "refined: F faces"...).
/// Throws InputError when no voxel is on the object's side of the iso value, or when the
/// volume is empty or thinner than two voxels along an axis, and std::invalid_argument for
/// a non-positive or non-finite facet size or iso.
[[nodiscard]] core::TriMesh volume_to_mesh(const core::Volume& v, double iso, bool below, double facet_size_mm,
                                           const std::function<void(const std::string&)>& progress = {});

/// The facet size used when none is given: 1 mm, or two voxels where they are coarser (finer
/// facets add no information then, only time: an organ image of 438 x 353 x 165 voxels of
/// 0.8 x 0.8 x 1.5 mm meshes in 1.7 s at 3 mm, 13 s at 1 mm).
[[nodiscard]] double default_facet_size(const core::Volume& v);

}  // namespace usvs::segmentation
