// Registration: ideal data (a mesh sliced at a known pose) from large initial errors, images
// segmented from a volume, and the helpers that judge the result.
#include <gtest/gtest.h>

#include <random>

#include "usvs/core/shapes.hpp"
#include "usvs/imaging/probe_images.hpp"
#include "usvs/phantoms/phantoms.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

using namespace usvs;

namespace {
core::Pose pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  return core::pose_from_vector((core::Vector6d() << tx, ty, tz, rx, ry, rz).finished());
}

std::vector<core::Section> sections(slicing::PlaneSlicer& s, const core::Pose& P) {
  std::vector<core::Section> out(3);
  for (int i = 0; i < 3; ++i) s.slice(P * features::probe_T_plane(i), out[i]);
  return out;
}
}  // namespace

// The paper's object in two frames: intraoperative = the mesh as it is, preoperative = the same
// mesh moved by M. For each of Table I's initial errors E a real probe pose is drawn (fixed
// seed) whose planes cut the object both at the truth and at the start truth E^-1; from there
// the registration ends within 0.05 mm and 0.05 degrees, or says that it did not.
TEST(Registration, IdealDataFromTableOneErrors) {
  const core::TriMesh intra_mesh = phantoms::four_spheres(16);
  core::TriMesh pre_mesh = intra_mesh;
  const core::Pose M = pose(12, -7, 30, 20, -35, 50);
  core::transform(pre_mesh, M.linear(), M.translation());
  slicing::PlaneSlicer intra(intra_mesh), pre(pre_mesh);
  const double E[5][6] = {{-13.25, -1.5, 14.2, -11.5, -6.3, 9.7},   {-20.5, 22.6, 20.5, 8.0, 12.0, 10.3},
                          {-13.47, 12.6, 13.5, -11.5, -12.0, 9.7},  {4.7, 13.2, -2.5, 89.4, 1.4, 1.2},
                          {-6.5, 20.8, -14.5, 75.6, -1.0, 38.4}};
  servo::ServoOptions opt;
  opt.features = servo::FeatureChoice::extended;
  opt.restarts = 16;
  std::mt19937 g(2010);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0, reached = 0;
  for (const auto& e : E) {
    const core::Pose Ek = pose(e[0], e[1], e[2], e[3], e[4], e[5]);
    core::Pose P_intra;  // the real probe, intraoperative frame
    bool found = false;
    for (int tries = 0; tries < 20000 && !found; ++tries) {
      P_intra = pose(3 * u(g), 3 * u(g), 3 * u(g), 180 * u(g), 180 * u(g), 180 * u(g));
      P_intra.translation() += P_intra.linear() * (-0.5 * (Ek.linear().transpose() * Ek.translation()));
      features::View a, b;
      features::observe(intra, features::ProbeKind::multi, P_intra, a, false);
      features::observe(intra, features::ProbeKind::multi, P_intra * Ek.inverse(), b, false);
      found = a.missing < 0 && b.missing < 0;
    }
    if (!found) continue;  // the error moves the planes off so small an object (pose 2: 37 mm)
    ++feasible;
    const core::Pose truth = M * P_intra, init = truth * Ek.inverse();
    const servo::Desired d = registration::desired_from_sections(features::ProbeKind::multi, sections(intra, P_intra));
    const registration::RegistrationResult r = registration::register_vvs(pre, d, init, opt);
    const core::PoseError err = core::pose_error(r.servo.pose, truth);
    const bool there = err.t_mm < 0.05 && err.r_deg < 0.05;
    reached += there;
    // Whatever the outcome, success is said only of the right pose, and a miss is not success.
    EXPECT_EQ(r.servo.status == servo::Status::converged, there)
        << "initial error " << core::pose_error(init, truth).t_mm << " mm, " << core::pose_error(init, truth).r_deg
        << " deg: ended " << servo::to_string(r.servo.status) << ", " << err.t_mm << " mm, " << err.r_deg << " deg";
  }
  EXPECT_GE(feasible, 3);  // measured: 3 of the 5 (the others move the planes off the object)
  EXPECT_GE(reached, 2);   // measured: 3 of those 3 (with damping 1e-3, pose 1 ended as an honest feature_alias)
}

// Random ideal cases on an asymmetric blob, starts up to 22 mm and 90 degrees away (only those
// that cut the object with all three planes).
TEST(Registration, IdealDataFromLargeRandomErrors) {
  const core::TriMesh mesh = core::blob(15, 0.3, 24);
  slicing::PlaneSlicer s(mesh);
  std::mt19937 g(4);
  std::uniform_real_distribution<double> u(-1, 1), m(0, 1);
  servo::ServoOptions opt;
  opt.features = servo::FeatureChoice::extended;
  opt.restarts = 16;
  int tried = 0, reached = 0, false_success = 0;
  while (tried < 25) {
    const core::Pose truth = pose(2 * u(g), 2 * u(g), 2 * u(g), 180 * u(g), 180 * u(g), 180 * u(g));
    const Eigen::Vector3d dt = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * 22 * m(g);
    const Eigen::Vector3d dr = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * 90 * m(g);
    const core::Pose init = truth * pose(dt.x(), dt.y(), dt.z(), dr.x(), dr.y(), dr.z());
    features::View v;
    features::observe(s, features::ProbeKind::multi, init, v, false);
    if (v.missing >= 0) continue;
    ++tried;
    const auto r = registration::register_vvs(s, registration::desired_from_sections(features::ProbeKind::multi, sections(s, truth)), init, opt);
    const core::PoseError e = core::pose_error(r.servo.pose, truth);
    reached += e.t_mm < 0.05 && e.r_deg < 0.05;
    false_success += r.servo.status == servo::Status::converged && !(e.t_mm < 1e-3);
  }
  EXPECT_EQ(false_success, 0);
  EXPECT_GE(reached, 23) << "of 25";
}

