#pragma once
#include <Eigen/Core>

#include "usvs/core/pose.hpp"

namespace usvs::servo {

/// v = -lambda * pinv(L_s) * (s - s_star)   -- eq. (1). L_s has one row per feature (six or
/// more: least squares). With damping mu > 0 the pseudo-inverse is damped, 1/sigma becoming
/// sigma / (sigma^2 + (mu sigma_max)^2): a direction that the features barely see (sigma much
/// below mu sigma_max, e.g. the roll of a body of revolution) is not driven by noise.
/// The result has one entry per column of L_s: six for a twist, fewer for the coordinates of a
/// twist in a subspace (L_s N, with N a basis of that subspace; the twist is then N v).
/// Throws std::invalid_argument when L_s and the error disagree in size or L_s is empty.
[[nodiscard]] Eigen::VectorXd control_law(const Eigen::MatrixXd& L_s, const Eigen::VectorXd& error, double lambda,
                                         double damping = 0);

/// Scales the twist down so that one step moves at most max_t (mm) and turns at most max_r (rad).
[[nodiscard]] core::Vector6d limit_step(const core::Vector6d& v, double max_t, double max_r);

}  // namespace usvs::servo
