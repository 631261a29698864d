#include "usvs/servo/servo_loop.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "usvs/servo/control_law.hpp"

namespace usvs::servo {

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::feature_alias: return "feature_alias";
    case Status::unobservable: return "unobservable";
    case Status::max_iterations: return "max_iterations";
    case Status::stagnated: return "stagnated";
    case Status::lost_section: return "lost_section";
    case Status::singular_matrix: return "singular_matrix";
  }
  return "?";
}

Desired desired_from_pose(slicing::PlaneSlicer& slicer, features::ProbeKind kind, const core::Pose& goal,
                          const features::ProbeFov& fov) {
  Desired d;
  features::observe(slicer, kind, goal, d.view, true, fov);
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
  struct Inv {
    double polar, anisotropy, skew, skew_b;
  };
  auto invariants = [](const moments::Moments& M) {
    const auto& mu = M.mu;
    const double a = M.area(), a2 = a * a, a52 = a2 * std::sqrt(a);
    return Inv{(mu[2][0] + mu[0][2]) / a2, std::hypot(mu[2][0] - mu[0][2], 2 * mu[1][1]) / a2,
               std::hypot(mu[3][0] + mu[1][2], mu[2][1] + mu[0][3]) / a52,
               std::hypot(mu[3][0] - 3 * mu[1][2], 3 * mu[2][1] - mu[0][3]) / a52};
  };
  for (std::size_t i = 0; i < v.planes.size(); ++i) {
    const auto& p = v.planes[i].features;
    const auto& q = goal.planes[i].features;
    const Inv ip = invariants(v.planes[i].moments), iq = invariants(goal.planes[i].moments);
    const std::string n = std::to_string(i);
    const double size = std::sqrt(q.area);
    out.push_back({"area" + n, p.area, q.area, std::abs(p.area - q.area) / q.area});
    out.push_back({"polar" + n, ip.polar, iq.polar, std::abs(ip.polar - iq.polar)});
    out.push_back({"anisotropy" + n, ip.anisotropy, iq.anisotropy, std::abs(ip.anisotropy - iq.anisotropy)});
    out.push_back({"skew" + n, ip.skew, iq.skew, std::abs(ip.skew - iq.skew)});
    out.push_back({"skew_b" + n, ip.skew_b, iq.skew_b, std::abs(ip.skew_b - iq.skew_b)});
    if (!is_used(int(i), features::Feature::xg)) out.push_back({"xg" + n, p.xg, q.xg, std::abs(p.xg - q.xg) / size});
    if (!is_used(int(i), features::Feature::yg)) out.push_back({"yg" + n, p.yg, q.yg, std::abs(p.yg - q.yg) / size});
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.deviation > b.deviation; });
  return out;
}
}  // namespace

Eigen::MatrixXd complement_of_roll(const core::Pose& T, const RevolutionAxis& axis) {
  const Eigen::Vector3d c = T.inverse() * axis.centre, a = T.linear().transpose() * axis.direction.normalized();
  core::Vector6d roll;
  roll << c.cross(a), a;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Eigen::MatrixXd(roll.normalized()));
  return Eigen::MatrixXd(qr.householderQ()).rightCols(5);
}

