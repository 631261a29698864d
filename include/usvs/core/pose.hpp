#pragma once
/// Rigid poses and twists (conventions.md): a pose T = (R, t) maps probe coordinates into
/// object coordinates, x_O = R x_P + t; a twist is (v, w) in the probe frame.
#include <Eigen/Geometry>
#include <string>

namespace usvs::core {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Pose = Eigen::Isometry3d;

/// [w]x : the cross-product matrix.
[[nodiscard]] Eigen::Matrix3d hat(const Eigen::Vector3d& w);

/// Exponential map of SE(3) for the twist (v, w): rotation by Rodrigues, translation V v.
[[nodiscard]] Pose exp_se3(const Vector6d& twist);
/// Inverse of exp_se3 (rotation angle in [0, pi]).
[[nodiscard]] Vector6d log_se3(const Pose& T);

/// Six numbers tx,ty,tz (mm), rx,ry,rz (rotation vector theta*u, degrees) -> pose.
[[nodiscard]] Pose pose_from_vector(const Vector6d& t_mm_r_deg);
/// Pose -> (tx, ty, tz, theta*u in degrees).
[[nodiscard]] Vector6d pose_to_vector(const Pose& T);

/// Parses "tx,ty,tz,rx,ry,rz" or 16 comma/space separated numbers (a row-major 4x4 matrix),
/// or the path of a text file holding either. Throws InputError on anything else (NaN,
/// wrong count, a matrix that is not a rigid transform).
[[nodiscard]] Pose parse_pose(const std::string& text);
/// A 4x4 row-major matrix -> pose, checking that it is rigid (to 1e-4, so that six printed digits pass; then re-orthonormalised).
[[nodiscard]] Pose pose_from_matrix(const Eigen::Matrix4d& M);

/// The error of an estimate against the truth: E = T_est^-1 * T_true (conventions.md).
struct PoseError {
  double t_mm = 0;          ///< |translation of E|
  double r_deg = 0;         ///< rotation angle of E
  Vector6d components;      ///< translation (mm), theta*u (deg) of E
};
[[nodiscard]] PoseError pose_error(const Pose& T_est, const Pose& T_true);

/// Twist transform of a frame change (paper eq. 8): the twist in frame B of a rigid body whose
/// twist in frame A is v_A, where A_T_B maps B coordinates into A coordinates:
/// v_B = [R^T, -R^T [t]x; 0, R^T] v_A with (R, t) = A_T_B.
[[nodiscard]] Matrix6d twist_transform(const Pose& A_T_B);

}  // namespace usvs::core
