#include "usvs/core/pose.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "usvs/core/errors.hpp"

namespace usvs::core {

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

Pose exp_se3(const Vector6d& twist) {
  const Eigen::Vector3d v = twist.head<3>(), w = twist.tail<3>();
  const double th = w.norm();
  const Eigen::Matrix3d W = hat(w);
  double a, b;  // V = I + a W + b W^2
  if (th < 1e-6) {
    a = 0.5 - th * th / 24.0;
    b = 1.0 / 6.0 - th * th / 120.0;
  } else {
    a = (1.0 - std::cos(th)) / (th * th);
    b = (th - std::sin(th)) / (th * th * th);
  }
  Pose T = Pose::Identity();
  T.linear() = th < 1e-12 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() + W)
                          : Eigen::AngleAxisd(th, w / th).toRotationMatrix();
  T.translation() = (Eigen::Matrix3d::Identity() + a * W + b * W * W) * v;
  return T;
}

Vector6d log_se3(const Pose& T) {
  const Eigen::AngleAxisd aa(T.linear());
  const double th = aa.angle();
  const Eigen::Vector3d w = aa.axis() * th;
  const Eigen::Matrix3d W = hat(w);
  // V^-1 = I - W/2 + c W^2, c = (1 - th sin th / (2 (1 - cos th))) / th^2
  const double c = th < 1e-6 ? 1.0 / 12.0 + th * th / 720.0
                             : (1.0 - th * std::sin(th) / (2.0 * (1.0 - std::cos(th)))) / (th * th);
  Vector6d xi;
  xi.head<3>() = (Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W) * T.translation();
  xi.tail<3>() = w;
  return xi;
}

Pose pose_from_vector(const Vector6d& p) {
  const Eigen::Vector3d r = p.tail<3>() * (M_PI / 180.0);
  const double th = r.norm();
  Pose T = Pose::Identity();
  if (th > 0) T.linear() = Eigen::AngleAxisd(th, r / th).toRotationMatrix();
  T.translation() = p.head<3>();
  return T;
}

Vector6d pose_to_vector(const Pose& T) {
  const Eigen::AngleAxisd aa(T.linear());
  Vector6d p;
  p.head<3>() = T.translation();
  p.tail<3>() = aa.axis() * aa.angle() * (180.0 / M_PI);
  return p;
}

Pose pose_from_matrix(const Eigen::Matrix4d& M) {
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if (!M.allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
      R.determinant() < 0 || (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    throw InputError("pose matrix is not a rigid transform (rotation not orthonormal or last row not 0 0 0 1)");
  Pose T = Pose::Identity();
  // Re-orthonormalise so that round-off in a printed matrix does not leak into the pose.
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

namespace {
std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
  std::string s = text;
  for (char& c : s)
    if (c == ',' || c == ';' || c == '[' || c == ']' || c == '\n' || c == '\t' || c == '\r') c = ' ';
  std::istringstream in(s);
  std::vector<double> out;
  std::string tok;
  while (in >> tok) {
    std::size_t used = 0;
    double x;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      throw InputError("pose " + what + ": '" + tok + "' is not a number");
    }
    if (used != tok.size()) throw InputError("pose " + what + ": '" + tok + "' is not a number");
    if (!std::isfinite(x)) throw InputError("pose " + what + ": '" + tok + "' is not finite");
    // Range: translations and angles beyond 1e6 (mm, degrees) are not poses of a probe.
    if (std::abs(x) > 1e6) throw InputError("pose " + what + ": '" + tok + "' is out of range (|x| > 1e6)");
    out.push_back(x);
  }
  return out;
}
}  // namespace

Pose parse_pose(const std::string& text) {
  std::string body = text, what = "'" + text + "'";
  std::error_code ec;
  const bool exists = std::filesystem::exists(text, ec);
  if (text.find_first_of("0123456789") == std::string::npos || exists) {
    // A file: a regular one, and small (a pose is 16 numbers at most), so that /dev/zero or a
    // FIFO is refused instead of read without end.
    if (!exists) throw InputError("pose '" + text + "': neither six numbers nor a readable file");
    if (!std::filesystem::is_regular_file(text, ec)) throw InputError("pose '" + text + "': not a regular file");
    constexpr std::uintmax_t kMaxPoseFile = 64 * 1024;
    if (std::filesystem::file_size(text, ec) > kMaxPoseFile) throw InputError("pose file '" + text + "': larger than 64 KiB");
    std::ifstream f(text);
    if (!f) throw InputError("pose '" + text + "': cannot open the file");
    std::stringstream ss;
    ss << f.rdbuf();
    body = ss.str();
    what = "file '" + text + "'";
  }
  const std::vector<double> v = parse_numbers(body, what);
  if (v.size() == 6) return pose_from_vector(Vector6d(v.data()));
  if (v.size() == 16) {
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = v[i];
    try {
      return pose_from_matrix(M);
    } catch (const InputError& e) {
      throw InputError("pose " + what + ": " + e.what());
    }
  }
  throw InputError("pose " + what + ": expected 6 numbers (tx,ty,tz mm, rx,ry,rz deg) or 16 (4x4 matrix), got " +
                   std::to_string(v.size()));
}

PoseError pose_error(const Pose& T_est, const Pose& T_true) {
  const Pose E = T_est.inverse() * T_true;
  PoseError err;
  err.components = pose_to_vector(E);
  err.t_mm = E.translation().norm();
  err.r_deg = err.components.tail<3>().norm();
  return err;
}

Matrix6d twist_transform(const Pose& A_T_B) {
  const Eigen::Matrix3d Rt = A_T_B.linear().transpose();
  Matrix6d W = Matrix6d::Zero();
  W.topLeftCorner<3, 3>() = Rt;
  W.topRightCorner<3, 3>() = -Rt * hat(A_T_B.translation());
  W.bottomRightCorner<3, 3>() = Rt;
  return W;
}

}  // namespace usvs::core
