#pragma once
/// Moment-based features of one section (paper eq. 2, conventions.md).
#include "usvs/moments/contour_moments.hpp"

namespace usvs::features {

struct PlaneFeatures {
  double xg = 0, yg = 0;  ///< centroid (mm, plane frame)
  double alpha = 0;       ///< 1/2 atan2(2 mu11, mu20 - mu02), radians, modulo pi
  double area = 0;        ///< m00 (mm^2)
  double phi1 = 0;        ///< (mu11^2 - mu20 mu02) / ((mu20 - mu02)^2 + 4 mu11^2)
  double phi2 = 0;        ///< ((mu30-3mu12)^2 + (3mu21-mu03)^2) / ((mu30+mu12)^2 + (mu21+mu03)^2); NaN if 0/0
};

[[nodiscard]] PlaneFeatures features_of(const moments::Moments& M);

/// An angle difference folded into (-pi/2, pi/2] (alpha is defined modulo pi).
[[nodiscard]] double fold_angle(double d);

}  // namespace usvs::features
