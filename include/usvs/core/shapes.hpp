#pragma once
/// Analytic closed meshes for tests, benchmarks and phantoms. All outward-oriented.
#include <functional>

#include "usvs/core/mesh.hpp"

namespace usvs::core {

/// Geodesic unit sphere: each icosahedron face split into n x n triangles (20 n^2 faces).
[[nodiscard]] TriMesh geodesic_sphere(int n);

/// The geodesic sphere with every vertex mapped by f (a unit direction -> a surface point).
/// f must map the sphere onto a star-shaped surface for the result to stay a valid mesh.
[[nodiscard]] TriMesh mapped_sphere(int n, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& f);

/// Ellipsoid with semi-axes (a, b, c) along x, y, z, centred at the origin; vertices on it.
[[nodiscard]] TriMesh ellipsoid(double a, double b, double c, int n);

/// Torus around z: major radius R, minor r; n_major x n_minor quads, each split in two.
[[nodiscard]] TriMesh torus(double R, double r, int n_major, int n_minor);

/// An asymmetric star-shaped blob (radius about `radius` mm, bumps of relative size `bump`),
/// with no symmetry, so that its sections determine the probe pose.
[[nodiscard]] TriMesh blob(double radius, double bump, int n);

/// Reverses every face (turns the mesh inside out).
void flip_faces(TriMesh& mesh);
/// Joins vertices closer than tol (tol = 0: identical coordinates) and drops unused ones.
void weld_vertices(TriMesh& mesh, double tol = 0.0);
/// Appends b to a (several disjoint pieces in one mesh).
void append(TriMesh& a, const TriMesh& b);
/// Applies x -> T x to every vertex.
void transform(TriMesh& mesh, const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

}  // namespace usvs::core