namespace {

// One run of eq. (1) with one feature set from T, appending to r.history (the paper's features
// are recorded whatever the set). Leaves T at the last pose where every plane cut the object
// and v observed there; `v_at_T`: v already holds the view at T (a previous phase's end).
Status run_phase(slicing::PlaneSlicer& slicer, core::Pose& T, const Desired& desired, const features::FeatureSet& set,
                 const features::FeatureSet& paper, const ServoOptions& opt, int phase, ServoResult& r, features::View& v,
                 bool v_at_T = false) {
  const Eigen::VectorXd s_star = features::feature_vector(desired.view, set);
  const Eigen::VectorXd p_star = features::feature_vector(desired.view, paper);
  const double max_t = opt.max_step_mm > 0 ? opt.max_step_mm : 0.1 * slicer.bbox_diagonal();
  const double max_r = opt.max_step_deg * M_PI / 180.0;
  core::Pose T_prev = T;
  core::Vector6d step = core::Vector6d::Zero();
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0, best_k = 0;; ++k, ++r.iterations) {
    if (k > 0 || !v_at_T) features::observe(slicer, opt.probe, T, v, true, opt.fov);
    // A step that loses a section is halved from the previous pose (at most 10 times).
    for (int h = 0; v.missing >= 0 && k > 0 && h < 10; ++h) {
      step *= 0.5;
      T = T_prev * core::exp_se3(step);
      features::observe(slicer, opt.probe, T, v, true, opt.fov);
    }
    if (v.missing >= 0) {
      T = T_prev;
      if (k > 0) features::observe(slicer, opt.probe, T, v, true, opt.fov);
      return Status::lost_section;
    }
    const Eigen::VectorXd e = features::feature_error(set, features::feature_vector(v, set), s_star);
    const double en = e.norm();
    if (opt.keep_history) {
      const Eigen::VectorXd p = features::feature_vector(v, paper);
      const Eigen::VectorXd pe = features::feature_error(paper, p, p_star);
      r.history.push_back({r.iterations, phase, p, pe, pe.norm(), T});
    }
    r.feature_error = en;
    if (en < opt.tolerance) return Status::converged;
    if (r.iterations >= opt.max_iterations) return Status::max_iterations;
    if (en < 0.5 * best) {
      best = en;
      best_k = k;
    } else if (k - best_k > opt.stagnation_window) {
      // Data that no pose matches exactly (features from images): a small residual is a match.
      return en < opt.residual_tolerance ? Status::converged : Status::stagnated;
    }
    const Eigen::MatrixXd L = opt.matrix == MatrixKind::full ? features::interaction_full(v, set)
                                                             : features::interaction_simplified(v, set);
    if (!L.allFinite()) return Status::singular_matrix;
    if (opt.symmetry) {
      // Eq. (1) in the five coordinates of the twists without the roll, mapped back: v = N v_N.
      const Eigen::MatrixXd N = complement_of_roll(T, *opt.symmetry);
      const Eigen::VectorXd v_N = control_law(L * N, e, opt.gain, opt.damping);
      step = limit_step(N * v_N, max_t, max_r);
    } else {
      step = limit_step(control_law(L, e, opt.gain, opt.damping), max_t, max_r);
    }
    // What is left of the error lies where the features barely see (the damped directions).
    if (step.head<3>().norm() + step.tail<3>().norm() * slicer.bbox_diagonal() < opt.step_tolerance * slicer.bbox_diagonal())
      return Status::converged;
    T_prev = T;
    T = T * core::exp_se3(step);  // T <- T exp(dt v), in the probe's own frame
  }
}

