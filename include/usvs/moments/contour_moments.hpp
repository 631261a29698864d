#pragma once
/// Moments up to order 3 of a region bounded by closed polygons, by Green's theorem.
#include <span>

#include "usvs/core/contour.hpp"

namespace usvs::moments {

/// m[i][j] and mu[i][j] are set for i + j <= 3 (the others are zero).
struct Moments {
  double m[4][4] = {};   ///< m_ij = integral of x^i y^j dA, about the plane origin (mm^(2+i+j))
  double mu[4][4] = {};  ///< central moments, about the centroid
  [[nodiscard]] double area() const { return m[0][0]; }
  [[nodiscard]] double xg() const { return m[1][0] / m[0][0]; }
  [[nodiscard]] double yg() const { return m[0][1] / m[0][0]; }
};

/// Moments of the region bounded by `loops` (outer loops counter-clockwise, holes clockwise):
/// m_ij = -1/(j+1) * contour integral of x^i y^(j+1) dx, summed over the loops' segments in
/// closed form, exact for polygons. Computed about the mean of the points, then shifted, for
/// precision far from the plane origin.
[[nodiscard]] Moments moments_of(std::span<const core::Loop> loops);
/// Adds to a[i][j] the moments of x^i y^j over the signed triangle (0, p, q) (i + j <= 3):
/// Green's theorem for the segment p -> q with the fan about the origin.
void add_triangle_moments(double (&a)[4][4], const Eigen::Vector2d& p, const Eigen::Vector2d& q);
/// The moments from a[i][j] = integral of (x - c.x)^i (y - c.y)^j dA (i + j <= 3), the raw
/// moments about a reference point c near the region (for precision).
[[nodiscard]] Moments moments_from_local(const double (&a)[4][4], const Eigen::Vector2d& c);
[[nodiscard]] inline Moments moments_of(const core::Section& s) { return moments_of(std::span(s.loops)); }

}  // namespace usvs::moments
