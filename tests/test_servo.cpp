// Closed-loop servoing: reaching goals from random starts, and reporting failures honestly.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "usvs/core/shapes.hpp"
#include "usvs/phantoms/phantoms.hpp"
#include "usvs/servo/control_law.hpp"
#include "usvs/servo/servo_loop.hpp"

using namespace usvs;

namespace {

struct Trial {
  core::Pose goal, start;
};

// Goals at random orientations near the object's centre; starts within t_max mm and r_max
// degrees of them (uniform magnitude, random direction); only trials whose planes all cut.
std::vector<Trial> trials(slicing::PlaneSlicer& slicer, int n, double t_max, double r_max, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1), m(0, 1);
  std::vector<Trial> out;
  while (int(out.size()) < n) {
    core::Vector6d pg, d;
    pg << 2 * u(g), 2 * u(g), 2 * u(g), 180 * u(g), 180 * u(g), 180 * u(g);
    const Eigen::Vector3d dt = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * t_max * m(g);
    const Eigen::Vector3d dr = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * r_max * m(g);
    d << dt, dr;
    const core::Pose G = core::pose_from_vector(pg), S = G * core::pose_from_vector(d);
    features::View a, b;
    features::observe(slicer, features::ProbeKind::multi, G, a, false);
    features::observe(slicer, features::ProbeKind::multi, S, b, false);
    if (a.missing < 0 && b.missing < 0) out.push_back({G, S});
  }
  return out;
}

struct Tally {
  int n = 0, reached = 0, converged = 0, lied = 0, false_alarm = 0;
};

// reached: within 0.1 mm and 0.1 deg. lied: "converged" but not there. false_alarm: reported
// a feature alias although at the goal.
Tally run(slicing::PlaneSlicer& slicer, const std::vector<Trial>& ts, const servo::ServoOptions& opt) {
  Tally t;
  for (const auto& tr : ts) {
    const servo::Desired d = servo::desired_from_pose(slicer, opt.probe, tr.goal);
    const servo::ServoResult r = servo::servo(slicer, tr.start, d, opt);
    const core::PoseError e = core::pose_error(r.pose, tr.goal);
    const bool there = e.t_mm < 0.1 && e.r_deg < 0.1;
    ++t.n;
    t.reached += there;
    t.converged += r.status == servo::Status::converged;
    t.lied += r.status == servo::Status::converged && !(e.t_mm < 1e-3 && e.r_deg < 1e-3);
    t.false_alarm += r.status == servo::Status::feature_alias && e.t_mm < 1e-6 && e.r_deg < 1e-6;
  }
  return t;
}

}  // namespace

TEST(ControlLaw, IsMinusLambdaInverseForSquareMatrices) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Random(6, 6) + 3 * Eigen::MatrixXd::Identity(6, 6);
  const Eigen::VectorXd e = Eigen::VectorXd::Random(6);
  EXPECT_LT((servo::control_law(L, e, 0.8) + 0.8 * L.inverse() * e).norm(), 1e-10);
  // Least squares for more features than motions: the normal equations hold.
  Eigen::MatrixXd L12 = Eigen::MatrixXd::Random(12, 6);
  const Eigen::VectorXd e12 = Eigen::VectorXd::Random(12);
  const core::Vector6d v = servo::control_law(L12, e12, 1.0);
  EXPECT_LT((L12.transpose() * (L12 * v + e12)).norm(), 1e-10);
}

// In a subspace of the twists (basis N, 6 x 5: the roll of a body of revolution left out) the
// law solves for the five coordinates of the twist: the normal equations of L N hold, and the
// twist N v is orthogonal to the left-out direction.
TEST(ControlLaw, SolvesInASubspaceOfTheTwists) {
  const Eigen::MatrixXd L = Eigen::MatrixXd::Random(12, 6);
  const Eigen::VectorXd e = Eigen::VectorXd::Random(12);
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Eigen::MatrixXd(Eigen::VectorXd::Random(6).normalized()));
  const Eigen::MatrixXd Q = qr.householderQ();
  const Eigen::MatrixXd N = Q.rightCols(5);
  const Eigen::VectorXd v = servo::control_law(L * N, e, 1.0);
  ASSERT_EQ(v.size(), 5);
  EXPECT_LT(((L * N).transpose() * (L * N * v + e)).norm(), 1e-10);
  const core::Vector6d twist = N * v;
  EXPECT_LT(std::abs(Q.col(0).dot(twist)), 1e-12);
  EXPECT_THROW((void)servo::control_law(L, Eigen::VectorXd::Random(6), 1.0), std::invalid_argument);
}