// One attempt from T0: the extended set first when chosen, then the paper's six. With a field
// of view the extended set is kept to the end: the paper's six features of clipped regions can
// be far from independent (docs/field-of-view.md, "Registration"), and six features fitted
// exactly to image data would follow their noise along the weak directions.
ServoResult attempt(slicing::PlaneSlicer& slicer, const core::Pose& T0, const Desired& desired, const ServoOptions& opt) {
  const features::FeatureSet paper = features::paper_features(opt.probe);
  const bool paper_last = final_features(opt).size() == paper.size();
  ServoResult r;
  features::View v;
  core::Pose T = T0;
  if (opt.features == FeatureChoice::extended) {
    r.status = run_phase(slicer, T, desired, features::extended_features(), paper, opt, 0, r, v);
    if (r.status != Status::lost_section && r.status != Status::max_iterations && paper_last)
      r.status = run_phase(slicer, T, desired, paper, paper, opt, 1, r, v, true);
  } else {
    r.status = run_phase(slicer, T, desired, paper, paper, opt, 0, r, v);
  }
  r.pose = T;
  if (v.missing < 0) {
    r.invariants = check_invariants(v, desired.view, paper);
    if (r.status == Status::converged && r.invariants.front().deviation > opt.invariant_tolerance)
      r.status = Status::feature_alias;
    // Observability at the result: singular values of the full matrix of all features used
    // (without the known roll, when there is one).
    const features::FeatureSet used = opt.features == FeatureChoice::extended ? features::extended_features() : paper;
    const Eigen::MatrixXd L = features::interaction_full(v, used);
    const Eigen::MatrixXd N = opt.symmetry ? complement_of_roll(r.pose, *opt.symmetry) : Eigen::MatrixXd::Identity(6, 6);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(L * N);
    r.singular_values = svd.singularValues();
    const int last = int(r.singular_values.size()) - 1;
    r.condition_number = r.singular_values(last) > 0 ? r.singular_values(0) / r.singular_values(last)
                                                     : std::numeric_limits<double>::infinity();
    if (opt.symmetry) r.unobservable = "rotation about the object's axis of revolution";

    // Whether a motion is unobservable is judged in consistent units (the raw singular values
    // mix mm and rad): every row a length (alpha rows times the plane's sqrt(area)), rotations
    // in mm at the sections' size ell (the root of their mean area: a turn of 1/ell rad), so
    // that a unit twist of any kind moves the sections' edges by about a millimetre.
    double size = 0;
    for (const auto& p : v.planes) size += p.features.area / double(v.planes.size());
    size = std::sqrt(size);
    Eigen::VectorXd row_scale = Eigen::VectorXd::Ones(L.rows());
    for (std::size_t i = 0; i < used.size(); ++i)
      if (used[i].feature == features::Feature::alpha) row_scale(Eigen::Index(i)) = std::sqrt(v.planes[used[i].plane].features.area);
    core::Vector6d col_scale;
    col_scale << 1, 1, 1, 1 / size, 1 / size, 1 / size;
    Eigen::MatrixXd N_s = col_scale.cwiseInverse().asDiagonal() * N;  // the same twists in scaled coordinates
    N_s = Eigen::HouseholderQR<Eigen::MatrixXd>(N_s).householderQ() * Eigen::MatrixXd::Identity(N_s.rows(), N_s.cols());
    const Eigen::JacobiSVD<Eigen::MatrixXd> scaled(row_scale.asDiagonal() * L * col_scale.asDiagonal() * N_s, Eigen::ComputeFullV);
    const Eigen::VectorXd sv = scaled.singularValues();
    if (!(sv(last) > opt.observability * sv(0))) {
      r.unobservable = describe_motion(col_scale.asDiagonal() * (N_s * scaled.matrixV().col(last)));
      // Converged, or stalled on the motion the features do not see, with all invariants matching.
      const bool match = r.invariants.front().deviation <= opt.invariant_tolerance;
      if (r.status == Status::converged || (r.status == Status::stagnated && match)) r.status = Status::unobservable;
    }
    // A plane whose field of view lies inside the object sees no edge: its rows are zero
    // (docs/field-of-view.md); said whether or not the other planes make up for it.
    if (v.whole_image >= 0)
      r.unobservable += std::string(r.unobservable.empty() ? "" : "; ") + "plane " + features::plane_name(v.whole_image) +
                        " sees no object edge (the object covers its field of view)";
  }
  return r;
}

// Converged first, then the smallest largest invariant deviation.
bool better(const ServoResult& a, const ServoResult& b) {
  auto rank = [](const ServoResult& r) { return r.status == Status::converged ? 0 : r.status == Status::unobservable ? 1 : 2; };
  if (rank(a) != rank(b)) return rank(a) < rank(b);
  const double da = a.invariants.empty() ? 1e300 : a.invariants.front().deviation;
  const double db = b.invariants.empty() ? 1e300 : b.invariants.front().deviation;
  return da < db;
}

