// The ICP baseline: PCL's point-to-point and point-to-plane ICP recover a known probe pose
// from the three orthogonal sections of a blob; the batched-query loop gives PCL's result;
// far starts terminate and say how they ended; bad input throws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "usvs/core/shapes.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/registration/icp.hpp"
#include "usvs/slicing/plane_slicer.hpp"

using namespace usvs;
using core::Pose;
using Eigen::Vector3d;
using registration::IcpOptions;
using registration::IcpResult;
using registration::IcpStop;
using registration::IcpTarget;

namespace {

Pose pose(double tx, double ty, double tz, double rx_deg, double ry_deg, double rz_deg) {
  core::Vector6d v;
  v << tx, ty, tz, rx_deg, ry_deg, rz_deg;
  return core::pose_from_vector(v);
}

// The contour points the probe sees at O_T_P, in the probe frame: each plane's loop vertices
// (x, y) mapped by p_P = P_T_i (x, y, 0).
std::vector<Vector3d> contour_points(slicing::PlaneSlicer& slicer, const Pose& O_T_P) {
  std::vector<Vector3d> points;
  for (int i = 0; i < 3; ++i) {
    const Pose P_T_i = features::probe_T_plane(i);
    const core::Section section = slicer.slice(O_T_P * P_T_i);
    EXPECT_FALSE(section.empty()) << "plane " << i << " misses the blob";
    for (const auto& loop : section.loops)
      for (const auto& xy : loop.points) points.push_back(P_T_i * Vector3d(xy.x(), xy.y(), 0));
  }
  return points;
}

double max_abs_diff(const Pose& a, const Pose& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

// For RecordProperty (the XML report): three significant digits, small numbers included.
std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

class IcpBlob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    mesh_ = new core::TriMesh(core::blob(15, 0.3, 24));
    target_ = new IcpTarget(*mesh_, 0.25);
    slicing::PlaneSlicer slicer(*mesh_);
    source_ = new std::vector<Vector3d>(contour_points(slicer, T_true()));
  }
  static void TearDownTestSuite() {
    delete source_;
    delete target_;
    delete mesh_;
  }
  static Pose T_true() { return pose(2.0, -1.5, 1.0, 20, -35, 50); }
  // About 2 mm and 5 degrees, in the probe frame.
  static Pose near_start() { return T_true() * pose(1.2, -1.2, 1.0, 3, -3, 2.5); }
  // About 20 mm and 60 degrees.
  static Pose far_start() { return T_true() * pose(12, -10, 12, 35, -30, 35); }

  static IcpResult run(bool point_to_plane, bool batched, const Pose& init) {
    IcpOptions o;
    o.point_to_plane = point_to_plane;
    o.batched_queries = batched;
    return target_->register_points(*source_, init, o);
  }

  static core::TriMesh* mesh_;
  static IcpTarget* target_;
  static std::vector<Vector3d>* source_;
};
core::TriMesh* IcpBlob::mesh_ = nullptr;
IcpTarget* IcpBlob::target_ = nullptr;
std::vector<Vector3d>* IcpBlob::source_ = nullptr;

TEST_F(IcpBlob, SamplesAboutOnePointPerSpacingSquared) {
  const double expected = mesh_->surface_area() / (0.25 * 0.25);
  EXPECT_NEAR(double(target_->size()), expected, 0.01 * expected);
  EXPECT_GT(target_->prepare_ms(), 0.0);
  EXPECT_GT(source_->size(), 200u);
  RecordProperty("target_points", int(target_->size()));
  RecordProperty("source_points", int(source_->size()));
  RecordProperty("prepare_ms", num(target_->prepare_ms()));
  // Deterministic: the same mesh and spacing give the same samples, hence the same result.
  const IcpTarget again(*mesh_, 0.25);
  EXPECT_EQ(again.size(), target_->size());
  IcpOptions o;
  const IcpResult a = target_->register_points(*source_, near_start(), o);
  const IcpResult b = again.register_points(*source_, near_start(), o);
  EXPECT_EQ(max_abs_diff(a.T, b.T), 0.0);
}

