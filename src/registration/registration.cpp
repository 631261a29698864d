#include "usvs/registration/registration.hpp"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>

namespace usvs::registration {

servo::Desired desired_from_sections(features::ProbeKind kind, std::vector<core::Section> sections,
                                     const features::ProbeFov& fov) {
  servo::Desired d;
  features::observe_sections(kind, std::move(sections), d.view, fov);
  return d;
}

RegistrationResult register_vvs(slicing::PlaneSlicer& preop, const servo::Desired& intraop, const core::Pose& init,
                                const servo::ServoOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  RegistrationResult r;
  r.servo = servo::servo(preop, init, intraop, options);
  r.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<Eigen::Vector3d> contour_points_in_probe(const std::vector<core::Section>& sections, double spacing_mm) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const core::Pose P_T_i = features::probe_T_plane(int(i));
    for (const auto& l : sections[i].loops) {
      double carry = 0;  // arc length since the last point
      for (std::size_t k = 0; k < l.points.size(); ++k) {
        const Eigen::Vector2d a = l.points[k], b = l.points[(k + 1) % l.points.size()];
        const double len = (b - a).norm();
        for (double s = spacing_mm - carry; s < len; s += spacing_mm) {
          const Eigen::Vector2d p = a + (b - a) * (s / len);
          out.push_back(P_T_i * Eigen::Vector3d(p.x(), p.y(), 0));
        }
        carry = std::fmod(carry + len, spacing_mm);
      }
    }
  }
  return out;
}

std::optional<Axis> revolution_axis(const core::TriMesh& m, double rel_tol) {
  // Volume integrals over the tetrahedra (0, a, b, c) of the closed surface.
  double V = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& [i, j, k] : m.faces) {
    const Eigen::Vector3d &a = m.vertices[i], &b = m.vertices[j], &c = m.vertices[k];
    const double d = a.dot(b.cross(c));
    const Eigen::Vector3d s = a + b + c;
    V += d / 6;
    first += d / 24 * s;
    second += d / 120 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  const Eigen::Vector3d centre = first / V;
  const Eigen::Matrix3d C = second - V * centre * centre.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d l = es.eigenvalues();  // ascending
  if (l(1) - l(0) < rel_tol * l(2) && l(2) - l(1) > rel_tol * l(2)) return Axis{centre, es.eigenvectors().col(2)};
  if (l(2) - l(1) < rel_tol * l(2) && l(1) - l(0) > rel_tol * l(2)) return Axis{centre, es.eigenvectors().col(0)};
  return std::nullopt;
}

core::PoseError pose_error_modulo_roll(const core::Pose& T_est, const core::Pose& T_true, const Axis& axis, double* roll_deg) {
  auto turned = [&](double th) {
    core::Pose S = core::Pose::Identity();
    S.linear() = Eigen::AngleAxisd(th, axis.direction).toRotationMatrix();
    S.translation() = axis.centre - S.linear() * axis.centre;
    return core::pose_error(T_est, S * T_true);
  };
  // A coarse scan of the turn, then golden-section refinement of the rotation error.
  double best = 0, best_r = 1e300;
  for (int i = 0; i < 720; ++i) {
    const double th = -M_PI + i * M_PI / 360;
    const double r = turned(th).r_deg;
    if (r < best_r) best_r = r, best = th;
  }
  double lo = best - M_PI / 360, hi = best + M_PI / 360;
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    if (turned(x1).r_deg < turned(x2).r_deg) hi = x2;
    else lo = x1;
  }
  const double th = (lo + hi) / 2;
  if (roll_deg) *roll_deg = th * 180 / M_PI;
  return turned(th);
}

}  // namespace usvs::registration
