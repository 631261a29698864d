// Polygon moments (Green's theorem) against closed forms and OpenCV; invariances of the features.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <random>
#include <span>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/features/features.hpp"
#include "usvs/moments/contour_moments.hpp"

using usvs::core::Loop;
using usvs::moments::Moments;
using usvs::moments::moments_of;
using V2 = Eigen::Vector2d;

namespace {

struct Table {  // m[i][j] or mu[i][j], i + j <= 3
  double v[4][4] = {};
};

Loop loop_of(std::vector<V2> pts) {
  Loop l;
  l.points = std::move(pts);
  return l;
}

Loop reversed(Loop l) {
  std::reverse(l.points.begin(), l.points.end());
  return l;
}

// Counter-clockwise rectangle [x0, x1] x [y0, y1].
Loop rect(double x0, double y0, double x1, double y1) { return loop_of({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}); }

// Integral of (x - cx)^i (y - cy)^j over a union of axis-aligned rectangles, each with a sign
// (+1 region, -1 hole): product of two one-dimensional integrals, in closed form.
struct SignedRect {
  double x0, y0, x1, y1, sign;
};
Table rect_integrals(const std::vector<SignedRect>& rs, double cx, double cy) {
  Table t;
  for (const auto& r : rs)
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j) {
        const double ix = (std::pow(r.x1 - cx, i + 1) - std::pow(r.x0 - cx, i + 1)) / (i + 1);
        const double iy = (std::pow(r.y1 - cy, j + 1) - std::pow(r.y0 - cy, j + 1)) / (j + 1);
        t.v[i][j] += r.sign * ix * iy;
      }
  return t;
}

// Integral of x^i y^j over the triangle (a, b, c) by the Dirichlet formula: with barycentric
// coordinates l_k, integral of l0^p l1^q l2^r dA = 2 A p! q! r! / (p + q + r + 2)!. The monomial
// is expanded as a product of i + j linear forms, each sum over the three corners.
Table triangle_integrals(const V2& a, const V2& b, const V2& c) {
  const V2 P[3] = {a, b, c};
  const double A = 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
  auto fact = [](int n) {
    double f = 1;
    for (int k = 2; k <= n; ++k) f *= k;
    return f;
  };
  Table t;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      const int d = i + j;
      int total = 1;
      for (int k = 0; k < d; ++k) total *= 3;
      double s = 0;
      for (int code = 0; code < total; ++code) {  // one corner index per linear factor
        int e[3] = {0, 0, 0}, cc = code;
        double coef = 1;
        for (int k = 0; k < d; ++k) {
          const int corner = cc % 3;
          cc /= 3;
          ++e[corner];
          coef *= k < i ? P[corner].x() : P[corner].y();
        }
        s += coef * 2 * A * fact(e[0]) * fact(e[1]) * fact(e[2]) / fact(d + 2);
      }
      t.v[i][j] = s;
    }
  return t;
}

double scale_of(double m00, double L, int order) { return std::abs(m00) * std::pow(L, order); }

void expect_moments(const Moments& M, const Table& m, const Table& mu, double L, double rel, const char* what) {
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      const double tol = rel * scale_of(m.v[0][0], L, i + j);
      EXPECT_NEAR(M.m[i][j], m.v[i][j], tol) << what << ": m" << i << j;
      if (i + j >= 2) {
        EXPECT_NEAR(M.mu[i][j], mu.v[i][j], tol) << what << ": mu" << i << j;
      }
    }
}

// Truth for a union of signed rectangles: raw moments about the origin, central ones about
// the exact centroid.
void expect_rects(const std::vector<Loop>& loops, const std::vector<SignedRect>& rs, double L, const char* what) {
  const Table m = rect_integrals(rs, 0, 0);
  const double xg = m.v[1][0] / m.v[0][0], yg = m.v[0][1] / m.v[0][0];
  const Table mu = rect_integrals(rs, xg, yg);
  expect_moments(moments_of(loops), m, mu, L, 1e-13, what);
}

