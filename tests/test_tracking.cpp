// Tracking a moving object: motions against their closed forms, and the controllers' known
// behaviour (docs/tracking.md) as properties of the simulated loop.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/tracking/tracking.hpp"

using namespace usvs;
using tracking::Controller;
using tracking::Motion;

namespace {

slicing::PlaneSlicer& spheres() {
  static slicing::PlaneSlicer s(io::load_mesh(USVS_SOURCE_DIR "/meshes/four_spheres.ply"));
  return s;
}
const core::Pose view = core::pose_from_vector((core::Vector6d() << 2, 3, 1, 10, 20, 30).finished());

double angle_deg(const core::Pose& T) { return Eigen::AngleAxisd(T.linear()).angle() * 180 / M_PI; }

}  // namespace

TEST(Motion, BreathingIsLujansModel) {
  const Motion m = Motion::parse("breathing:12,4,2,0,3,4,10");
  const Eigen::Vector3d u(0, 0.6, 0.8);
  for (double t : {0.0, 0.3, 1.0, 2.0, 3.1, 4.0, 6.5}) {
    const double c = std::cos(M_PI * t / 4), f = 1 - c * c * c * c;
    const core::Pose M = m.at(t);
    EXPECT_NEAR((M.translation() - 12 * f * u).norm(), 0, 1e-12) << t;
    EXPECT_NEAR(angle_deg(M), 10 * f, 1e-9) << t;
    if (f > 1e-6) EXPECT_NEAR(Eigen::AngleAxisd(M.linear()).axis().dot(u), 1, 1e-9);
  }
  EXPECT_TRUE(m.at(0).isApprox(core::Pose::Identity()));
  EXPECT_EQ(*m.period(), 4);
  // Default axis: the object's z.
  EXPECT_NEAR((Motion::parse("breathing:10,3,1").at(1.5).translation() - Eigen::Vector3d(0, 0, 10)).norm(), 0, 1e-12);
}