// The starts of the restarts. Without a search: restart k of n moved at random about T0 by up
// to k/n of restart_mm and restart_deg on each axis (near starts first). With one: of
// search_samples poses drawn about T0 within search_mm and search_deg (those where a plane
// misses the object left out), the best by the error of the extended features (the single
// plane's features for that probe; angles weighted by the section's size, so that all rows
// are lengths), skipping any within a tenth of the ranges of one already taken.
std::vector<core::Pose> restart_poses(slicing::PlaneSlicer& slicer, const core::Pose& T0, const Desired& desired,
                                      const ServoOptions& opt) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-1, 1), m(0, 1);
  std::vector<core::Pose> out;
  if (opt.restarts <= 0) return out;
  if (opt.search_samples <= 0) {
    for (int i = 0; i < opt.restarts; ++i) {
      core::Vector6d d;
      const double reach = double(i + 1) / opt.restarts;
      for (int j = 0; j < 6; ++j) d(j) = reach * u(rng) * (j < 3 ? opt.restart_mm : opt.restart_deg * M_PI / 180.0);
      out.push_back(T0 * core::exp_se3(d));
    }
    return out;
  }
  const features::FeatureSet set =
      opt.probe == features::ProbeKind::multi ? features::extended_features() : features::paper_features(opt.probe);
  const Eigen::VectorXd s_star = features::feature_vector(desired.view, set);
  Eigen::VectorXd w(set.size());
  for (std::size_t i = 0; i < set.size(); ++i)
    w(Eigen::Index(i)) = set[i].feature == features::Feature::alpha ? std::sqrt(desired.view.planes[set[i].plane].features.area) : 1.0;
  std::vector<std::pair<double, core::Pose>> ranked;
  features::View v;
  auto unit = [&] { Eigen::Vector3d x; do x = Eigen::Vector3d(u(rng), u(rng), u(rng)); while (x.squaredNorm() > 1 || x.squaredNorm() < 1e-6); return x.normalized(); };
  for (int i = 0; i < opt.search_samples; ++i) {
    core::Pose T = T0;
    T.translation() += T0.linear() * (unit() * opt.search_mm * m(rng));
    T.linear() = T0.linear() * Eigen::AngleAxisd(opt.search_deg * M_PI / 180 * m(rng), unit()).toRotationMatrix();
    features::observe(slicer, opt.probe, T, v, false, opt.fov);
    if (v.missing >= 0) continue;
    const Eigen::VectorXd e = features::feature_error(set, features::feature_vector(v, set), s_star);
    ranked.emplace_back(e.cwiseProduct(w).norm(), T);
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0; i < ranked.size() && int(out.size()) < opt.restarts; ++i) {
    const bool near = std::any_of(out.begin(), out.end(), [&](const core::Pose& S) {
      const core::PoseError e = core::pose_error(ranked[i].second, S);
      return e.t_mm < 0.1 * opt.search_mm && e.r_deg < 0.1 * opt.search_deg;
    });
    if (!near) out.push_back(ranked[i].second);
  }
  return out;
}
}  // namespace

ServoResult servo(slicing::PlaneSlicer& slicer, const core::Pose& T0, const Desired& desired, const ServoOptions& opt) {
  if (opt.features == FeatureChoice::extended && opt.probe != features::ProbeKind::multi)
    throw std::invalid_argument("the extended feature set needs the multi-plane probe");
  if (opt.matrix == MatrixKind::simplified && opt.probe != features::ProbeKind::multi)
    throw std::invalid_argument("the simplified matrix is defined for the multi-plane probe");
  if (opt.matrix == MatrixKind::simplified && opt.features == FeatureChoice::extended)
    throw std::invalid_argument("the extended features need the full matrix (the simplified one has no rows for the areas)");
  if (int(desired.view.planes.size()) != features::num_planes(opt.probe) || desired.view.missing >= 0)
    throw std::invalid_argument("the desired view does not match the probe or misses the object");

  const auto t_start = std::chrono::steady_clock::now();
  ServoResult res = attempt(slicer, T0, desired, opt);
  int total = res.iterations;
  const std::vector<core::Pose> starts =
      res.status == Status::converged ? std::vector<core::Pose>{} : restart_poses(slicer, T0, desired, opt);
  for (std::size_t i = 0; i < starts.size() && res.status != Status::converged; ++i) {
    ServoResult r = attempt(slicer, starts[i], desired, opt);
    total += r.iterations;
    r.restarts = int(i) + 1;
    if (better(r, res)) res = std::move(r);
  }
  // A body of revolution: everything the data show matched, but the roll is not among it.
  if (opt.symmetry && res.status == Status::converged) res.status = Status::unobservable;
  res.iterations = total;
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  res.ms_per_iteration = ms / std::max(1, total);
  return res;
}

features::FeatureSet final_features(const ServoOptions& opt) {
  const bool with_fov = std::any_of(opt.fov.begin(), opt.fov.end(), [](const features::FieldOfView& w) { return !w.none(); });
  return opt.features == FeatureChoice::extended && with_fov ? features::extended_features() : features::paper_features(opt.probe);
}

}  // namespace usvs::servo