TEST_F(IcpBlob, RecoversASmallOffsetBothWays) {
  const auto before = core::pose_error(near_start(), T_true());
  EXPECT_GT(before.t_mm, 1.5);
  EXPECT_GT(before.r_deg, 4.0);
  for (bool point_to_plane : {false, true}) {
    SCOPED_TRACE(point_to_plane ? "point-to-plane" : "point-to-point");
    const IcpResult r = run(point_to_plane, false, near_start());
    const auto e = core::pose_error(r.T, T_true());
    EXPECT_LT(e.t_mm, 0.05);
    if (point_to_plane) {
      EXPECT_LT(e.r_deg, 0.05);
    } else {
      // Point-to-point matches each contour point to the nearest *sample*, and on this
      // nearly round blob a rotation about its centre barely changes the sections: the
      // sampled objective is rugged along that rotation, and ICP stops (by its transform
      // criterion) at a local minimum some tenths of a degree away, 0.68 deg here. Denser
      // samples shrink it only slowly (0.42 deg at 0.1 mm, 0.23 deg at 0.07 mm spacing).
      EXPECT_LT(e.r_deg, 1.0);
      EXPECT_LT(e.r_deg, before.r_deg / 5);
    }
    EXPECT_TRUE(r.converged) << registration::stop_name(r.stop);
    EXPECT_GT(r.iterations, 1);
    EXPECT_LT(r.iterations, 100);
    EXPECT_EQ(r.correspondences, int(source_->size()));
    // Mean squared distance to the nearest sample, about spacing^2 / pi for points on the
    // surface (the nearest-neighbour distance of samples of density 1 / spacing^2).
    EXPECT_LT(r.fitness, 1.5 * 0.25 * 0.25 / std::numbers::pi);
    EXPECT_GT(r.time_ms, 0.0);
    // The rotation stays a rotation.
    EXPECT_NEAR((r.T.linear().transpose() * r.T.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
    const std::string name = point_to_plane ? "plane" : "point";
    RecordProperty(name + "_t_mm", num(e.t_mm));
    RecordProperty(name + "_r_deg", num(e.r_deg));
    RecordProperty(name + "_iterations", r.iterations);
    RecordProperty(name + "_stop", registration::stop_name(r.stop));
    RecordProperty(name + "_fitness", num(r.fitness));
  }
}

TEST_F(IcpBlob, BatchedQueriesGivePclsResult) {
  for (bool far : {false, true})
    for (bool point_to_plane : {false, true}) {
      const std::string name = std::string(point_to_plane ? "plane" : "point") + (far ? "_far" : "_near");
      SCOPED_TRACE(name);
      const Pose init = far ? far_start() : near_start();
      const IcpResult pcl = run(point_to_plane, false, init);
      const IcpResult own = run(point_to_plane, true, init);
      const double diff = max_abs_diff(pcl.T, own.T);
      EXPECT_LT(diff, 1e-6);
      EXPECT_EQ(pcl.iterations, own.iterations);
      EXPECT_EQ(pcl.stop, own.stop);
      EXPECT_EQ(pcl.converged, own.converged);
      EXPECT_EQ(pcl.correspondences, own.correspondences);
      EXPECT_NEAR(pcl.fitness, own.fitness, 1e-9 + 1e-6 * pcl.fitness);
      RecordProperty(name + "_max_diff", num(diff));
    }
}

TEST_F(IcpBlob, TimesPclAgainstBatched) {
  // Median of several runs of each variant from the near start (reported, and sanity-checked).
  for (bool point_to_plane : {false, true})
    for (bool batched : {false, true}) {
      std::vector<double> ms;
      int iterations = 0;
      for (int k = 0; k < 7; ++k) {
        const IcpResult r = run(point_to_plane, batched, near_start());
        ms.push_back(r.time_ms);
        iterations = r.iterations;
      }
      std::sort(ms.begin(), ms.end());
      EXPECT_GT(ms[3], 0.0);
      EXPECT_LT(ms[3], 5000.0);
      const std::string name = std::string(point_to_plane ? "plane" : "point") + (batched ? "_batched" : "_pcl");
      RecordProperty(name + "_median_ms", num(ms[3]));
      RecordProperty(name + "_iterations", iterations);
    }
}

TEST_F(IcpBlob, FarStartTerminatesAndReports) {
  const auto before = core::pose_error(far_start(), T_true());
  EXPECT_GT(before.t_mm, 18.0);
  EXPECT_GT(before.r_deg, 55.0);
  for (bool point_to_plane : {false, true})
    for (bool batched : {false, true}) {
      SCOPED_TRACE(std::string(point_to_plane ? "point-to-plane" : "point-to-point") + (batched ? ", batched" : ""));
      const IcpResult r = run(point_to_plane, batched, far_start());
      EXPECT_GE(r.iterations, 0);
      EXPECT_LE(r.iterations, 100);
      EXPECT_GT(r.time_ms, 0.0);
      EXPECT_EQ(r.converged, r.stop == IcpStop::transform || r.stop == IcpStop::mse);
      if (r.stop != IcpStop::numerical_failure) {
        EXPECT_TRUE(r.T.matrix().allFinite());
        EXPECT_GE(r.fitness, 0.0);
      }
      if (!batched) {
        const auto e = core::pose_error(r.T, T_true());
        const std::string name = std::string("far_") + (point_to_plane ? "plane" : "point");
        RecordProperty(name + "_t_mm", num(e.t_mm));
        RecordProperty(name + "_r_deg", num(e.r_deg));
        RecordProperty(name + "_stop", registration::stop_name(r.stop));
        RecordProperty(name + "_iterations", r.iterations);
      }
    }
}

TEST_F(IcpBlob, NoPairsInRangeIsReportedNotHidden) {
  // 200 mm away: no target point within max_correspondence_mm of any source point.
  const Pose init = pose(200, 0, 0, 0, 0, 0) * T_true();
  for (bool point_to_plane : {false, true})
    for (bool batched : {false, true}) {
      IcpOptions o;
      o.point_to_plane = point_to_plane;
      o.batched_queries = batched;
      const IcpResult r = target_->register_points(*source_, init, o);
      EXPECT_EQ(r.stop, IcpStop::too_few_correspondences);
      EXPECT_FALSE(r.converged);
      EXPECT_EQ(r.iterations, 0);
      EXPECT_LT(max_abs_diff(r.T, init), 1e-9);  // the start, unchanged
      EXPECT_GT(r.fitness, 100.0 * 100.0);
    }
}

TEST_F(IcpBlob, MaxIterationsIsNotConvergence) {
  IcpOptions o;
  o.max_iterations = 2;
  for (bool batched : {false, true}) {
    o.batched_queries = batched;
    const IcpResult r = target_->register_points(*source_, near_start(), o);
    EXPECT_EQ(r.iterations, 2);
    EXPECT_EQ(r.stop, IcpStop::max_iterations);
    EXPECT_FALSE(r.converged);
  }
}

TEST(Icp, BadInputThrows) {
  const core::TriMesh mesh = core::blob(15, 0.3, 8);
  EXPECT_THROW(IcpTarget(mesh, 0.0), std::invalid_argument);
  EXPECT_THROW(IcpTarget(mesh, -1.0), std::invalid_argument);
  EXPECT_THROW(IcpTarget(mesh, 1e-4), std::invalid_argument);  // > 2e7 points
  EXPECT_THROW(IcpTarget(core::TriMesh{}, 1.0), std::invalid_argument);
  core::TriMesh broken = mesh;
  broken.faces[0][1] = int(broken.vertices.size());
  EXPECT_THROW(IcpTarget(broken, 1.0), std::invalid_argument);

  const IcpTarget target(mesh, 1.0);
  const std::vector<Vector3d> two = {Vector3d(1, 0, 0), Vector3d(0, 1, 0)};
  const std::vector<Vector3d> three = {Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(0, 0, 1)};
  EXPECT_THROW((void)target.register_points(two, Pose::Identity(), {}), std::invalid_argument);
  std::vector<Vector3d> with_nan = three;
  with_nan[1].y() = std::nan("");
  EXPECT_THROW((void)target.register_points(with_nan, Pose::Identity(), {}), std::invalid_argument);
  IcpOptions o;
  o.max_iterations = 0;
  EXPECT_THROW((void)target.register_points(three, Pose::Identity(), o), std::invalid_argument);
  o = {};
  o.max_correspondence_mm = 0;
  EXPECT_THROW((void)target.register_points(three, Pose::Identity(), o), std::invalid_argument);
}

}  // namespace
