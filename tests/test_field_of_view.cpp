// Sections clipped by a field of view (docs/field-of-view.md): moments against closed forms and
// against Boost.Geometry's polygon intersection, interaction rows against finite differences.
#include <gtest/gtest.h>

// Boost.Geometry 1.74 rescales coordinates to integers for robustness by default, which costs
// about 1e-7 relative: off, for an exact reference.
#define BOOST_GEOMETRY_NO_ROBUSTNESS
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#pragma GCC diagnostic pop
#include <random>

#include "usvs/core/errors.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/features/field_of_view.hpp"
#include "usvs/features/probe.hpp"

using namespace usvs;
using features::FieldOfView;
using features::ProbeKind;

namespace {

namespace bg = boost::geometry;
using BPoint = bg::model::d2::point_xy<double>;
using BPolygon = bg::model::polygon<BPoint, false>;  // counter-clockwise outer rings
using BMulti = bg::model::multi_polygon<BPolygon>;

// Gauss-Legendre nodes and weights on [a, b] (Newton on the Legendre recurrence).
void gauss_legendre(int n, double a, double b, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = 0.5 * (a + b) + 0.5 * (b - a) * z;
    w[i] = (b - a) / ((1 - z * z) * dp * dp);
  }
}

core::Loop polygon(const std::vector<Eigen::Vector2d>& pts) {
  core::Loop l;
  l.points = pts;
  return l;
}

// An ellipse polygon (counter-clockwise; clockwise when `hole`).
core::Loop ellipse(Eigen::Vector2d c, double a, double b, double rot, int n, bool hole = false) {
  std::vector<Eigen::Vector2d> p;
  for (int k = 0; k < n; ++k) {
    const double t = (hole ? -1 : 1) * 2 * M_PI * k / n;
    const Eigen::Vector2d q(a * std::cos(t), b * std::sin(t));
    p.push_back(c + Eigen::Rotation2Dd(rot) * q);
  }
  return polygon(p);
}

core::Loop box(double x0, double x1, double y0, double y1) { return polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}); }

BMulti to_boost(const core::Section& s) {
  // Outer loops (positive area) become polygons; each hole goes to the outer loop containing it.
  BMulti out;
  std::vector<BPolygon::ring_type> holes;
  for (const auto& l : s.loops) {
    BPolygon::ring_type r;
    for (const auto& p : l.points) r.push_back({p.x(), p.y()});
    r.push_back(r.front());
    if (bg::area(r) > 0) {
      BPolygon P;
      P.outer() = r;
      out.push_back(P);
    } else {
      std::reverse(r.begin(), r.end());
      holes.push_back(r);
    }
  }
  for (auto& h : holes)
    for (auto& P : out)
      if (bg::within(h.front(), P.outer())) {
        std::reverse(h.begin(), h.end());  // interior rings run opposite to the outer one
        P.inners().push_back(h);
        break;
      }
  bg::correct(out);
  return out;
}

// W as a polygon: the rectangle exactly, the fan with its arcs cut into n chords each.
BPolygon to_boost(const FieldOfView& w, int n) {
  BPolygon P;
  for (const auto& piece : features::border_of(w)) {
    const int k = piece.arc ? n : 1;
    for (int i = 0; i < k; ++i) {
      const Eigen::Vector2d q = piece.at(double(i) / k);
      P.outer().push_back({q.x(), q.y()});
    }
  }
  P.outer().push_back(P.outer().front());
  bg::correct(P);
  return P;
}

moments::Moments moments_of_boost(const BMulti& m) {
  core::Section s;
  for (const auto& P : m) {
    core::Loop outer;
    for (std::size_t i = 0; i + 1 < P.outer().size(); ++i) outer.points.emplace_back(P.outer()[i].x(), P.outer()[i].y());
    s.loops.push_back(outer);
    for (const auto& h : P.inners()) {
      core::Loop hole;
      for (std::size_t i = 0; i + 1 < h.size(); ++i) hole.points.emplace_back(h[i].x(), h[i].y());
      s.loops.push_back(hole);
    }
  }
  return moments::moments_of(s);
}

