#pragma once
#include <Eigen/Core>

#include "usvs/core/pose.hpp"

namespace usvs::servo {

/// v = -lambda * pinv(L_s) * (s - s_star)   -- eq. (1). L_s has one row per feature (six or
/// more: least squares); singular values below rcond * the largest are dropped.
[[nodiscard]] core::Vector6d control_law(const Eigen::MatrixXd& L_s, const Eigen::VectorXd& error, double lambda,
                                         double rcond = 1e-10);

/// Scales the twist down so that one step moves at most max_t (mm) and turns at most max_r (rad).
[[nodiscard]] core::Vector6d limit_step(const core::Vector6d& v, double max_t, double max_r);

}  // namespace usvs::servo
