#include "usvs/servo/servo_loop.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "usvs/servo/control_law.hpp"

namespace usvs::servo {

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::feature_alias: return "feature_alias";
    case Status::max_iterations: return "max_iterations";
    case Status::stagnated: return "stagnated";
    case Status::lost_section: return "lost_section";
    case Status::singular_matrix: return "singular_matrix";
  }
  return "?";
}

Desired desired_from_pose(slicing::PlaneSlicer& slicer, features::ProbeKind kind, const core::Pose& goal) {
  Desired d;
  features::observe(slicer, kind, goal, d.view);
  return d;
}

std::string describe_motion(const core::Vector6d& twist) {
  const double t = twist.head<3>().norm(), r = twist.tail<3>().norm();
  const bool rot = r >= t;
  const Eigen::Vector3d a = (rot ? twist.tail<3>() : twist.head<3>()).normalized();
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s (%.2f, %.2f, %.2f) in the probe frame", rot ? "rotation about" : "translation along",
                a.x(), a.y(), a.z());
  return buf;
}

namespace {
// The quantities of every plane that the feature set leaves out, compared with the desired view.
std::vector<InvariantCheck> check_invariants(const features::View& v, const features::View& goal,
                                             const features::FeatureSet& used) {
  std::vector<InvariantCheck> out;
  auto is_used = [&](int plane, features::Feature f) {
    return std::any_of(used.begin(), used.end(), [&](const auto& r) { return r.plane == plane && r.feature == f; });
  };
  for (std::size_t i = 0; i < v.planes.size(); ++i) {
    const auto& p = v.planes[i].features;
    const auto& q = goal.planes[i].features;
    const std::string n = std::to_string(i);
    const double size = std::sqrt(q.area);
    out.push_back({"area" + n, p.area, q.area, std::abs(p.area - q.area) / q.area});
    out.push_back({"phi1_" + n, p.phi1, q.phi1, std::abs(p.phi1 - q.phi1)});
    if (std::isfinite(q.phi2) && std::isfinite(p.phi2))
      out.push_back({"phi2_" + n, p.phi2, q.phi2, std::abs(p.phi2 - q.phi2) / std::max(1.0, std::abs(q.phi2))});
    if (!is_used(int(i), features::Feature::xg)) out.push_back({"xg" + n, p.xg, q.xg, std::abs(p.xg - q.xg) / size});
    if (!is_used(int(i), features::Feature::yg)) out.push_back({"yg" + n, p.yg, q.yg, std::abs(p.yg - q.yg) / size});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.deviation > b.deviation; });
  return out;
}
}  // namespace

ServoResult servo(slicing::PlaneSlicer& slicer, const core::Pose& T0, const Desired& desired, const ServoOptions& opt) {
  if (opt.features == FeatureChoice::extended && opt.probe != features::ProbeKind::multi)
    throw std::invalid_argument("the extended feature set needs the multi-plane probe");
  if (opt.matrix == MatrixKind::simplified && opt.probe != features::ProbeKind::multi)
    throw std::invalid_argument("the simplified matrix is defined for the multi-plane probe");
  if (int(desired.view.planes.size()) != features::num_planes(opt.probe) || desired.view.missing >= 0)
    throw std::invalid_argument("the desired view does not match the probe or misses the object");

  const features::FeatureSet paper = features::paper_features(opt.probe);
  const features::FeatureSet set = opt.features == FeatureChoice::extended ? features::extended_features() : paper;
  const Eigen::VectorXd s_star = features::feature_vector(desired.view, set);
  const double max_t = opt.max_step_mm > 0 ? opt.max_step_mm : 0.1 * slicer.bbox_diagonal();
  const double max_r = opt.max_step_deg * M_PI / 180.0;

  ServoResult res;
  features::View v;
  core::Pose T = T0, T_prev = T0;
  core::Vector6d step = core::Vector6d::Zero();
  double best = std::numeric_limits<double>::infinity();
  int best_k = 0;
  const auto t_start = std::chrono::steady_clock::now();
  int k = 0;
  for (;; ++k) {
    features::observe(slicer, opt.probe, T, v);
    // A step that loses a section is halved from the previous pose (at most 10 times).
    for (int h = 0; v.missing >= 0 && k > 0 && h < 10; ++h) {
      step *= 0.5;
      T = T_prev * core::exp_se3(step);
      features::observe(slicer, opt.probe, T, v);
    }
    if (v.missing >= 0) {
      res.status = Status::lost_section;
      if (k > 0) T = T_prev;
      break;
    }
    const Eigen::VectorXd s = features::feature_vector(v, set);
    const Eigen::VectorXd e = features::feature_error(set, s, s_star);
    const double en = e.norm();
    if (opt.keep_history) res.history.push_back({k, s, e, en, T});
    res.feature_error = en;
    if (en < opt.tolerance) {
      res.status = Status::converged;
      break;
    }
    if (k >= opt.max_iterations) {
      res.status = Status::max_iterations;
      break;
    }
    if (en < 0.5 * best) {
      best = en;
      best_k = k;
    } else if (k - best_k > opt.stagnation_window) {
      res.status = Status::stagnated;
      break;
    }
    const Eigen::MatrixXd L = opt.matrix == MatrixKind::full ? features::interaction_full(v, set)
                                                             : features::interaction_simplified(v, set);
    if (!L.allFinite()) {
      res.status = Status::singular_matrix;
      break;
    }
    const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(L).singularValues();
    if (sv(5) < 1e-9 * sv(0)) {
      res.status = Status::singular_matrix;
      break;
    }
    step = limit_step(control_law(L, e, opt.gain), max_t, max_r);
    T_prev = T;
    T = T * core::exp_se3(step);  // T <- T exp(dt v), in the probe's own frame
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  res.iterations = k;
  res.ms_per_iteration = ms / std::max(1, k + 1);
  res.pose = T;

  if (v.missing < 0) {
    res.invariants = check_invariants(v, desired.view, set);
    if (res.status == Status::converged && !res.invariants.empty() && res.invariants.front().deviation > opt.invariant_tolerance)
      res.status = Status::feature_alias;
    // Observability at the result: singular values of the paper's full matrix.
    const Eigen::MatrixXd L = features::interaction_full(v, paper);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(L, Eigen::ComputeFullV);
    res.singular_values = svd.singularValues();
    const double smin = res.singular_values(5), smax = res.singular_values(0);
    res.condition_number = smin > 0 ? smax / smin : std::numeric_limits<double>::infinity();
    if (!(smin > 1e-3 * smax)) res.unobservable = describe_motion(svd.matrixV().col(5));
  }
  return res;
}

}  // namespace usvs::servo