// Largest |a_ij - b_ij| / scale^(2+i+j) over i + j <= 3.
double moment_error(const moments::Moments& a, const moments::Moments& b, double scale) {
  double e = 0;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) e = std::max(e, std::abs(a.m[i][j] - b.m[i][j]) / std::pow(scale, 2 + i + j));
  return e;
}

}  // namespace

TEST(FieldOfView, SpecsParseAndRoundTrip) {
  EXPECT_TRUE(features::parse_fov("none").none());
  const FieldOfView r = features::parse_fov("rect:-20,25,5,60");
  EXPECT_EQ(r.shape, FieldOfView::Shape::rect);
  EXPECT_EQ(r.xmax, 25);
  EXPECT_TRUE(r.contains({0, 5}));
  EXPECT_FALSE(r.contains({0, 4.9}));
  const FieldOfView f = features::parse_fov("fan:0,-10,30,20,160");
  EXPECT_NEAR(f.half_angle, M_PI / 6, 1e-15);
  EXPECT_TRUE(f.contains({0, 100}));
  EXPECT_FALSE(f.contains({0, 5}));                                    // nearer than r_min
  EXPECT_FALSE(f.contains({60, 40}));                                   // outside the angle
  EXPECT_TRUE(f.contains({40, -10 + 40 / std::tan(M_PI / 6) + 1}));     // just inside the right edge
  for (const auto& w : {r, f}) {
    const FieldOfView back = features::parse_fov(w.spec());
    EXPECT_EQ(back.spec(), w.spec());
  }
  for (const char* bad : {"", "rect", "rect:", "rect:1,2,3", "rect:1,2,3,4,5", "rect:2,1,0,1", "rect:0,1,1,1", "rect:a,1,0,1",
                          "rect:0,1,0,nan", "rect:0,1,0,inf", "fan:0,0,0,1,2", "fan:0,0,91,1,2", "fan:0,0,30,5,5",
                          "fan:0,0,30,-1,5", "fan:0,0,30,1", "circle:0,0,1", "NONE", "rect:0,1,,1", "fan:0,0,30,1,2,"})
    EXPECT_THROW((void)features::parse_fov(bad, "--fov"), core::InputError) << bad;
}

// A disc cut by a line: W the half disc x^2 + y^2 <= R^2, y >= 0 (a fan of half-angle 90 deg,
// apex (ax, ay)); S a rectangle above y = ay + h. R is the circular segment, whose moments are
// integrals of smooth functions of theta (x = ax + R sin theta), taken by Gauss-Legendre.
TEST(FieldOfView, CircularSegmentClosedForm) {
  const double R = 40, ax = 7, ay = -12;
  for (const double h : {0.0, 5.0, 28.0, 39.0}) {
    const FieldOfView w = FieldOfView::fan(ax, ay, M_PI / 2, 0, R);
    core::Section s;
    s.loops.push_back(box(ax - 2 * R, ax + 2 * R, ay + h, ay + 2 * R));
    const features::ClippedSection c = features::clip(s, w);
    ASSERT_TRUE(c.clipped);
    const moments::Moments M = features::moments_of(c);

    const double tc = std::acos(h / R);
    std::vector<double> th, wt;
    gauss_legendre(60, -tc, tc, th, wt);
    moments::Moments E;
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j) {
        double sum = 0;
        for (std::size_t k = 0; k < th.size(); ++k) {
          const double x = ax + R * std::sin(th[k]), dx = R * std::cos(th[k]);
          const double top = ay + R * std::cos(th[k]), bottom = ay + h;
          sum += wt[k] * std::pow(x, i) * (std::pow(top, j + 1) - std::pow(bottom, j + 1)) / (j + 1) * dx;
        }
        E.m[i][j] = sum;
      }
    EXPECT_NEAR(M.m[0][0], R * R * tc - h * std::sqrt(R * R - h * h), 1e-12 * R * R) << h;
    EXPECT_LT(moment_error(M, E, R), 1e-13) << "h " << h;
    EXPECT_NEAR(c.border_length(), 2 * R * tc, 1e-12 * R);                  // the arc
    EXPECT_NEAR(c.contour_length(), 2 * std::sqrt(R * R - h * h), 1e-12 * R);  // the chord
  }
}

