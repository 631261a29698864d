#pragma once
/// The phantoms that examples and tests use (meshes/README.md says how each was made).
#include <vector>

#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::phantoms {

/// The union of closed meshes (CGAL corefinement: the intersection curves are exact, the
/// vertices away from them stay where they were).
[[nodiscard]] core::TriMesh mesh_union(const std::vector<core::TriMesh>& pieces);

/// The paper's simulated object (section III.C): four overlapping spheres of different radii.
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};
[[nodiscard]] std::vector<Sphere> four_spheres_layout();
/// Their union, each sphere a geodesic sphere of frequency n (20 n^2 faces before the union).
[[nodiscard]] core::TriMesh four_spheres(int n = 24);

/// An egg like the CIRS 055 phantom's: 39 x 18 x 18 mm, a body of revolution about x with the
/// blunter end at +x, centred on its bounding box.
[[nodiscard]] core::TriMesh egg(int n = 32);

/// The same egg as an analytic solid: whether a point (egg frame, mm) is inside it.
[[nodiscard]] bool inside_egg(const Eigen::Vector3d& p_egg);

/// Synthetic volumes of the egg in a gel block (volumes/README.md): a 50 x 35 x 35 mm block
/// centred on the origin of the volume frame O, axis-aligned (direction identity), the egg
/// placed by O_T_egg. Voxel values include the partial volume of boundary voxels
/// (supersampled) and are whole numbers, so that they store exactly in 8 or 16 bits.
///  - ct: 0.45 mm voxels, Hounsfield-like: gel 20, egg 120, Gaussian noise sigma 10.
///  - us: 0.3 mm voxels, 0-255: a hyperechoic egg (echo level 200) in gel (40), blurred by an
///    anisotropic Gaussian point-spread function (sigma 0.5 mm lateral x, 0.3 mm axial y,
///    0.7 mm elevation z), multiplied by speckle and by the attenuation exp(-0.01/mm * depth),
///    depth along +y from the block's face at y = -17.55 mm (the probe looks down +y,
///    conventions.md). The speckle is Rayleigh draws smoothed over a grain (sigma 0.35, 0.2,
///    0.5 mm) and rescaled to mean 1, standard deviation 0.1: partially developed speckle,
///    so that one threshold still separates egg and gel (fully developed speckle, 52 %, would
///    not without filtering).
/// Deterministic for a given seed (the generator is std::mt19937_64, fully specified).
enum class Modality { ct, us };
[[nodiscard]] core::Volume egg_volume(Modality m, const core::Pose& O_T_egg = core::Pose::Identity(), unsigned seed = 1);
/// The iso value that separates egg from gel in egg_volume(m) (the egg is above it).
[[nodiscard]] double egg_volume_iso(Modality m);

}  // namespace usvs::phantoms