Loop star_polygon(std::mt19937& g, int n, V2 center, double R) {
  std::uniform_real_distribution<double> u(0, 1);
  // Jittered, increasing angles with gaps below pi: the polygon is star-shaped about the
  // centre, hence simple and counter-clockwise.
  const double phase = 2 * M_PI * u(g);
  std::vector<double> ang(n);
  for (int k = 0; k < n; ++k) ang[k] = phase + 2 * M_PI * (k + 0.4 * u(g)) / n;
  Loop l;
  for (double a : ang) {
    const double r = R * (0.4 + 0.6 * u(g));
    l.points.push_back(center + r * V2(std::cos(a), std::sin(a)));
  }
  return l;
}

Loop rotated(const Loop& l, double theta) {
  const Eigen::Rotation2Dd R(theta);
  Loop o;
  for (const auto& p : l.points) o.points.push_back(R * p);
  return o;
}

}  // namespace

TEST(Moments, RectangleClosedForm) {
  // All m_ij to order 3 and the central moments: mu20 = w^3 h / 12, mu02 = w h^3 / 12, the
  // others zero (the rect_integrals truth holds them).
  const double x0 = 1.5, y0 = -2, x1 = 7.25, y1 = 1.75, w = x1 - x0, h = y1 - y0;
  const std::vector<Loop> loops = {rect(x0, y0, x1, y1)};
  expect_rects(loops, {{x0, y0, x1, y1, 1}}, 8, "rectangle");
  const Moments M = moments_of(loops);
  EXPECT_NEAR(M.area(), w * h, 1e-13 * w * h);
  EXPECT_NEAR(M.xg(), (x0 + x1) / 2, 1e-13 * 8);
  EXPECT_NEAR(M.yg(), (y0 + y1) / 2, 1e-13 * 8);
  EXPECT_NEAR(M.mu[2][0], w * w * w * h / 12, 1e-12 * M.mu[2][0]);
  EXPECT_NEAR(M.mu[0][2], w * h * h * h / 12, 1e-12 * M.mu[0][2]);
  for (auto [i, j] : {std::pair{1, 1}, {3, 0}, {2, 1}, {1, 2}, {0, 3}})
    EXPECT_NEAR(M.mu[i][j], 0, 1e-12 * w * h * std::pow(8, i + j)) << i << j;
  // Raw moments as the product of one-dimensional integrals, written out.
  EXPECT_NEAR(M.m[2][1], (std::pow(x1, 3) - std::pow(x0, 3)) / 3 * (y1 * y1 - y0 * y0) / 2, 1e-12 * w * h * 512);
  EXPECT_NEAR(M.m[0][3], w * (std::pow(y1, 4) - std::pow(y0, 4)) / 4, 1e-12 * w * h * 512);
}

TEST(Moments, TriangleClosedForm) {
  // Right triangle (0,0), (a,0), (0,b): m_ij = a^(i+1) b^(j+1) i! j! / (i+j+2)!.
  const double a = 3, b = 5;
  const Moments M = moments_of(std::vector<Loop>{loop_of({{0, 0}, {a, 0}, {0, b}})});
  const double f[] = {1, 1, 2, 6, 24, 120};
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j)
      EXPECT_NEAR(M.m[i][j], std::pow(a, i + 1) * std::pow(b, j + 1) * f[i] * f[j] / f[i + j + 2],
                  1e-13 * scale_of(a * b / 2, 5, i + j))
          << i << j;
  // A general triangle against the Dirichlet formula, central moments from the triangle
  // translated to its centroid.
  const V2 p(-1.25, 0.5), q(4.5, -2.0), r(2.0, 3.75);
  const Table m = triangle_integrals(p, q, r);
  const V2 g = (p + q + r) / 3;
  const Table mu = triangle_integrals(p - g, q - g, r - g);
  EXPECT_NEAR(m.v[1][0] / m.v[0][0], g.x(), 1e-14);  // the truth itself is consistent
  expect_moments(moments_of(std::vector<Loop>{loop_of({p, q, r})}), m, mu, 5, 1e-13, "triangle");
}