// An annular sector: S a square around the whole fan, so R = W (the whole image).
TEST(FieldOfView, AnnularSectorClosedFormAndWholeImage) {
  const double ax = -3, ay = -15, ha = 30 * M_PI / 180, r1 = 20, r2 = 160;
  const FieldOfView w = FieldOfView::fan(ax, ay, ha, r1, r2);
  core::Section s;
  s.loops.push_back(box(-200, 200, -200, 200));
  const features::ClippedSection c = features::clip(s, w);
  EXPECT_TRUE(c.whole_image());
  const moments::Moments M = features::moments_of(c);
  std::vector<double> t, wt, rr, wr;
  gauss_legendre(60, M_PI / 2 - ha, M_PI / 2 + ha, t, wt);
  gauss_legendre(4, r1, r2, rr, wr);  // exact: a polynomial of degree <= 4 in rho
  moments::Moments E;
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j)
      for (std::size_t a = 0; a < t.size(); ++a)
        for (std::size_t b = 0; b < rr.size(); ++b)
          E.m[i][j] += wt[a] * wr[b] * rr[b] * std::pow(ax + rr[b] * std::cos(t[a]), i) * std::pow(ay + rr[b] * std::sin(t[a]), j);
  EXPECT_NEAR(M.m[0][0], ha * (r2 * r2 - r1 * r1), 1e-12 * r2 * r2);
  EXPECT_LT(moment_error(M, E, r2), 1e-13);
  EXPECT_NEAR(c.border_length(), 2 * ha * (r1 + r2) + 2 * (r2 - r1), 1e-10);
  // No object edge: every row is zero.
  const features::PlaneInteraction L = features::interaction_of(c, M, true);
  EXPECT_EQ(L.xg.norm() + L.yg.norm() + L.alpha.norm() + L.area.norm() + L.phi1.norm() + L.phi2.norm(), 0.0);
}

// An ellipse (with a hole, and a second piece partly or wholly outside) cut by rectangles,
// against Boost.Geometry's intersection of the same polygons.
TEST(FieldOfView, EllipseCutByRectangleMatchesBoost) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 40; ++k) {
    core::Section s;
    s.loops.push_back(ellipse({3, 50}, 30, 18, 0.35, 720));
    if (k % 2) s.loops.push_back(ellipse({5, 48}, 9, 5, -0.2, 300, true));  // a hole
    if (k % 3 == 0) s.loops.push_back(ellipse({60 + 10 * u(g), 50}, 8, 6, 0.1, 200));  // another piece
    const double x0 = 3 + 35 * u(g), y0 = 50 + 25 * u(g);
    const FieldOfView w = FieldOfView::rect(x0 - 5 - 30 * std::abs(u(g)), x0 + 5 + 30 * std::abs(u(g)), y0 - 5 - 20 * std::abs(u(g)),
                                            y0 + 5 + 20 * std::abs(u(g)));
    const features::ClippedSection c = features::clip(s, w);
    BMulti expected;
    bg::intersection(to_boost(s), to_boost(w, 1), expected);
    const moments::Moments M = features::moments_of(c), E = moments_of_boost(expected);
    EXPECT_LT(moment_error(M, E, 30), 1e-12) << "case " << k << " area " << M.m[0][0] << " vs " << E.m[0][0];
  }
}

