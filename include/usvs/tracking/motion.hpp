#pragma once
/// Rigid motions of the object in the world, W_T_O(t) = M(t) with M(0) = I (docs/tracking.md).
#include <optional>
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"

namespace usvs::tracking {

/// One of the motions of `usvs track --motion SPEC` (docs/cli.md):
///  - breathing:AMP_MM,PERIOD_S,N[,AX,AY,AZ[,ROT_DEG]]  Lujan's model: a translation of
///    AMP (1 - cos^(2N)(pi t / PERIOD)) along the unit axis (default the object's z), and a
///    rotation in phase about the axis through the object's origin, of ROT_DEG times the same
///    fraction (0 .. 1) of the stroke;
///  - sine:AMP_MM,PERIOD_S[,AX,AY,AZ]  a translation of AMP sin(2 pi t / PERIOD) along the axis;
///  - ramp:SPEED_MM_S[,AX,AY,AZ]  a constant velocity along the axis;
///  - file:PATH  samples t,tx,ty,tz,rx,ry,rz (s; pose format of docs/conventions.md: mm, theta*u
///    deg), times increasing from 0, the pose at t = 0 the identity; linear interpolation of
///    the translation, slerp of the rotation, no extrapolation (end_time()).
class Motion {
 public:
  /// Throws core::InputError on a malformed spec or a value out of range.
  [[nodiscard]] static Motion parse(const std::string& spec);

  [[nodiscard]] core::Pose at(double t_s) const;  ///< W_T_O(t)
  /// The period when the motion is periodic by its spec (breathing, sine); nullopt otherwise.
  [[nodiscard]] std::optional<double> period() const;
  /// The last time the motion is defined at (a file's last sample; infinity otherwise).
  [[nodiscard]] double end_time() const;
  [[nodiscard]] const std::string& spec() const { return spec_; }

 private:
  enum class Kind { breathing, sine, ramp, file };
  Kind kind_ = Kind::ramp;
  std::string spec_;
  double amp_ = 0, period_ = 1, speed_ = 0, rot_rad_ = 0;
  int n_ = 1;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitZ();
  std::vector<double> times_;
  std::vector<core::Pose> poses_;
};

}  // namespace usvs::tracking
