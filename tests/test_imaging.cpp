// Intraoperative images: sampling a volume in a plane, segmentation into sub-pixel contours.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "usvs/features/features.hpp"
#include "usvs/imaging/probe_images.hpp"
#include "usvs/moments/contour_moments.hpp"

using namespace usvs;

namespace {
// An image whose iso-line at 50 is exactly the ellipse with semi-axes (a, b), turned by theta,
// centred at (cx, cy) mm; intensity varies smoothly across the edge.
imaging::PlaneImage ellipse_image(double a, double b, double theta, double cx, double cy, double px = 0.3) {
  imaging::PlaneImage img;
  img.width = img.height = 241;
  img.spacing = Eigen::Vector2d(px, px);
  img.origin = Eigen::Vector2d(120, 120);
  img.pixels.resize(241 * 241);
  for (int v = 0; v < 241; ++v)
    for (int u = 0; u < 241; ++u) {
      const double x = px * (u - 120) - cx, y = px * (v - 120) - cy;
      const double xr = std::cos(theta) * x + std::sin(theta) * y, yr = -std::sin(theta) * x + std::cos(theta) * y;
      const double r = std::sqrt(xr * xr / (a * a) + yr * yr / (b * b));
      img.pixels[v * 241 + u] = float(50 - 40 * (r - 1));  // 50 exactly on the ellipse, linear in r
    }
  return img;
}

double signed_area(const core::Loop& l) {
  double s = 0;
  for (std::size_t i = 0; i < l.points.size(); ++i) {
    const auto& p = l.points[i];
    const auto& q = l.points[(i + 1) % l.points.size()];
    s += p.x() * q.y() - q.x() * p.y();
  }
  return s / 2;
}
}  // namespace

TEST(Imaging, SegmentedEllipseHasTheExactMoments) {
  const double a = 12, b = 7, theta = 0.4, cx = 2.5, cy = -1.5;
  imaging::SegmentOptions o;
  o.iso = 50;
  o.smoothing_mm = 0;
  const core::Section s = imaging::segment(ellipse_image(a, b, theta, cx, cy), o);
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_GT(signed_area(s.loops[0]), 0);  // counter-clockwise
  const features::PlaneFeatures f = features::features_of(moments::moments_of(s));
  // Chords of a sub-pixel iso-line: errors of the order of (pixel / radius)^2.
  EXPECT_NEAR(f.area, M_PI * a * b, M_PI * a * b * 1e-3);
  EXPECT_NEAR(f.xg, cx, 0.01);
  EXPECT_NEAR(f.yg, cy, 0.01);
  EXPECT_NEAR(features::fold_angle(f.alpha - theta), 0, 1e-3);
}

TEST(Imaging, MomentsAgreeWithOpenCV) {
  imaging::SegmentOptions o;
  o.iso = 50;
  o.smoothing_mm = 0.5;
  const core::Section s = imaging::segment(ellipse_image(10, 6, -0.7, -3, 4), o);
  ASSERT_EQ(s.loops.size(), 1u);
  std::vector<cv::Point2f> pts;
  for (const auto& p : s.loops[0].points) pts.emplace_back(float(p.x()), float(p.y()));
  const cv::Moments cvm = cv::moments(pts);
  const moments::Moments m = moments::moments_of(s);
  EXPECT_NEAR(m.m[0][0], cvm.m00, 1e-4 * cvm.m00);
  EXPECT_NEAR(m.m[1][0], cvm.m10, 1e-4 * std::abs(cvm.m10) + 1e-3);
  EXPECT_NEAR(m.m[0][1], cvm.m01, 1e-4 * std::abs(cvm.m01) + 1e-3);
  EXPECT_NEAR(m.mu[2][0], cvm.mu20, 1e-4 * cvm.mu20);
  EXPECT_NEAR(m.mu[1][1], cvm.mu11, 1e-4 * cvm.mu20);
  EXPECT_NEAR(m.mu[0][2], cvm.mu02, 1e-4 * cvm.mu02);
}