// The same with fans: Boost clips against the fan with its arcs cut into 100000 chords each,
// which moves its moments by about (chord angle)^2 / 12 relative.
TEST(FieldOfView, EllipseCutByFanMatchesBoost) {
  std::mt19937 g(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    core::Section s;
    const Eigen::Vector2d o(3 + 20 * u(g), 50 + 20 * u(g));
    s.loops.push_back(ellipse(o, 30, 18, u(g), 720));
    if (k % 2) s.loops.push_back(ellipse(o + Eigen::Vector2d(45, 0), 6, 4, 0, 200));  // a second piece
    if (k % 3 == 0) s.loops.push_back(ellipse(o, 8, 5, 0.4, 300, true));             // a hole
    const FieldOfView w = FieldOfView::fan(10 * u(g), -10 + 10 * u(g), (20 + 15 * std::abs(u(g))) * M_PI / 180,
                                           k % 4 ? 30 + 15 * std::abs(u(g)) : 0, 60 + 20 * std::abs(u(g)));
    const features::ClippedSection c = features::clip(s, w);
    BMulti expected;
    bg::intersection(to_boost(s), to_boost(w, 100000), expected);
    const moments::Moments M = features::moments_of(c), E = moments_of_boost(expected);
    EXPECT_LT(moment_error(M, E, 30), 1e-8) << "case " << k;
    EXPECT_NEAR(M.m[0][0], bg::area(expected), 1e-8 * 900) << "case " << k;
  }
}

// Touching cases: loops entirely outside (dropped), W inside a hole (empty), S inside W (not
// clipped: R = S), an edge of S along the border with S on either side of it.
TEST(FieldOfView, TouchingAndDegenerateCases) {
  const FieldOfView w = FieldOfView::rect(0, 10, 0, 10);
  {
    core::Section s;
    s.loops.push_back(box(20, 30, 0, 10));
    const auto c = features::clip(s, w);
    EXPECT_TRUE(c.clipped);
    EXPECT_TRUE(c.empty());
  }
  {
    core::Section s;
    s.loops.push_back(box(2, 8, 2, 8));
    const auto c = features::clip(s, w);
    EXPECT_FALSE(c.clipped);
    EXPECT_EQ(c.contour.size(), 4u);
  }
  {
    core::Section s;  // W inside the hole of a frame
    s.loops.push_back(box(-20, 30, -20, 30));
    core::Loop hole = box(-5, 15, -5, 15);
    std::reverse(hole.points.begin(), hole.points.end());
    s.loops.push_back(hole);
    EXPECT_TRUE(features::clip(s, w).empty());
  }
  // An edge along x = 10: S = [5, 10] x [2, 8] (S and W on the same side): R = S, the edge is contour;
  // S = [10, 15] x [2, 8] (opposite sides): R is empty.
  {
    core::Section s;
    s.loops.push_back(box(5, 10, 2, 8));
    const auto c = features::clip(s, w);
    EXPECT_NEAR(features::moments_of(c).m[0][0], 30, 1e-12);
    EXPECT_NEAR(c.contour_length(), 22, 1e-12);
    EXPECT_NEAR(c.border_length(), 0, 1e-12);
  }
  {
    core::Section s;
    s.loops.push_back(box(10, 15, 2, 8));
    EXPECT_NEAR(features::moments_of(features::clip(s, w)).m[0][0], 0, 1e-12);
  }
  {
    core::Section s;  // S across the corner, vertices exactly on the border
    s.loops.push_back(polygon({{10, 5}, {5, 10}, {-5, 0}, {0, -5}}));
    BMulti expected;
    bg::intersection(to_boost(s), to_boost(w, 1), expected);
    EXPECT_LT(moment_error(features::moments_of(features::clip(s, w)), moments_of_boost(expected), 10), 1e-13);
  }
}