TEST(Moments, LShapeClosedForm) {
  // [0,4]x[0,1] together with [0,1]x[1,3], as one hexagon.
  const std::vector<Loop> loops = {loop_of({{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 3}, {0, 3}})};
  expect_rects(loops, {{0, 0, 4, 1, 1}, {0, 1, 1, 3, 1}}, 4, "L-shape");
  const Moments M = moments_of(loops);
  EXPECT_NEAR(M.area(), 6, 1e-13);
  EXPECT_NEAR(M.xg(), (4 * 2 + 2 * 0.5) / 6, 1e-13);
  EXPECT_NEAR(M.yg(), (4 * 0.5 + 2 * 2) / 6, 1e-13);
}

TEST(Moments, SquareWithHoleClosedForm) {
  // Outer square counter-clockwise, off-centre square hole clockwise.
  const std::vector<Loop> loops = {rect(-3, -3, 3, 3), reversed(rect(0.5, -1, 2, 1.5))};
  EXPECT_LT(moments_of(std::span(&loops[1], 1)).area(), 0);  // the hole alone has negative area
  expect_rects(loops, {{-3, -3, 3, 3, 1}, {0.5, -1, 2, 1.5, -1}}, 3, "square with hole");
  EXPECT_NEAR(moments_of(loops).area(), 36 - 1.5 * 2.5, 1e-12);
}

TEST(Moments, TwoDisjointLoopsClosedForm) {
  const std::vector<Loop> loops = {rect(-5, -1, -2, 2), rect(1, 0.5, 6, 1.5)};
  expect_rects(loops, {{-5, -1, -2, 2, 1}, {1, 0.5, 6, 1.5, 1}}, 6, "two loops");
}

TEST(Moments, FarFromOriginKeepsPrecision) {
  // A unit square 1e4 mm from the plane origin: central moments must not cancel away.
  const double c = 1e4;
  const std::vector<Loop> loops = {rect(c, c, c + 2, c + 1)};
  const Moments M = moments_of(loops);
  EXPECT_NEAR(M.mu[2][0], 8.0 / 12, 1e-9);
  EXPECT_NEAR(M.mu[0][2], 2.0 / 12, 1e-9);
  EXPECT_NEAR(M.mu[1][1], 0, 1e-9);
  EXPECT_NEAR(M.xg(), c + 1, 1e-9);
}

// OpenCV's cv::moments of a contour (Green's theorem, in double from float points). The points
// are made exactly representable as floats, so both see the same polygon.
TEST(Moments, AgreeWithOpenCV) {
  std::mt19937 g(42);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const V2 center(20 * u(g), 20 * u(g));
    Loop l = star_polygon(g, 3 + trial % 40, center, 5 + 10 * (u(g) + 1));
    std::vector<cv::Point2f> cvp;
    // Coordinates on a 1/1024 grid below 2^7 in magnitude: 17 significant bits, exact in
    // float. (Not double(float(x)): GCC 12.2's SLP vectorizer drops that round trip at -O2.)
    for (auto& p : l.points) {
      p = V2(std::round(p.x() * 1024) / 1024, std::round(p.y() * 1024) / 1024);
      cvp.emplace_back(float(p.x()), float(p.y()));
      ASSERT_EQ(double(cvp.back().x), p.x());
      ASSERT_EQ(double(cvp.back().y), p.y());
    }
    const bool cw = trial % 2 == 1;  // every other polygon clockwise
    if (cw) {
      l = reversed(l);
      std::reverse(cvp.begin(), cvp.end());
    }
    const Moments M = moments_of(std::vector<Loop>{l});
    const cv::Moments C = cv::moments(cvp, false);
    // OpenCV reports a clockwise contour with positive area (it flips the signs), we with
    // negative area: our moments are -1 times OpenCV's there.
    const double s = cw ? -1 : 1;
    EXPECT_GT(C.m00, 0);
    const double L = center.norm() + 25;
    const double raw[4][4] = {{C.m00, C.m01, C.m02, C.m03}, {C.m10, C.m11, C.m12, 0}, {C.m20, C.m21, 0, 0}, {C.m30, 0, 0, 0}};
    const double cen[4][4] = {{0, 0, C.mu02, C.mu03}, {0, C.mu11, C.mu12, 0}, {C.mu20, C.mu21, 0, 0}, {C.mu30, 0, 0, 0}};
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j) {
        EXPECT_NEAR(M.m[i][j], s * raw[i][j], 1e-11 * scale_of(C.m00, L, i + j)) << "trial " << trial << " m" << i << j;
        // OpenCV forms its central moments from the raw ones, losing digits to cancellation
        // far from the origin: a tolerance relative to the raw scale.
        if (i + j >= 2) {
          EXPECT_NEAR(M.mu[i][j], s * cen[i][j], 1e-11 * scale_of(C.m00, L, i + j)) << "trial " << trial << " mu" << i << j;
        }
      }
  }
}