TEST(ControlLaw, StepLimit) {
  core::Vector6d v;
  v << 30, 0, 40, 0, 0, 0.1;
  const core::Vector6d w = servo::limit_step(v, 5, 1);
  EXPECT_NEAR(w.head<3>().norm(), 5, 1e-12);
  EXPECT_NEAR((w / w.norm() - v / v.norm()).norm(), 0, 1e-12);  // same direction
}

// The multi-plane law reaches goals from starts up to 5 mm and 20 degrees away on an
// asymmetric object: the paper's law (full and simplified matrices) and the default strategy.
// Whatever the outcome, "converged" is never said of a wrong pose.
TEST(Servo, MultiPlaneReachesGoalsOnAsymmetricObject) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  const auto ts = trials(slicer, 40, 5, 20, 1);
  servo::ServoOptions paper;
  const Tally full = run(slicer, ts, paper);
  paper.matrix = servo::MatrixKind::simplified;
  const Tally simplified = run(slicer, ts, paper);
  servo::ServoOptions robust;
  robust.features = servo::FeatureChoice::extended;
  robust.restarts = 4;
  const Tally best = run(slicer, ts, robust);
  for (const Tally* t : {&full, &simplified, &best}) {
    EXPECT_EQ(t->lied, 0);
    EXPECT_EQ(t->false_alarm, 0);
  }
  EXPECT_GE(full.reached, 38) << "paper law, full matrix";        // measured 39/40
  EXPECT_GE(simplified.reached, 34) << "paper law, simplified";   // measured 38/40
  EXPECT_GE(best.reached, 39) << "extended features + restarts";  // measured 40/40
}

// The paper's Fig. 2 against Fig. 3 on its four-sphere object: the single-plane law drives its
// features to zero but often ends at another pose that shows the same section; the
// multi-plane law from the same starts reaches the goal.
TEST(Servo, SinglePlaneAmbiguityOnFourSpheres) {
  slicing::PlaneSlicer slicer(phantoms::four_spheres(16));
  const auto ts = trials(slicer, 30, 5, 20, 2);
  int matched_elsewhere = 0, multi_reached = 0;
  servo::ServoOptions single;
  single.probe = features::ProbeKind::single;
  servo::ServoOptions multi;
  multi.features = servo::FeatureChoice::extended;
  multi.restarts = 4;
  for (const auto& tr : ts) {
    const servo::ServoResult s = servo::servo(slicer, tr.start, servo::desired_from_pose(slicer, single.probe, tr.goal), single);
    const core::PoseError es = core::pose_error(s.pose, tr.goal);
    matched_elsewhere += s.feature_error < 1e-6 && es.t_mm > 0.5;
    const servo::ServoResult m = servo::servo(slicer, tr.start, servo::desired_from_pose(slicer, multi.probe, tr.goal), multi);
    const core::PoseError em = core::pose_error(m.pose, tr.goal);
    multi_reached += em.t_mm < 0.1 && em.r_deg < 0.1;
  }
  EXPECT_GE(matched_elsewhere, 8) << "single-plane feature matches away from the goal";  // measured 19/30
  EXPECT_GE(multi_reached, 27) << "multi-plane law reaching the goal";  // measured 29/30
}

// On the four-sphere object the paper's six features have false matches; they are reported as
// such, never as success.
TEST(Servo, FeatureAliasesAreReported) {
  slicing::PlaneSlicer slicer(phantoms::four_spheres(16));
  const auto ts = trials(slicer, 40, 5, 20, 3);
  const Tally t = run(slicer, ts, servo::ServoOptions{});
  EXPECT_EQ(t.lied, 0);
  EXPECT_EQ(t.false_alarm, 0);
  EXPECT_LT(t.converged, t.n) << "expected some false matches or failures of the paper's law here";
}

// From far (25 mm, 90 deg), the paper's law mostly fails on the four spheres; the search
// restarts of the CLI's default find the goal, and never report a wrong pose as converged.
// The single-plane probe takes the same options (its search ranks by its own features).
TEST(Servo, SearchRestartsReachGoalsFromFar) {
  slicing::PlaneSlicer slicer(phantoms::four_spheres(16));
  const auto ts = trials(slicer, 20, 25, 90, 4);
  const Tally paper = run(slicer, ts, servo::ServoOptions{});
  servo::ServoOptions search;
  search.features = servo::FeatureChoice::extended;
  search.restarts = 64;
  search.search_samples = 1000;
  const Tally best = run(slicer, ts, search);
  EXPECT_EQ(best.lied, 0);
  EXPECT_LE(paper.reached, 12) << "the paper's law from far";  // measured 5/20
  EXPECT_GE(best.reached, 19) << "extended features + search restarts";  // measured 20/20
  servo::ServoOptions single = search;
  single.probe = features::ProbeKind::single;
  single.features = servo::FeatureChoice::paper;
  single.restarts = 2;
  const servo::ServoResult r = servo::servo(slicer, ts[0].start, servo::desired_from_pose(slicer, single.probe, ts[0].goal), single);
  EXPECT_GE(r.iterations, 1);
}

