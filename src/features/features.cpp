#include "usvs/features/features.hpp"

#include <cmath>
#include <limits>

namespace usvs::features {

PlaneFeatures features_of(const moments::Moments& M) {
  const auto& mu = M.mu;
  PlaneFeatures f;
  f.area = M.m[0][0];
  f.xg = M.xg();
  f.yg = M.yg();
  const double d = mu[2][0] - mu[0][2];
  f.alpha = 0.5 * std::atan2(2 * mu[1][1], d);
  f.phi1 = (mu[1][1] * mu[1][1] - mu[2][0] * mu[0][2]) / (d * d + 4 * mu[1][1] * mu[1][1]);
  const double A = mu[3][0] - 3 * mu[1][2], B = 3 * mu[2][1] - mu[0][3];
  const double C = mu[3][0] + mu[1][2], E = mu[2][1] + mu[0][3];
  const double den = C * C + E * E;
  f.phi2 = den > 0 ? (A * A + B * B) / den : std::numeric_limits<double>::quiet_NaN();
  return f;
}

double fold_angle(double d) {
  d = std::remainder(d, M_PI);  // [-pi/2, pi/2]
  return d <= -M_PI / 2 ? d + M_PI : d;
}

}  // namespace usvs::features
