// Registration through a field of view on the image path (docs/field-of-view.md,
// "Registration"): an object larger than the image, a volume of it built here, images sampled
// from it at a known probe pose and segmented inside a convex probe's fan in every plane. The
// known pose is recovered from Table I's starts, the image border is not taken for an object
// edge, ICP registers object-edge points only, and no status says `converged` on a wrong pose.
#include <gtest/gtest.h>

#include <cmath>

#include "usvs/core/shapes.hpp"
#include "usvs/features/field_of_view.hpp"
#include "usvs/registration/registration.hpp"

using namespace usvs;

namespace {
constexpr double kRadius = 40, kBump = 0.3;  // core::blob: about 110 x 80 x 65 mm

core::Pose pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  return core::pose_from_vector((core::Vector6d() << tx, ty, tz, rx, ry, rz).finished());
}

// core::blob maps the unit direction u to D u radius r(u), D = diag(1.35, 1, 0.8): a point p
// is inside when |q| < r(q / |q|) for q = D^-1 p / radius. The volume holds a smooth step of
// that margin (about 1 mm wide) scaled to 0..100, so its iso-50 surface is the blob's.
double blob_r(const Eigen::Vector3d& u) {
  return 1.0 + kBump * (0.9 * u.x() * u.y() + 0.7 * u.z() * u.z() * u.x() + 0.5 * std::sin(2.0 * u.y() + 1.0) * u.z() +
                        0.4 * u.x() * u.x() * u.x() - 0.3 * u.y() * u.z() * u.z());
}

core::Volume blob_volume(double voxel_mm) {
  core::Volume v;
  const Eigen::Vector3d half(80, 60, 50);
  v.spacing = Eigen::Vector3d::Constant(voxel_mm);
  v.origin = -half;
  v.size = (2 * half / voxel_mm).cast<int>() + Eigen::Vector3i::Ones();
  v.data.resize(std::size_t(v.size.prod()));
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const Eigen::Vector3d p = v.to_world(Eigen::Vector3d(i, j, k));
        const Eigen::Vector3d q(p.x() / 1.35 / kRadius, p.y() / kRadius, p.z() / 0.8 / kRadius);
        const double n = q.norm();
        const double margin_mm = n > 0 ? (blob_r(q / n) - n) * kRadius : kRadius;
        v.at(i, j, k) = float(50 * (1 + std::tanh(margin_mm)));
      }
  return v;
}

struct Fixture {
  core::TriMesh mesh = core::blob(kRadius, kBump, 40);
  registration::Registration reg{registration::Preop{mesh, std::nullopt}};
  registration::Intraop intraop;
  core::Pose truth = pose(6, -25, 3, 10, -15, 20);  // the probe near the top of the object, looking in
  Fixture() {
    intraop.volume = blob_volume(1.0);
    intraop.intraop_T_probe = truth;  // the volume is in the preoperative frame
    intraop.geometry.pixel_mm = 0.5;
    intraop.segment.iso = 50;
    intraop.segment.smoothing_mm = 0;
    intraop.fov.fill(features::parse_fov("fan:0,-40,35,15,100"));  // 115 x 85 mm: cuts the object in every plane
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Table I's initial errors (E = T_init^-1 T_true).
const core::Pose kErrors[] = {pose(-13.25, -1.5, 14.2, -11.5, -6.3, 9.7), pose(-20.5, 22.6, 20.5, 8.0, 12.0, 10.3),
                              pose(-13.47, 12.6, 13.5, -11.5, -12.0, 9.7), pose(4.7, 13.2, -2.5, 89.4, 1.4, 1.2),
                              pose(-6.5, 20.8, -14.5, 75.6, -1.0, 38.4)};
}  // namespace

// The image border is not an object edge: the sections segmented inside the fan, clipped by
// it, have the object's contour and the border of the exact sections at the truth.
TEST(RegistrationFov, ImagesAreSegmentedInsideTheFieldOfView) {
  Fixture& f = fixture();
  const registration::Acquired a = registration::acquire(f.intraop);
  ASSERT_EQ(a.sections.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    core::Section exact;
    f.reg.slicer().slice(f.truth * features::probe_T_plane(i), exact);
    const features::ClippedSection seen = features::clip(a.sections[i], a.fov[i]), want = features::clip(exact, a.fov[i]);
    ASSERT_TRUE(want.clipped && want.border_length() > 10) << "plane " << i << ": the fan must cut the object";
    EXPECT_NEAR(seen.contour_length(), want.contour_length(), 0.02 * want.contour_length()) << "plane " << i;
    EXPECT_NEAR(seen.border_length(), want.border_length(), 0.02 * want.border_length()) << "plane " << i;
    EXPECT_NEAR(features::moments_of(seen).area(), features::moments_of(want).area(), 0.01 * features::moments_of(want).area())
        << "plane " << i;
  }
}

// VVS from the five starts recovers the known pose and says converged; every status is
// honest: converged only within 1 mm and 1 deg of the truth.
TEST(RegistrationFov, VvsRecoversTheKnownPoseFromTableOneStarts) {
  Fixture& f = fixture();
  const registration::Acquired a = registration::acquire(f.intraop);
  int converged = 0;
  for (const core::Pose& E : kErrors) {
    const core::Pose init = f.truth * E.inverse();
    const registration::Result r = f.reg.run(a, init, registration::Settings{});
    const core::PoseError e = core::pose_error(r.preop_T_probe, f.truth);
    if (r.converged()) {
      ++converged;
      EXPECT_LT(e.t_mm, 1.0);
      EXPECT_LT(e.r_deg, 1.0);
    } else {
      EXPECT_TRUE(e.t_mm > 1.0 || e.r_deg > 1.0) << registration::to_string(r.status) << ": right but not converged";
    }
  }
  EXPECT_EQ(converged, 5);
}

// ICP on the same data registers the object's edges inside the fan only (as many points as
// that contour's length allows, far fewer than along the region's whole boundary) and is
// never converged far from the truth.
TEST(RegistrationFov, IcpUsesObjectEdgesOnlyAndIsHonest) {
  Fixture& f = fixture();
  const registration::Acquired a = registration::acquire(f.intraop);
  const registration::Settings icp = registration::preset("icp");
  double edge_mm = 0, boundary_mm = 0;
  for (int i = 0; i < 3; ++i) {
    const features::ClippedSection c = features::clip(a.sections[i], a.fov[i]);
    edge_mm += c.contour_length();
    boundary_mm += c.contour_length() + c.border_length();
  }
  int right = 0;
  for (const core::Pose& E : kErrors) {
    const registration::Result r = f.reg.run(a, f.truth * E.inverse(), icp);
    EXPECT_NEAR(double(r.contour_points), edge_mm / icp.icp_contour_spacing_mm, 0.05 * edge_mm / icp.icp_contour_spacing_mm);
    EXPECT_LT(double(r.contour_points), 0.8 * boundary_mm / icp.icp_contour_spacing_mm);
    const core::PoseError e = core::pose_error(r.preop_T_probe, f.truth);
    // ICP's own fit (contour distances) is its judge: on this smooth object a turn of a few
    // degrees moves the edges inside the fan by less than a pixel, so "right" for ICP is
    // within the fit's reach (2 mm, 3 deg); beyond it, never converged.
    if (r.converged()) {
      EXPECT_LT(e.t_mm, 2.0) << "converged on a wrong pose";
      EXPECT_LT(e.r_deg, 3.0) << "converged on a wrong pose";
    }
    right += e.t_mm < 2.0 && e.r_deg < 3.0;
  }
  EXPECT_GE(right, 1);  // ICP is local: the near starts at least
}