namespace {

core::Pose random_pose(std::mt19937& g, double t, double r_deg) {
  std::uniform_real_distribution<double> u(-1, 1);
  core::Vector6d p;
  p << t * u(g), t * u(g), t * u(g), r_deg * u(g), r_deg * u(g), r_deg * u(g);
  return core::pose_from_vector(p);
}

Eigen::VectorXd features_at(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& T, const features::FeatureSet& set,
                            const features::ProbeFov& fov) {
  features::View v;
  features::observe(slicer, kind, T, v, false, fov);
  EXPECT_LT(v.missing, 0);
  return features::feature_vector(v, set);
}

Eigen::MatrixXd fd_jacobian(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& T, const features::FeatureSet& set,
                            const features::ProbeFov& fov, double h) {
  Eigen::MatrixXd J(set.size(), 6);
  for (int j = 0; j < 6; ++j) {
    core::Vector6d e = core::Vector6d::Zero();
    e(j) = h;
    J.col(j) = features::feature_error(set, features_at(slicer, kind, T * core::exp_se3(e), set, fov),
                                       features_at(slicer, kind, T * core::exp_se3(-e), set, fov)) /
               (2 * h);
  }
  return J;
}

double row_relative_error(const Eigen::MatrixXd& L, const Eigen::MatrixXd& J) {
  double worst = 0;
  for (int i = 0; i < L.rows(); ++i)
    worst = std::max(worst, (L.row(i) - J.row(i)).cwiseAbs().maxCoeff() / std::max(1e-12, J.row(i).cwiseAbs().maxCoeff()));
  return worst;
}

// A field of view per plane that cuts the plane's unclipped section: a rectangle over part of
// its bounding box, or a fan whose far arc, near arc or edge crosses it.
features::ProbeFov cutting_fov(const features::View& v, bool fan, std::mt19937& g) {
  std::uniform_real_distribution<double> u(0, 1);
  features::ProbeFov fov;
  for (std::size_t i = 0; i < v.planes.size(); ++i) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
    for (const auto& l : v.planes[i].section.loops)
      for (const auto& p : l.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    const Eigen::Vector2d c = 0.5 * (lo + hi), e = hi - lo;
    if (!fan) {
      fov[i] = FieldOfView::rect(c.x() - e.x() * (0.2 + 0.25 * u(g)), c.x() + e.x() * (0.2 + 0.25 * u(g)), lo.y() - 1,
                                 c.y() + e.y() * (0.1 + 0.3 * u(g)));
    } else {
      // Apex above the section; the arcs at r_min and r_max cross it, the edges too.
      const double d = 30 + 10 * u(g);
      const Eigen::Vector2d apex(c.x() + 0.2 * e.x() * (u(g) - 0.5), lo.y() - d);
      const double half = std::atan2(0.35 * e.x(), d + 0.5 * e.y());
      fov[i] = FieldOfView::fan(apex.x(), apex.y(), half, d + 0.25 * e.y(), d + 0.8 * e.y());
    }
  }
  return fov;
}

}  // namespace

// The clipped rows are the exact derivative of the clipped features: finite differences with
// every plane clipped (rectangles and fans, both probes, the extended rows too), to 1e-5 of
// each row's largest entry.
TEST(FieldOfView, ClippedRowsMatchFiniteDifferences) {
  std::mt19937 g(21);
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  for (const bool fan : {false, true})
    for (const ProbeKind kind : {ProbeKind::multi, ProbeKind::single})
      for (int k = 0; k < 6; ++k) {
        const core::Pose T = random_pose(g, 3, 30);
        features::View full;
        features::observe(slicer, kind, T, full);
        ASSERT_LT(full.missing, 0);
        const features::ProbeFov fov = cutting_fov(full, fan, g);
        features::View v;
        features::observe(slicer, kind, T, v, true, fov);
        ASSERT_LT(v.missing, 0);
        for (const auto& p : v.planes) {
          EXPECT_TRUE(p.region.clipped);
          EXPECT_GT(p.region.border_length(), 0);
        }
        features::FeatureSet set = kind == ProbeKind::multi ? features::extended_features() : features::paper_features(kind);
        if (kind == ProbeKind::multi)
          for (int p = 0; p < 3; ++p) set.push_back({p, features::Feature::phi1});
        const Eigen::MatrixXd L = features::interaction_full(v, set);
        // Steps of 1e-5, then 1e-6 (a vertex crossing?) and 1e-4 (phi2's third-order moments
        // nearly cancel: round-off noise over the step).
        double err = row_relative_error(L, fd_jacobian(slicer, kind, T, set, fov, 1e-5));
        for (const double h : {1e-6, 1e-4})
          if (err > 1e-5) err = std::min(err, row_relative_error(L, fd_jacobian(slicer, kind, T, set, fov, h)));
        EXPECT_LT(err, 1e-5) << (fan ? "fan" : "rect") << (kind == ProbeKind::multi ? " multi" : " single") << " pose " << k
                             << "\nL=\n" << L << "\nFD=\n" << fd_jacobian(slicer, kind, T, set, fov, 1e-6);
      }
}