TEST(Moments, OpenCVOnHoleAndTwoLoops) {
  // Moments are additive over loops: sum OpenCV's per-contour moments with the loops' signs.
  auto cvm = [](const Loop& l) {
    std::vector<cv::Point2f> p;
    for (const auto& q : l.points) p.emplace_back(float(q.x()), float(q.y()));
    return cv::moments(p, false);
  };
  const std::vector<Loop> loops = {loop_of({{0, 0}, {10, 0}, {12, 7}, {3, 9}, {-2, 4}}),
                                   reversed(loop_of({{2, 2}, {6, 2.5}, {4, 5}})),
                                   loop_of({{20, -4}, {26, -3}, {22, 1.5}})};
  const cv::Moments a = cvm(loops[0]), b = cvm(loops[1]), c = cvm(loops[2]);
  const Moments M = moments_of(loops);
  const double area = a.m00 - b.m00 + c.m00;
  EXPECT_NEAR(M.m[0][0], area, 1e-12 * area);
  EXPECT_NEAR(M.m[1][0], a.m10 - b.m10 + c.m10, 1e-12 * area * 30);
  EXPECT_NEAR(M.m[0][1], a.m01 - b.m01 + c.m01, 1e-12 * area * 30);
  EXPECT_NEAR(M.m[2][0], a.m20 - b.m20 + c.m20, 1e-12 * area * 900);
  EXPECT_NEAR(M.m[1][1], a.m11 - b.m11 + c.m11, 1e-12 * area * 900);
  EXPECT_NEAR(M.m[0][2], a.m02 - b.m02 + c.m02, 1e-12 * area * 900);
  EXPECT_NEAR(M.m[3][0], a.m30 - b.m30 + c.m30, 1e-12 * area * 27000);
  EXPECT_NEAR(M.m[2][1], a.m21 - b.m21 + c.m21, 1e-12 * area * 27000);
  EXPECT_NEAR(M.m[1][2], a.m12 - b.m12 + c.m12, 1e-12 * area * 27000);
  EXPECT_NEAR(M.m[0][3], a.m03 - b.m03 + c.m03, 1e-12 * area * 27000);
}

TEST(Moments, TranslationShiftsCentroidAndKeepsCentralMoments) {
  std::mt19937 g(3);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<Loop> a = {star_polygon(g, 12, V2(1, 2), 10), reversed(star_polygon(g, 5, V2(30, 0), 2))};
    const V2 d(12.5 * (trial - 25), -7.25 * trial);
    std::vector<Loop> b = a;
    for (auto& l : b)
      for (auto& p : l.points) p += d;
    const Moments Ma = moments_of(a), Mb = moments_of(b);
    const double L = 40;
    EXPECT_NEAR(Mb.xg(), Ma.xg() + d.x(), 1e-12 * (L + d.norm())) << trial;
    EXPECT_NEAR(Mb.yg(), Ma.yg() + d.y(), 1e-12 * (L + d.norm())) << trial;
    EXPECT_NEAR(Mb.area(), Ma.area(), 1e-12 * std::abs(Ma.area()));
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j)
        if (i + j >= 2) {
          EXPECT_NEAR(Mb.mu[i][j], Ma.mu[i][j], 1e-11 * scale_of(Ma.area(), L, i + j)) << trial << " mu" << i << j;
        }
  }
}

