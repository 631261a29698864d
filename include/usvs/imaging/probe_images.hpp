#pragma once
/// Intraoperative images: the probe's planes sampled from a volume, or read from files, then
/// segmented into sub-pixel contours in each plane's metric coordinates.
#include <string>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/pose.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::imaging {

/// A grey image in an image plane. Pixel (u, v) (u along the row, v down the rows) sits at plane
/// coordinates x = spacing.x (u - origin.x), y = spacing.y (v - origin.y): `origin` is the pixel
/// position of the plane origin (the probe origin), as in conventions.md.
struct PlaneImage {
  int width = 0, height = 0;
  Eigen::Vector2d spacing = Eigen::Vector2d::Ones();  ///< mm per pixel
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();   ///< pixels
  std::vector<float> pixels;                          ///< row-major, width * height
  [[nodiscard]] float at(int u, int v) const { return pixels[std::size_t(v) * width + u]; }
};

/// Samples the plane z = 0 of O_T_plane from the volume by trilinear interpolation: a
/// square image of half_width_mm each side of the plane origin at `pixel_mm`; outside the
/// volume the value is `outside`. Where `elevation_limit_mm` > 0 only |x| (if
/// limit_along_x) or |y| below it is imaged (a sweep of that half-length), the rest is `outside`.
/// Throws InputError when the image would be too large (more than 20001 pixels a side or 1e8
/// in all) or the geometry is not positive and finite.
struct SliceGeometry {
  double half_width_mm = 35;
  double pixel_mm = 0.3;
  double elevation_limit_mm = 0;
  bool limit_along_x = true;
};
[[nodiscard]] PlaneImage slice_volume(const core::Volume& volume, const core::Pose& O_T_plane, const SliceGeometry& g,
                                      double outside);

/// Reads a grey image file (PNG, TIFF, ... through OpenCV) with its pixel spacing (mm) and
/// the pixel position of the plane origin. Throws InputError naming the file.
[[nodiscard]] PlaneImage load_image(const std::string& path, const Eigen::Vector2d& spacing, const Eigen::Vector2d& origin);

struct SegmentOptions {
  double iso = 0;              ///< threshold; NaN: Otsu's threshold of the smoothed image
  bool below = false;          ///< the object is where the value is below the threshold
  double smoothing_mm = 0.6;   ///< Gaussian sigma before thresholding (0: none)
  /// Pieces (speckle, noise): a piece is an outer loop with its holes, its area the outer
  /// loop's less the holes'. Pieces smaller than this fraction of the largest piece are
  /// dropped, and so are holes smaller than it (specks inside the object); 1 keeps the
  /// largest piece only, 0 keeps everything. The default suits speckled ultrasound
  /// (docs/registration.md).
  double min_area_fraction = 0.02;
};

/// What segment() left out.
struct Dropped {
  int pieces = 0;          ///< outer loops (with their holes)
  double area_mm2 = 0;     ///< their area
  int holes = 0;           ///< holes of kept pieces
  double hole_area_mm2 = 0;
};

/// Segments the object: Gaussian smoothing (OpenCV), a threshold (given or Otsu's), then the
/// iso-line of the smoothed image by marching squares with linear interpolation (sub-pixel),
/// outer loops counter-clockwise and holes clockwise in plane coordinates. Pixels beyond the
/// image count as background, so loops touching the border are closed along it.
/// `threshold_used` receives the threshold (useful with Otsu).
/// `dropped` receives what min_area_fraction left out.
[[nodiscard]] core::Section segment(const PlaneImage& image, const SegmentOptions& options, double* threshold_used = nullptr,
                                    Dropped* dropped = nullptr);

/// segment()'s rule on loops that do not cross (outer loops counter-clockwise, holes
/// clockwise): the pieces and holes below min_area_fraction of the largest piece dropped.
[[nodiscard]] core::Section keep_pieces(std::vector<core::Loop> loops, double min_area_fraction, Dropped* dropped = nullptr);

/// True when the object touches the image border (or the sweep limit): its section is cut there.
[[nodiscard]] bool touches_border(const PlaneImage& image, const SegmentOptions& options, double threshold);

}  // namespace usvs::imaging
