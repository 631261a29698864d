#pragma once
/// The field of view of an image plane: the bounded region W of the plane that the probe images,
/// fixed in the plane's own frame (mm). What the probe observes of a section S is R = S ∩ W,
/// whose boundary has two kinds of pieces: the object's contour inside the image, which moves
/// with the object, and the image border inside the object, which does not
/// (docs/field-of-view.md).
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/moments/contour_moments.hpp"

namespace usvs::features {

struct FieldOfView {
  enum class Shape { none, rect, fan };
  Shape shape = Shape::none;
  /// rect: xmin <= x <= xmax, ymin <= y <= ymax (a linear probe; a sweep's band).
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  /// fan: r_min <= |p - apex| <= r_max and the angle of p - apex from the depth axis +y within
  /// half_angle (radians, at most pi/2) on either side (a convex probe).
  double apex_x = 0, apex_y = 0, half_angle = 0, r_min = 0, r_max = 0;

  /// Throw std::invalid_argument unless xmin < xmax, ymin < ymax (finite).
  [[nodiscard]] static FieldOfView rect(double xmin, double xmax, double ymin, double ymax);
  /// Throw std::invalid_argument unless 0 < half_angle <= pi/2 and 0 <= r_min < r_max (finite).
  [[nodiscard]] static FieldOfView fan(double apex_x, double apex_y, double half_angle, double r_min, double r_max);

  [[nodiscard]] bool none() const { return shape == Shape::none; }
  /// The closed region (an unbounded plane for none).
  [[nodiscard]] bool contains(const Eigen::Vector2d& p) const;
  /// The spec it parses from (round trip): "none", "rect:...", "fan:..." (degrees).
  [[nodiscard]] std::string spec() const;
};

/// "none", "rect:XMIN,XMAX,YMIN,YMAX" or "fan:APEX_X,APEX_Y,HALF_ANGLE_DEG,R_MIN,R_MAX" (mm,
/// degrees; docs/cli.md). Throws core::InputError naming `what` (e.g. "--fov") on a bad spec.
[[nodiscard]] FieldOfView parse_fov(const std::string& spec, const std::string& what = "field of view");

/// One field of view per probe plane (US0, US1, US2); none by default.
using ProbeFov = std::array<FieldOfView, 3>;

/// A piece of the image border: the segment a -> b, or (arc) the circle arc about `centre` of
/// `radius` from angle t0 to t1 (counter-clockwise when t1 > t0), whose ends are a and b.
struct BorderPiece {
  bool arc = false;
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0, t0 = 0, t1 = 0;
  [[nodiscard]] double length() const;
  /// The point at parameter u in [0, 1].
  [[nodiscard]] Eigen::Vector2d at(double u) const;
};

/// A piece of the object's contour inside the image: the segment a -> b, oriented as the
/// section's loops (object on the left), with the outward surface normal there in the plane's
/// frame (zero for contours without normals).
struct ContourPiece {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

/// R = S ∩ W as its boundary: the contour pieces (∂S ∩ W) and the border pieces (∂W ∩ S,
/// counter-clockwise about W). Together they bound R with R on their left, so Green's theorem
/// over both gives R's moments; only the contour pieces move with the object.
struct ClippedSection {
  std::vector<ContourPiece> contour;
  std::vector<BorderPiece> border;
  bool clipped = false;      ///< W cut something off S (otherwise R = S)
  bool has_normals = false;  ///< the contour pieces carry surface normals
  [[nodiscard]] bool empty() const { return contour.empty() && border.empty(); }
  /// R = W: the object covers the whole image, no object edge is seen (no information).
  [[nodiscard]] bool whole_image() const { return contour.empty() && !border.empty(); }
  [[nodiscard]] double border_length() const;   ///< length of the image border inside the object (mm)
  [[nodiscard]] double contour_length() const;  ///< length of the object's contour inside the image (mm)
};

/// The border of W, counter-clockwise (empty for none).
[[nodiscard]] std::vector<BorderPiece> border_of(const FieldOfView& w);

/// S ∩ W, exact: each segment of S cut where it crosses ∂W, each piece of ∂W cut where it
/// crosses S, the pieces kept by where their midpoints lie (docs/field-of-view.md). A piece of
/// S lying along ∂W is kept as contour when S and W are on the same side of it; border pieces
/// along ∂S are dropped. With W = none, every segment of S is a contour piece.
[[nodiscard]] ClippedSection clip(const core::Section& s, const FieldOfView& w);

/// R's boundary as closed loops (the pieces joined end to end, each arc cut into up to
/// `arc_chords` chords; no normals): for measures that take polygons (the fit).
[[nodiscard]] core::Section region_loops(const ClippedSection& r, int arc_chords = 64);

/// Moments of R, exact: Green's theorem over the contour and border pieces, the border arcs
/// in closed form (a fan of triangles plus a circular sector; docs/field-of-view.md).
[[nodiscard]] moments::Moments moments_of(const ClippedSection& r);

}  // namespace usvs::features