TEST(Moments, RotationKeepsPhiAndTurnsAlpha) {
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int trial = 0; trial < 50; ++trial) {
    const Loop l = star_polygon(g, 9, V2(u(g), u(g)), 8);
    const auto fa = usvs::features::features_of(moments_of(std::vector<Loop>{l}));
    const double theta = u(g);  // up to +-10 rad: several turns
    const auto fb = usvs::features::features_of(moments_of(std::vector<Loop>{rotated(l, theta)}));
    EXPECT_NEAR(fb.phi1, fa.phi1, 1e-9 * std::abs(fa.phi1) + 1e-12) << trial;
    EXPECT_NEAR(fb.phi2, fa.phi2, 1e-9 * std::abs(fa.phi2) + 1e-12) << trial;
    EXPECT_NEAR(fb.area, fa.area, 1e-12 * fa.area);
    EXPECT_NEAR(usvs::features::fold_angle(fb.alpha - fa.alpha - theta), 0, 1e-9) << trial;
    const V2 gb = Eigen::Rotation2Dd(theta) * V2(fa.xg, fa.yg);
    EXPECT_NEAR(fb.xg, gb.x(), 1e-12 * 20);
    EXPECT_NEAR(fb.yg, gb.y(), 1e-12 * 20);
  }
}

TEST(Moments, FeaturesOfARotatedRectangle) {
  // A w x h rectangle (w > h) turned by theta: alpha = theta (mod pi), phi1 = -w^2 h^2 / (w^2 - h^2)^2.
  const double w = 6, h = 2;
  for (double theta : {0.0, 0.3, 1.2, M_PI / 2 - 0.01, 2.0, -2.9}) {
    const Loop l = rotated(loop_of({{-1, -1}, {w - 1, -1}, {w - 1, h - 1}, {-1, h - 1}}), theta);
    const auto f = usvs::features::features_of(moments_of(std::vector<Loop>{l}));
    EXPECT_NEAR(usvs::features::fold_angle(f.alpha - theta), 0, 1e-12) << theta;
    EXPECT_GT(f.alpha, -M_PI / 2 - 1e-15);
    EXPECT_LE(f.alpha, M_PI / 2 + 1e-15);
    EXPECT_NEAR(f.phi1, -w * w * h * h / ((w * w - h * h) * (w * w - h * h)), 1e-12);
    EXPECT_NEAR(f.area, w * h, 1e-12);
  }
  // A scaled copy has the same phi1 and phi2 (both are ratios of equal degree in the mu).
  std::mt19937 g(11);
  const Loop l = star_polygon(g, 11, V2(0.5, -1), 4);
  Loop big = l;
  for (auto& p : big.points) p *= 3.5;
  const auto fa = usvs::features::features_of(moments_of(std::vector<Loop>{l}));
  const auto fb = usvs::features::features_of(moments_of(std::vector<Loop>{big}));
  EXPECT_NEAR(fb.phi1, fa.phi1, 1e-10 * std::abs(fa.phi1));
  EXPECT_NEAR(fb.phi2, fa.phi2, 1e-10 * std::abs(fa.phi2));
  EXPECT_NEAR(fb.area, 3.5 * 3.5 * fa.area, 1e-12 * fb.area);
}

