// The pose uncertainty that a contour mismatch implies (docs/registration.md, "The fit measure").
#include <Eigen/SVD>
#include <cmath>

#include "usvs/registration/registration.hpp"

namespace usvs::registration {

PoseUncertainty pose_uncertainty(const features::View& at_T_reg, const core::Pose& T_reg, const std::vector<core::Section>& intraop,
                                 const std::array<double, 3>& sigma_mm, const features::FeatureSet& set, const features::ProbeFov& fov,
                                 const std::optional<Axis>& symmetry) {
  PoseUncertainty u;
  const int planes = int(at_T_reg.planes.size());
  if (planes == 0 || int(intraop.size()) < planes) return u;
  // Pose change per feature change: N (L N)^+, L the interaction matrix at T_reg and N the
  // twists it is asked about (all, or those orthogonal to the roll of a body of revolution).
  // Weakly observable motions are kept: contour errors move the pose most along them.
  const Eigen::MatrixXd L = features::interaction_full(at_T_reg, set);
  const Eigen::MatrixXd N = symmetry ? servo::complement_of_roll(T_reg, *symmetry) : Eigen::MatrixXd::Identity(6, 6);
  if (!L.allFinite()) return u;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(L * N, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues();
  if (sv.size() == 0 || !(sv(0) > 0)) return u;
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(sv.size());
  for (int k = 0; k < sv.size(); ++k)
    if (sv(k) > 1e-12 * sv(0)) inv(k) = 1 / sv(k);  // numerically null only
  const Eigen::MatrixXd L_pinv = N * svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();

  std::vector<core::Section> moved(intraop.begin(), intraop.begin() + planes);
  features::View view;
  double t2 = 0, r2 = 0;
  for (int i = 0; i < planes; ++i) {
    if (!(sigma_mm[std::size_t(i)] > 0)) continue;
    // Columns: the pose change per mm of normal displacement of one contour vertex, scaled by
    // 1 / sqrt(its share w of the contour's length P). The largest pose change over
    // displacement fields of RMS sigma along the contour (sum w d^2 <= sigma^2 P) is then
    // sigma sqrt(P) times the largest singular value of these columns (eq.: d = W^-1/2 e).
    std::vector<Eigen::VectorXd> cols;
    double perimeter = 0;
    const double h = 1e-4;  // mm: a central difference of moments, exact to O(h^2)
    for (std::size_t l = 0; l < intraop[std::size_t(i)].loops.size(); ++l) {
      const auto& pts = intraop[std::size_t(i)].loops[l].points;
      const std::size_t n = pts.size();
      if (n < 3) continue;
      for (std::size_t k = 0; k < n; ++k) {
        const Eigen::Vector2d& prev = pts[(k + n - 1) % n];
        const Eigen::Vector2d& next = pts[(k + 1) % n];
        const double w = 0.5 * ((pts[k] - prev).norm() + (next - pts[k]).norm());
        const Eigen::Vector2d t = next - prev;
        if (!(w > 0) || !(t.norm() > 0)) continue;
        const Eigen::Vector2d normal = Eigen::Vector2d(t.y(), -t.x()).normalized();
        perimeter += w;
        Eigen::Vector2d& p = moved[std::size_t(i)].loops[l].points[k];
        p = pts[k] + h * normal;
        features::observe_sections(at_T_reg.kind, moved, view, fov);
        const Eigen::VectorXd s_plus = features::feature_vector(view, set);
        p = pts[k] - h * normal;
        features::observe_sections(at_T_reg.kind, moved, view, fov);
        const Eigen::VectorXd s_minus = features::feature_vector(view, set);
        p = pts[k];
        const Eigen::VectorXd ds = features::feature_error(set, s_plus, s_minus) / (2 * h);
        if (ds.allFinite()) cols.push_back(L_pinv * ds / std::sqrt(w));
      }
    }
    if (cols.empty()) continue;
    Eigen::MatrixXd A(6, Eigen::Index(cols.size()));
    for (std::size_t c = 0; c < cols.size(); ++c) A.col(Eigen::Index(c)) = cols[c];
    const double scale = sigma_mm[std::size_t(i)] * std::sqrt(perimeter);
    const double t = scale * Eigen::JacobiSVD<Eigen::MatrixXd>(A.topRows(3)).singularValues()(0);
    const double r = scale * Eigen::JacobiSVD<Eigen::MatrixXd>(A.bottomRows(3)).singularValues()(0);
    t2 += t * t, r2 += r * r;  // the planes' contours err independently
  }
  u.t_mm = std::sqrt(t2);
  u.r_deg = std::sqrt(r2) * 180 / M_PI;
  return u;
}

}  // namespace usvs::registration
