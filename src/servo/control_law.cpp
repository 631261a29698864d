#include "usvs/servo/control_law.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <stdexcept>

namespace usvs::servo {

Eigen::VectorXd control_law(const Eigen::MatrixXd& L_s, const Eigen::VectorXd& error, double lambda, double damping) {
  if (L_s.rows() == 0 || L_s.cols() == 0 || L_s.rows() != error.size())
    throw std::invalid_argument("control_law: the interaction matrix has no entries or does not match the error");
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(L_s, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double mu2 = damping * damping * sv(0) * sv(0);
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(sv.size());
  for (int i = 0; i < sv.size(); ++i)
    if (sv(i) > 1e-14 * sv(0)) inv(i) = sv(i) / (sv(i) * sv(i) + mu2);
  return -lambda * svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * error;
}

core::Vector6d limit_step(const core::Vector6d& v, double max_t, double max_r) {
  const double t = v.head<3>().norm(), r = v.tail<3>().norm();
  const double scale = std::min({1.0, t > max_t ? max_t / t : 1.0, r > max_r ? max_r / r : 1.0});
  return v * scale;
}

}  // namespace usvs::servo