TEST(Moments, FeaturesFollowTheirDefinitions) {
  // features_of against the conventions' formulas evaluated on closed-form central moments
  // (the general triangle's, from the Dirichlet formula).
  const V2 p(-1.25, 0.5), q(4.5, -2.0), r(2.0, 3.75), g0 = (p + q + r) / 3;
  const Table mu = triangle_integrals(p - g0, q - g0, r - g0);
  const auto f = usvs::features::features_of(moments_of(std::vector<Loop>{loop_of({p, q, r})}));
  const auto& c = mu.v;
  const double d = c[2][0] - c[0][2];
  EXPECT_NEAR(f.alpha, 0.5 * std::atan2(2 * c[1][1], d), 1e-12);
  EXPECT_NEAR(f.phi1, (c[1][1] * c[1][1] - c[2][0] * c[0][2]) / (d * d + 4 * c[1][1] * c[1][1]), 1e-12);
  const double phi2 = (std::pow(c[3][0] - 3 * c[1][2], 2) + std::pow(3 * c[2][1] - c[0][3], 2)) /
                      (std::pow(c[3][0] + c[1][2], 2) + std::pow(c[2][1] + c[0][3], 2));
  EXPECT_NEAR(f.phi2, phi2, 1e-10 * phi2);
  EXPECT_NEAR(f.xg, g0.x(), 1e-13 * 5);
  EXPECT_NEAR(f.yg, g0.y(), 1e-13 * 5);
}

TEST(Moments, ReversingOrientationFlipsEveryMoment) {
  std::mt19937 g(9);
  const std::vector<Loop> a = {star_polygon(g, 17, V2(3, -4), 9), reversed(star_polygon(g, 6, V2(30, 10), 3))};
  std::vector<Loop> b;
  for (const auto& l : a) b.push_back(reversed(l));
  const Moments Ma = moments_of(a), Mb = moments_of(b);
  EXPECT_GT(std::abs(Ma.area()), 1);
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      const double tol = 1e-12 * scale_of(Ma.area(), 40, i + j);
      EXPECT_NEAR(Mb.m[i][j], -Ma.m[i][j], tol) << "m" << i << j;
      if (i + j >= 2) {
        EXPECT_NEAR(Mb.mu[i][j], -Ma.mu[i][j], tol) << "mu" << i << j;
      }
    }
  // The centroid is a ratio of moments and does not change.
  EXPECT_NEAR(Mb.xg(), Ma.xg(), 1e-12 * 40);
  EXPECT_NEAR(Mb.yg(), Ma.yg(), 1e-12 * 40);
}

TEST(Moments, EmptySectionHasZeroMoments) {
  const Moments M = moments_of(std::vector<Loop>{});
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; j <= 3; ++j) {
      EXPECT_EQ(M.m[i][j], 0);
      EXPECT_EQ(M.mu[i][j], 0);
    }
}

TEST(Features, FoldAngleRange) {
  using usvs::features::fold_angle;
  EXPECT_DOUBLE_EQ(fold_angle(M_PI / 2), M_PI / 2);
  EXPECT_DOUBLE_EQ(fold_angle(-M_PI / 2), M_PI / 2);  // -pi/2 is outside (-pi/2, pi/2]
  EXPECT_NEAR(fold_angle(M_PI), 0, 1e-15);
  EXPECT_NEAR(fold_angle(-M_PI), 0, 1e-15);
  EXPECT_EQ(fold_angle(0.0), 0.0);
  EXPECT_NEAR(fold_angle(3 * M_PI / 4), -M_PI / 4, 1e-15);
  EXPECT_NEAR(fold_angle(-3 * M_PI / 4), M_PI / 4, 1e-15);
  std::mt19937 g(13);
  std::uniform_real_distribution<double> u(-M_PI / 2, M_PI / 2);
  std::uniform_int_distribution<int> k(-20, 20);
  for (int trial = 0; trial < 2000; ++trial) {
    const double x = trial < 1000 ? u(g) : (trial % 2 ? M_PI / 2 : -M_PI / 2);
    const double d = x + k(g) * M_PI;
    const double f = fold_angle(d);
    EXPECT_GT(f, -M_PI / 2) << d;
    EXPECT_LE(f, M_PI / 2) << d;
    // f differs from d by a whole number of half-turns...
    const double turns = (d - f) / M_PI;
    EXPECT_NEAR(turns, std::round(turns), 1e-12) << d;
    // ...and is x itself away from the ends of the range.
    if (std::abs(x) < M_PI / 2 - 1e-12) {
      EXPECT_NEAR(f, x, 1e-13 * (1 + std::abs(d))) << d;
    }
  }
}
