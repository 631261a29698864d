#pragma once
/// Interaction matrices of one section's moments and features: d(feature)/dt = L v, with v
/// the twist (vx, vy, vz, wx, wy, wz) of the plane's own frame (docs/interaction-matrix.md).
#include "usvs/core/contour.hpp"
#include "usvs/moments/contour_moments.hpp"

namespace usvs::features {

using Row6 = Eigen::Matrix<double, 1, 6>;

struct PlaneInteraction {
  Row6 area, xg, yg, alpha, sqrt_a, phi1, phi2;
  /// True when the out-of-plane columns (vz, wx, wy) come from the surface normals; false
  /// for contours without normals, whose out-of-plane columns are left zero.
  bool out_of_plane = false;
};

/// Rows for the section `s` with moments `M` (= moments_of(s)). In-plane columns in closed form
/// from the moments; out-of-plane columns from each segment's normal n (section 2-3):
/// the contour integrals of g * sigma, sigma = n_z (n_x dy - n_y dx) / (n_x^2 + n_y^2),
/// exact for a polygon cut from a triangle mesh.
/// Without `with_phi2`, phi2's row (which alone needs the order-4 integrals) is left NaN and
/// the integrals take a 2-point instead of a 3-point rule: about half the work.
[[nodiscard]] PlaneInteraction interaction_of(const core::Section& s, const moments::Moments& M, bool with_phi2 = true);

struct ClippedSection;
/// Rows for a section clipped by a field of view, R = S ∩ W with moments M = moments_of(r):
/// every column a line integral over the object's contour inside W only, since the image
/// border does not move in the image (docs/field-of-view.md). R = W gives zero rows.
[[nodiscard]] PlaneInteraction interaction_of(const ClippedSection& r, const moments::Moments& M, bool with_phi2 = true);

}  // namespace usvs::features