TEST(Imaging, RingGivesAnOuterLoopAndAHole) {
  imaging::PlaneImage img = ellipse_image(12, 12, 0, 0, 0);
  const imaging::PlaneImage inner = ellipse_image(5, 5, 0, 0, 0);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::min(img.pixels[i], 100 - inner.pixels[i]);
  imaging::SegmentOptions o;
  o.iso = 50;
  o.smoothing_mm = 0;
  const core::Section s = imaging::segment(img, o);
  ASSERT_EQ(s.loops.size(), 2u);
  const double a0 = signed_area(s.loops[0]), a1 = signed_area(s.loops[1]);
  EXPECT_LT(std::min(a0, a1), 0);  // the hole runs clockwise
  EXPECT_GT(std::max(a0, a1), 0);
  EXPECT_NEAR(moments::moments_of(s).area(), M_PI * (144 - 25), M_PI * 119 * 2e-3);
}

TEST(Imaging, OtsuFindsALevelBetweenTheTwoPhases) {
  imaging::PlaneImage img = ellipse_image(10, 8, 0, 0, 0);
  for (auto& p : img.pixels) p = p > 50 ? 120.f : 20.f;  // CT-like: object 120, gel 20
  imaging::SegmentOptions o;
  o.iso = std::nan("");
  o.smoothing_mm = 0.3;
  double t = 0;
  const core::Section s = imaging::segment(img, o, &t);
  EXPECT_GT(t, 25);
  EXPECT_LT(t, 115);
  EXPECT_NEAR(moments::moments_of(s).area(), M_PI * 80, M_PI * 80 * 0.03);  // a pixel staircase, smoothed
}

TEST(Imaging, SliceOfABallVolumeIsTheExactCircle) {
  core::Volume v;
  v.size = Eigen::Vector3i(81, 81, 81);
  v.spacing = Eigen::Vector3d(0.5, 0.5, 0.5);
  v.origin = Eigen::Vector3d(-20, -20, -20);
  v.data.resize(81 * 81 * 81);
  const double R = 12;
  for (int k = 0; k < 81; ++k)
    for (int j = 0; j < 81; ++j)
      for (int i = 0; i < 81; ++i) v.at(i, j, k) = float(50 - 10 * (v.to_world(Eigen::Vector3d(i, j, k)).norm() - R));
  // v = 50 - 10 (|x| - R): the iso-surface 50 is the sphere |x| = R; linear in |x|.
  core::Pose T = core::pose_from_vector((core::Vector6d() << 1, -2, 5, 20, 10, 0).finished());
  const double c = std::abs((T.linear().col(2)).dot(T.translation()));  // plane distance to the centre
  imaging::SliceGeometry g;
  g.half_width_mm = 18;
  g.pixel_mm = 0.25;
  const imaging::PlaneImage img = imaging::slice_volume(v, T, g, 0);
  imaging::SegmentOptions o;
  o.iso = 50;
  o.smoothing_mm = 0;
  const core::Section s = imaging::segment(img, o);
  ASSERT_EQ(s.loops.size(), 1u);
  const double r2 = R * R - c * c;
  // Trilinear interpolation of |x| bends the iso-surface by about h^2 / (8 R) = 2.6e-3 mm.
  EXPECT_NEAR(moments::moments_of(s).area(), M_PI * r2, M_PI * r2 * 2e-3);
  const Eigen::Vector3d centre_in_plane = T.inverse() * Eigen::Vector3d::Zero();
  const features::PlaneFeatures f = features::features_of(moments::moments_of(s));
  EXPECT_NEAR(f.xg, centre_in_plane.x(), 0.01);
  EXPECT_NEAR(f.yg, centre_in_plane.y(), 0.01);
}

TEST(Imaging, TouchingTheBorderIsDetected) {
  imaging::SegmentOptions o;
  o.iso = 50;
  o.smoothing_mm = 0;
  EXPECT_FALSE(imaging::touches_border(ellipse_image(10, 6, 0, 0, 0), o, 50));
  EXPECT_TRUE(imaging::touches_border(ellipse_image(40, 6, 0, 0, 0), o, 50));
  // The loop is closed along the border, so the moments stay finite.
  const core::Section s = imaging::segment(ellipse_image(40, 6, 0, 0, 0), o);
  ASSERT_EQ(s.loops.size(), 1u);
  EXPECT_GT(signed_area(s.loops[0]), 0);
}

TEST(Imaging, UnreadableImageIsAnInputError) {
  EXPECT_ANY_THROW((void)imaging::load_image("no/such/image.png", Eigen::Vector2d(0.3, 0.3), Eigen::Vector2d(0, 0)));
}
