// SE(3) maps, pose parsing and the twist transform against finite differences.
#include <gtest/gtest.h>

#include <random>

#include "usvs/core/errors.hpp"
#include "usvs/core/pose.hpp"

using namespace usvs::core;

namespace {
Vector6d random_twist(std::mt19937& g, double scale) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vector6d v;
  for (int i = 0; i < 6; ++i) v(i) = scale * u(g);
  return v;
}
}  // namespace

TEST(Pose, ExpLogRoundTrip) {
  std::mt19937 g(1);
  for (int i = 0; i < 200; ++i) {
    const Vector6d xi = random_twist(g, i < 100 ? 1.0 : 1e-7);
    EXPECT_LT((log_se3(exp_se3(xi)) - xi).norm(), 1e-10 * std::max(1.0, xi.norm())) << i;
  }
}

TEST(Pose, ExpIsTheFlowOfTheTwist) {
  // d/dt exp(t xi) at t = 0 is xi: translation velocity v, rotation velocity w.
  const Vector6d xi = (Vector6d() << 1, -2, 0.5, 0.3, -0.1, 0.2).finished();
  const double h = 1e-6;
  const Pose T = exp_se3(h * xi);
  EXPECT_NEAR((T.translation() / h - xi.head<3>()).norm(), 0, 1e-5);
  const Eigen::AngleAxisd aa(T.linear());
  EXPECT_NEAR((aa.axis() * aa.angle() / h - xi.tail<3>()).norm(), 0, 1e-6);
}

TEST(Pose, VectorFormIsDegreesThetaU) {
  const Pose T = pose_from_vector((Vector6d() << 1, 2, 3, 0, 0, 90).finished());
  EXPECT_NEAR((T * Eigen::Vector3d::UnitX() - Eigen::Vector3d(1, 3, 3)).norm(), 0, 1e-12);
  const Vector6d p = (Vector6d() << -13.25, -1.5, 14.2, -11.5, -6.3, 9.7).finished();
  EXPECT_LT((pose_to_vector(pose_from_vector(p)) - p).norm(), 1e-12);
}

TEST(Pose, ParsesSixNumbersAndMatrices) {
  const Pose a = parse_pose("1,2,3,10,-20,30");
  const Pose b = parse_pose("1 2 3 10 -20 30");
  EXPECT_TRUE(a.isApprox(b));
  const Eigen::Matrix4d M = a.matrix();
  std::string s;
  for (int i = 0; i < 16; ++i) s += std::to_string(M(i / 4, i % 4)) + (i < 15 ? "," : "");
  EXPECT_LT((parse_pose(s).matrix() - M).norm(), 1e-5);
}

TEST(Pose, RejectsBadPoses) {
  EXPECT_THROW((void)parse_pose("1,2,3"), InputError);
  EXPECT_THROW((void)parse_pose("1,2,3,4,5,nan"), InputError);
  EXPECT_THROW((void)parse_pose("1,2,3,4,5,x"), InputError);
  EXPECT_THROW((void)parse_pose("1,2,3,4,5,6,7"), InputError);
  EXPECT_THROW((void)parse_pose("2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1"), InputError);  // not rigid
  EXPECT_THROW((void)parse_pose("no/such/pose/file.txt"), InputError);
}

TEST(Pose, ErrorOfIdenticalPosesIsZeroAndComponentsMatch) {
  const Pose T = pose_from_vector((Vector6d() << 1, 2, 3, 10, -20, 30).finished());
  EXPECT_NEAR(pose_error(T, T).t_mm, 0, 1e-12);
  const Pose D = pose_from_vector((Vector6d() << 0.5, 0, 0, 0, 0, 2).finished());
  const PoseError e = pose_error(T, T * D);
  EXPECT_NEAR(e.t_mm, 0.5, 1e-12);
  EXPECT_NEAR(e.r_deg, 2, 1e-10);
  EXPECT_NEAR(e.components(5), 2, 1e-10);
}

TEST(Pose, TwistTransformMatchesFiniteDifferences) {
  // A frame B rigidly attached to A at A_T_B: moving A by exp(h v_A) moves B by exp(h v_B).
  std::mt19937 g(7);
  const Pose A_T_B = exp_se3(random_twist(g, 2.0));
  const Vector6d vA = random_twist(g, 1.0);
  const double h = 1e-7;
  const Pose B_moved = A_T_B.inverse() * exp_se3(h * vA) * A_T_B;
  const Vector6d vB_fd = log_se3(B_moved) / h;
  EXPECT_LT((twist_transform(A_T_B) * vA - vB_fd).norm(), 1e-6);
}