// Without clipping, the line-integral rows equal the closed-contour ones (in-plane columns
// from area moments): the two forms of the same derivative.
TEST(FieldOfView, LineIntegralRowsEqualAreaFormUnclipped) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  features::View v;
  features::observe(slicer, ProbeKind::single, core::pose_from_vector((core::Vector6d() << 1, 2, -1, 5, 10, -15).finished()), v);
  const auto& p = v.planes[0];
  const features::ClippedSection c = features::clip(p.section, FieldOfView{});
  const features::PlaneInteraction a = p.interaction, b = features::interaction_of(c, p.moments, true);
  for (const auto& [x, y] : {std::pair{a.xg, b.xg}, {a.yg, b.yg}, {a.alpha, b.alpha}, {a.area, b.area}, {a.phi1, b.phi1}, {a.phi2, b.phi2}})
    EXPECT_LT((x - y).norm(), 1e-9 * x.norm());
}

// A field of view larger than the section changes nothing, bit for bit.
TEST(FieldOfView, LargeFieldOfViewChangesNothing) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  const core::Pose T = core::pose_from_vector((core::Vector6d() << 1, 2, -1, 5, 10, -15).finished());
  const auto set = features::extended_features();
  features::View a;
  features::observe(slicer, ProbeKind::multi, T, a);
  for (const char* spec : {"rect:-100,100,-100,100", "fan:0,-200,45,10,400"}) {
    features::ProbeFov fov;
    fov.fill(features::parse_fov(spec));
    features::View b;
    features::observe(slicer, ProbeKind::multi, T, b, true, fov);
    for (const auto& p : b.planes) EXPECT_FALSE(p.region.clipped);
    EXPECT_EQ(features::feature_vector(a, set), features::feature_vector(b, set)) << spec;
    EXPECT_EQ(features::interaction_full(a, set), features::interaction_full(b, set)) << spec;
  }
}

// The object covering the whole field of view of a plane: that plane's rows vanish, it is
// reported, and the full matrix loses rank.
TEST(FieldOfView, WholeImageIsReportedAndCarriesNoInformation) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  const core::Pose T = core::Pose::Identity();
  features::View a;
  features::observe(slicer, ProbeKind::multi, T, a);
  features::ProbeFov fov;
  const auto& f = a.planes[1].features;
  fov[1] = FieldOfView::rect(f.xg - 3, f.xg + 3, f.yg - 2, f.yg + 2);  // well inside US1's section (not square: alpha defined)
  features::View v;
  features::observe(slicer, ProbeKind::multi, T, v, true, fov);
  EXPECT_EQ(v.whole_image, 1);
  EXPECT_TRUE(v.planes[1].whole_image());
  EXPECT_NEAR(v.planes[1].features.area, 24, 1e-12);
  const auto& L = v.planes[1].interaction;
  EXPECT_EQ(L.xg.norm() + L.yg.norm() + L.alpha.norm() + L.area.norm(), 0.0);
  const auto set = features::paper_features(ProbeKind::multi);
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(features::interaction_full(v, set)).singularValues();
  EXPECT_LT(sv(5), 1e-12 * sv(0));
}