// Intraoperative images sliced from a CT-like volume of the egg in another frame and
// segmented; preoperative mesh segmented from another CT-like volume. Within 1 mm and 2
// degrees once the egg's unobservable roll is factored out.
TEST(Registration, ImagesFromAVolumeInAnotherFrame) {
  const core::Pose B = pose(3, -2, 1.5, 4, -6, 12), C = pose(-2.5, 1.5, -1, -8, 5, -10);
  const core::Volume intra = phantoms::egg_volume(phantoms::Modality::ct, B, 7);
  const core::Volume pre = phantoms::egg_volume(phantoms::Modality::ct, C, 8);
  const double iso = phantoms::egg_volume_iso(phantoms::Modality::ct);
  const core::TriMesh mesh = segmentation::volume_to_mesh(pre, iso, false, 1.0);
  const auto axis = registration::revolution_axis(mesh);
  ASSERT_TRUE(axis.has_value());
  slicing::PlaneSlicer s(mesh);

  const core::Pose Q = pose(2, -1, 1, 30, 40, 20);  // the probe in the egg's frame
  imaging::SliceGeometry g;
  g.pixel_mm = 0.5;
  imaging::SegmentOptions seg;
  seg.iso = iso;
  std::vector<core::Section> secs(3);
  for (int i = 0; i < 3; ++i)
    secs[i] = imaging::segment(imaging::slice_volume(intra, B * Q * features::probe_T_plane(i), g, -100), seg);
  const core::Pose truth = C * Q, init = truth * pose(6, -4, 3, 10, -12, 8).inverse();
  servo::ServoOptions opt;
  opt.features = servo::FeatureChoice::extended;
  opt.restarts = 16;
  opt.invariant_tolerance = 0.1;
  opt.residual_tolerance = 0.05;
  opt.symmetry = axis;
  const auto r = registration::register_vvs(s, registration::desired_from_sections(features::ProbeKind::multi, secs), init, opt);
  EXPECT_EQ(r.servo.status, servo::Status::unobservable) << servo::to_string(r.servo.status);  // the egg's roll
  const core::PoseError e = registration::pose_error_modulo_roll(r.servo.pose, truth, *axis);
  EXPECT_LT(e.t_mm, 1.0);
  EXPECT_LT(e.r_deg, 2.0);
}

TEST(Registration, RevolutionAxisOfTheEggIsItsLongAxis) {
  const auto a = registration::revolution_axis(phantoms::egg(24));
  ASSERT_TRUE(a.has_value());
  EXPECT_GT(std::abs(a->direction.x()), 0.9999);
  EXPECT_LT(std::abs(a->centre.y()) + std::abs(a->centre.z()), 1e-6);
  EXPECT_FALSE(registration::revolution_axis(core::blob(15, 0.3, 16)).has_value());
}

TEST(Registration, ErrorModuloRollRemovesExactlyTheTurnAboutTheAxis) {
  const registration::Axis axis{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0, 0.6, 0.8)};
  const core::Pose truth = pose(4, 5, -6, 20, 30, -40);
  core::Pose S = core::Pose::Identity();
  S.linear() = Eigen::AngleAxisd(0.7, axis.direction).toRotationMatrix();
  S.translation() = axis.centre - S.linear() * axis.centre;
  double roll = 0;
  const core::PoseError e = registration::pose_error_modulo_roll(S * truth, truth, axis, &roll);
  EXPECT_LT(e.t_mm, 1e-6);
  EXPECT_LT(e.r_deg, 1e-6);
  EXPECT_NEAR(roll, 0.7 * 180 / M_PI, 1e-6);
  // A turn about another axis is not removed.
  const core::PoseError f = registration::pose_error_modulo_roll(pose(0, 0, 0, 5, 0, 0) * truth, truth, axis);
  EXPECT_GT(f.r_deg, 1.0);
}

TEST(Registration, ContourPointsLieOnTheirPlanes) {
  slicing::PlaneSlicer s(core::blob(15, 0.3, 16));
  const auto secs = sections(s, pose(1, 0, -1, 10, 20, 30));
  const auto pts = registration::contour_points_in_probe(secs, 0.5);
  std::size_t expected = 0;
  for (const auto& sec : secs)
    for (const auto& l : sec.loops) {
      double len = 0;
      for (std::size_t k = 0; k < l.points.size(); ++k) len += (l.points[(k + 1) % l.points.size()] - l.points[k]).norm();
      expected += std::size_t(len / 0.5);
    }
  EXPECT_NEAR(double(pts.size()), double(expected), 3.0 * 3);
  int on_a_plane = 0;
  for (const auto& p : pts) on_a_plane += std::min({std::abs(p.x()), std::abs(p.y()), std::abs(p.z())}) < 1e-9;
  EXPECT_EQ(on_a_plane, int(pts.size()));
}