TEST(Motion, SineAndRamp) {
  EXPECT_NEAR((Motion::parse("sine:5,2,1,0,0").at(0.5).translation() - Eigen::Vector3d(5, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((Motion::parse("ramp:3,0,2,0").at(2).translation() - Eigen::Vector3d(0, 6, 0)).norm(), 0, 1e-12);
  EXPECT_FALSE(Motion::parse("ramp:3").period());
}

TEST(Motion, FileIsInterpolatedLinearlyAndBySlerp) {
  const std::string path = (std::filesystem::temp_directory_path() / "usvs_test_motion.csv").string();
  {
    std::ofstream f(path);
    f << "t,tx,ty,tz,rx,ry,rz\n0,0,0,0,0,0,0\n1,10,0,0,0,0,40\n3,10,20,0,0,0,40\n";
  }
  const Motion m = Motion::parse("file:" + path);
  const core::Pose a = m.at(0.25), b = m.at(2);
  EXPECT_NEAR((a.translation() - Eigen::Vector3d(2.5, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(angle_deg(a), 10, 1e-9);  // slerp: a quarter of the 40 degrees about z
  EXPECT_NEAR(Eigen::AngleAxisd(a.linear()).axis().z(), 1, 1e-12);
  EXPECT_NEAR((b.translation() - Eigen::Vector3d(10, 10, 0)).norm(), 0, 1e-12);
  EXPECT_EQ(m.end_time(), 3);
  std::filesystem::remove(path);
}

TEST(Motion, BadSpecsAreInputErrors) {
  for (const char* s : {"", "breathing", "breathing:10,4", "breathing:10,4,1.5", "breathing:10,0,1", "breathing:-1,4,1",
                        "breathing:10,4,1,0,0,0", "breathing:10,4,1,0,0,1,400", "breathing:10,4,1,nan,0,1", "sine:5",
                        "sine:5,2,x", "ramp:", "ramp:1e9", "ramp:1,2", "wobble:1,2", "file:", "file:/no/such/file.csv"})
    EXPECT_THROW((void)Motion::parse(s), core::InputError) << s;
}

// Independent of the closed form: the scalar loop e_k+1 = e_k - g e_k-d simulated just below
// and just above the limit.
TEST(Tracking, StableGainLimitOfTheDelayedLoop) {
  for (int d = 0; d <= 4; ++d) {
    const double g_max = tracking::stable_gain_limit(d);
    for (double scale : {0.98, 1.02}) {
      std::vector<double> e(d + 1, 1.0);
      for (int k = 0; k < 4000; ++k) e.push_back(e.back() - scale * g_max * e[e.size() - 1 - d]);
      const double tail = std::abs(e.back()) + std::abs(e[e.size() - 2]) + std::abs(e[e.size() - 3]);
      if (scale < 1) EXPECT_LT(tail, 1e-3) << d;
      else EXPECT_GT(tail, 1e3) << d;
    }
  }
}

// A constant velocity V: in the steady state the probe moves with the object, v = R^T V, so
// eq. 1 gives pinv(L_s)(s - s*) = -v / lambda: the probe lags by V / lambda along the motion,
// whatever the latency (docs/tracking.md). The motion-cancelling controller has no lag.
TEST(Tracking, RampLeavesTheProportionalLawItsLagAndTheKalmanNone) {
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 1, 0).normalized();
  const double V = 0.5, lambda = 4;
  const Motion m = Motion::parse("ramp:0.5,1,1,0");
  for (int d : {0, 1, 2}) {
    tracking::TrackOptions o;
    o.rate_hz = 20;
    o.latency_frames = d;
    o.gain = lambda;
    o.duration_s = 8;
    const auto p = tracking::track(spheres(), view, m, Controller::proportional, o);
    const tracking::Sample& s = p.series.back();
    const core::Vector6d v = s.v;
    const Eigen::Vector3d v_world = s.W_T_P.linear() * v.head<3>();
    EXPECT_NEAR((v_world - V * dir).norm(), 0, 1e-6 * V) << d;
    EXPECT_NEAR(v.tail<3>().norm(), 0, 1e-6) << d;
    // The lag, to first order in V / lambda (features curve over the sections' size, ~10 mm).
    const core::Pose O_T_P = s.W_T_O.inverse() * s.W_T_P;
    const Eigen::Vector3d lag = O_T_P.translation() - view.translation();
    EXPECT_NEAR(lag.norm(), V / lambda, 0.01 * V / lambda) << d;
    EXPECT_NEAR(lag.normalized().dot(-dir), 1, 1e-3) << d;
    EXPECT_NEAR(p.rms_t_mm, V / lambda, 0.01 * V / lambda) << d;
    EXPECT_EQ(p.lost_frames, 0);
    EXPECT_EQ(p.frames, 161);

    const auto k = tracking::track(spheres(), view, m, Controller::kalman, o);
    EXPECT_LT(k.max_t_mm, 1e-4 * V / lambda) << d;
    EXPECT_LT(k.max_r_deg, 1e-4) << d;
  }
}

// A breathing motion: the repetitive controller's error falls from each period to the next.
TEST(Tracking, RepetitiveErrorFallsPeriodByPeriod) {
  tracking::TrackOptions o;
  o.rate_hz = 25;
  o.latency_frames = 1;
  o.duration_s = 20;
  const auto r = tracking::track(spheres(), view, Motion::parse("breathing:15,4,1"), Controller::repetitive, o);
  ASSERT_EQ(r.period_rms_t_mm.size(), 5u);
  for (std::size_t p = 1; p < r.period_rms_t_mm.size(); ++p) EXPECT_LT(r.period_rms_t_mm[p], r.period_rms_t_mm[p - 1]) << p;
  EXPECT_LT(r.period_rms_t_mm.back(), 0.1 * r.period_rms_t_mm.front());
}

// The task of docs/tracking.md: breathing of 10-20 mm, 3-5 s, 20-30 Hz, one frame of latency.
TEST(Tracking, BreathingIsTrackedFarBetterThanByTheProportionalLaw) {
  struct Case {
    const char* motion;
    double rate;
  };
  for (const Case& c : {Case{"breathing:15,4,1", 25}, Case{"breathing:20,3,2,0,1,1,8", 20}, Case{"breathing:10,5,3,1,0,0", 30}}) {
    tracking::TrackOptions o;
    o.rate_hz = c.rate;
    o.duration_s = 16;
    const Motion m = Motion::parse(c.motion);
    const auto p = tracking::track(spheres(), view, m, Controller::proportional, o);
    for (Controller ctl : {Controller::kalman, Controller::repetitive}) {
      const auto r = tracking::track(spheres(), view, m, ctl, o);
      EXPECT_LT(r.rms_t_mm, 0.1 * p.rms_t_mm) << c.motion << ' ' << tracking::to_string(ctl);
      EXPECT_LT(r.rms_t_mm, 0.5) << c.motion << ' ' << tracking::to_string(ctl);
      EXPECT_EQ(r.lost_frames, 0);
    }
  }
}

// A body of revolution: its roll is unobservable, kept out of the control, and out of the error.
TEST(Tracking, EggModuloItsRoll) {
  const core::TriMesh egg = io::load_mesh(USVS_SOURCE_DIR "/meshes/egg.ply");
  slicing::PlaneSlicer slicer(egg);
  tracking::TrackOptions o;
  o.symmetry = registration::revolution_axis(egg);
  ASSERT_TRUE(o.symmetry);
  const core::Pose egg_view = core::pose_from_vector((core::Vector6d() << 3, 1, -1, 10, 15, 20).finished());
  const Motion m = Motion::parse("breathing:15,4,1,0,0,1,5");
  const auto p = tracking::track(slicer, egg_view, m, Controller::proportional, o);
  const auto k = tracking::track(slicer, egg_view, m, Controller::kalman, o);
  EXPECT_TRUE(k.modulo_roll);
  EXPECT_LT(k.rms_t_mm, 0.1 * p.rms_t_mm);
  EXPECT_LT(k.rms_t_mm, 0.5);
  EXPECT_EQ(k.lost_frames, 0);
}

// The closed form of the turn against registration's scan and golden-section search.
TEST(Tracking, PoseErrorModuloTurnMatchesTheSearch) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const servo::RevolutionAxis axis{Eigen::Vector3d(1, -2, 0.5), Eigen::Vector3d(1, 0.3, -0.2).normalized()};
  for (int i = 0; i < 20; ++i) {
    core::Vector6d a, b;
    for (int j = 0; j < 6; ++j) a(j) = 10 * u(g), b(j) = 40 * u(g);
    const core::Pose T = core::pose_from_vector(a), S = core::pose_from_vector(b);
    const core::PoseError x = tracking::pose_error_modulo_turn(T, S, axis);
    const core::PoseError y = registration::pose_error_modulo_roll(T, S, axis);
    EXPECT_NEAR(x.r_deg, y.r_deg, 1e-6);
    EXPECT_NEAR(x.t_mm, y.t_mm, 1e-5);
    EXPECT_LE(x.r_deg, core::pose_error(T, S).r_deg + 1e-12);
  }
}

// A motion faster than the probe follows takes the object out of the planes: every such image
// is counted, and the run goes on.
TEST(Tracking, LostViewsAreCountedNeverHidden) {
  tracking::TrackOptions o;
  o.gain = 1;
  o.duration_s = 4;
  const auto r = tracking::track(spheres(), view, Motion::parse("ramp:30,0,0,1"), Controller::proportional, o);
  EXPECT_GT(r.lost_frames, 0);
  EXPECT_EQ(r.frames, 101);
  EXPECT_EQ(int(r.series.size()), r.frames);
  int lost = 0;
  for (const auto& s : r.series) lost += s.lost;
  EXPECT_EQ(lost, r.lost_frames);
  EXPECT_GT(r.max_t_mm, 20.0);
}

TEST(Tracking, BadOptionsAreInputErrors) {
  const Motion m = Motion::parse("breathing:10,4,1");
  auto with = [](auto f) {
    tracking::TrackOptions o;
    f(o);
    return o;
  };
  const std::vector<tracking::TrackOptions> bad = {
      with([](auto& o) { o.rate_hz = 0; }),          with([](auto& o) { o.rate_hz = std::nan(""); }),
      with([](auto& o) { o.latency_frames = -1; }),  with([](auto& o) { o.duration_s = 0; }),
      with([](auto& o) { o.gain = -1; }),            with([](auto& o) { o.gain = 30; }),  // beyond 25 Hz * 1.0
      with([](auto& o) { o.duration_s = 3; }),       // not past the first period
      with([](auto& o) { o.learning_gain = 2; })};
  for (const auto& o : bad) EXPECT_THROW((void)tracking::track(spheres(), view, m, Controller::kalman, o), core::InputError);
  EXPECT_THROW((void)tracking::track(spheres(), core::pose_from_vector((core::Vector6d() << 0, 0, 500, 0, 0, 0).finished()), m,
                                     Controller::proportional, tracking::TrackOptions{}),
               core::InputError);
}