// A body of revolution cannot fix its roll: the status says so and names a rotation about
// the object's axis (x of the egg), seen in the probe frame.
TEST(Servo, BodyOfRevolutionRollIsUnobservable) {
  slicing::PlaneSlicer slicer(phantoms::egg(24));
  const core::Pose goal = core::pose_from_vector((core::Vector6d() << 1, 0.5, -0.5, 30, 40, 20).finished());
  const core::Pose start = goal * core::pose_from_vector((core::Vector6d() << 1, -1, 0.5, 5, -5, 5).finished());
  servo::ServoOptions opt;
  opt.features = servo::FeatureChoice::extended;
  // Without the axis the loop also drives the roll, which the facets make barely observable:
  // it never claims convergence (the invariants or the singular values give the roll away).
  const servo::ServoResult r = servo::servo(slicer, start, servo::desired_from_pose(slicer, opt.probe, goal), opt);
  EXPECT_TRUE(r.status == servo::Status::unobservable || r.status == servo::Status::feature_alias) << servo::to_string(r.status);
  EXPECT_LT(r.singular_values(5), 1e-2 * r.singular_values(0));
  // Given the axis, the roll is left alone and named; the other five motions converge, and
  // the status says that the pose is known up to the roll (never converged).
  opt.symmetry = servo::RevolutionAxis{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  opt.invariant_tolerance = 1e-4;  // turned about its axis, the faceted egg's sections change by about 1e-5
  const servo::ServoResult q = servo::servo(slicer, start, servo::desired_from_pose(slicer, opt.probe, goal), opt);
  EXPECT_EQ(q.status, servo::Status::unobservable) << servo::to_string(q.status);
  EXPECT_NE(q.unobservable.find("rotation about the object's axis"), std::string::npos) << q.unobservable;
  // The remaining pose error is (mostly) a turn about the egg's axis.
  const core::Pose E = r.pose.inverse() * goal;
  const Eigen::AngleAxisd aa(E.linear());
  const Eigen::Vector3d axis_in_probe = r.pose.linear().transpose() * Eigen::Vector3d::UnitX();
  if (aa.angle() > 1e-3) {
    EXPECT_GT(std::abs(aa.axis().dot(axis_in_probe)), 0.99);
  }
}

TEST(Servo, RejectsADesiredViewThatMisses) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 12));
  const core::Pose far = core::pose_from_vector((core::Vector6d() << 500, 0, 0, 0, 0, 0).finished());
  EXPECT_THROW((void)servo::servo(slicer, core::Pose::Identity(), servo::desired_from_pose(slicer, features::ProbeKind::multi, far),
                                  servo::ServoOptions{}),
               std::invalid_argument);
}

// With every plane clipped by a field of view (the virtual probe and the goal see through the
// same one), the loop still reaches the goal: a rectangle and a fan that cut all three sections.
TEST(Servo, ConvergesWithFieldOfView) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  const core::Pose goal = core::Pose::Identity();
  const core::Pose start = core::pose_from_vector((core::Vector6d() << 2, 1.5, -1.5, 8, -6, 10).finished());
  for (const char* spec : {"rect:-10,10,-30,6", "fan:0,-30,25,22,42"}) {
    servo::ServoOptions opt;
    opt.features = servo::FeatureChoice::extended;
    opt.restarts = 8;
    opt.fov.fill(features::parse_fov(spec));
    const servo::Desired d = servo::desired_from_pose(slicer, opt.probe, goal, opt.fov);
    ASSERT_LT(d.view.missing, 0);
    for (const auto& p : d.view.planes) ASSERT_TRUE(p.region.clipped && !p.whole_image()) << spec;
    const servo::ServoResult r = servo::servo(slicer, start, d, opt);
    EXPECT_EQ(r.status, servo::Status::converged) << spec;
    const core::PoseError e = core::pose_error(r.pose, goal);
    EXPECT_LT(e.t_mm, 1e-4) << spec;
    EXPECT_LT(e.r_deg, 1e-4) << spec;
  }
}
