// PlaneSlicer against exact geometry (conic sections of ellipsoids and spheres, torus sections,
// polyhedra cut through their vertices), against a face-by-face brute force, and against
// CGAL's Polygon_mesh_slicer.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "slicing/cgal_reference_slicer.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/features/features.hpp"
#include "usvs/moments/contour_moments.hpp"
#include "usvs/slicing/plane_slicer.hpp"

using namespace usvs;
using core::Pose;
using core::Section;
using core::TriMesh;
using Eigen::Matrix2d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using V2 = Eigen::Vector2d;

namespace {

Pose make_pose(const Matrix3d& R, const Vector3d& t) {
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Matrix3d random_rotation(std::mt19937& g) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(g), n(g), n(g), n(g));
  return q.normalized().toRotationMatrix();
}

// The plane frame whose z axis is `normal` (x axis completed arbitrarily).
Matrix3d frame_with_normal(const Vector3d& normal) {
  const Vector3d z = normal.normalized();
  const Vector3d x = z.unitOrthogonal(), y = z.cross(x);
  Matrix3d R;
  R << x, y, z;
  return R;
}

// The largest distance from a torus mesh to the exact torus (distance to the surface:
// |sqrt((rho - R)^2 + z^2) - r|), sampled on a barycentric grid over every face, times 1.1 for
// what the grid misses between its points.
double torus_gap(const TriMesh& m, double R, double r) {
  double g = 0;
  const int k = 8;
  for (const auto& f : m.faces)
    for (int i = 0; i <= k; ++i)
      for (int j = 0; i + j <= k; ++j) {
        const Vector3d x = (double(k - i - j) * m.vertices[f[0]] + double(i) * m.vertices[f[1]] + double(j) * m.vertices[f[2]]) / k;
        g = std::max(g, std::abs(std::hypot(std::hypot(x.x(), x.y()) - R, x.z()) - r));
      }
  return 1.1 * g;
}

TriMesh scaled_sphere(int n, double radius, const Vector3d& center = Vector3d::Zero()) {
  TriMesh m = core::geodesic_sphere(n);
  core::transform(m, radius * Matrix3d::Identity(), center);
  return m;
}

TriMesh octahedron(double s) {
  TriMesh m;
  m.vertices = {{s, 0, 0}, {-s, 0, 0}, {0, s, 0}, {0, -s, 0}, {0, 0, s}, {0, 0, -s}};
  m.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

TriMesh cube(double s) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {s, 0, 0}, {s, s, 0}, {0, s, 0}, {0, 0, s}, {s, 0, s}, {s, s, s}, {0, s, s}};
  m.faces = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
             {3, 7, 6}, {3, 6, 2}, {0, 4, 7}, {0, 7, 3}, {1, 2, 6}, {1, 6, 5}};
  return m;
}

// Each triangle split in four at its edge midpoints (flat: the same solid, more vertices).
TriMesh subdivide(const TriMesh& in) {
  TriMesh m;
  m.vertices = in.vertices;
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto [it, fresh] = mid.emplace(key, int(m.vertices.size()));
    if (fresh) m.vertices.push_back((in.vertices[a] + in.vertices[b]) / 2);
    return it->second;
  };
  for (const auto& [a, b, c] : in.faces) {
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    m.faces.push_back({a, ab, ca});
    m.faces.push_back({ab, b, bc});
    m.faces.push_back({ca, bc, c});
    m.faces.push_back({ab, bc, ca});
  }
  return m;
}

double signed_area(const core::Loop& l) {
  double a = 0;
  for (std::size_t i = 0; i < l.points.size(); ++i) {
    const V2& p = l.points[i];
    const V2& q = l.points[(i + 1) % l.points.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

// ---------------------------------------------------------------------------------------------
// Brute force: every face the plane crosses (a vertex on the plane counts as above, as the
// slicer documents) contributes one segment, from where its boundary (counter-clockwise about
// the outward normal) goes from above to below, to where it comes back up.
struct Segment {
  V2 a, b;
  Vector3d n;  // face normal in the plane frame
};

std::vector<Segment> brute_force_segments(const TriMesh& m, const Pose& T) {
  const Matrix3d Rt = T.linear().transpose();
  const Vector3d o = T.translation();
  std::vector<Segment> out;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    Vector3d p[3];
    double d[3];
    bool up[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = Rt * (m.vertices[m.faces[f][k]] - o);
      d[k] = p[k].z();
      up[k] = d[k] >= 0;
    }
    if (up[0] == up[1] && up[1] == up[2]) continue;
    Segment s{V2::Zero(), V2::Zero(), Vector3d::Zero()};
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3;
      if (up[k] == up[k1]) continue;
      const double t = d[k] / (d[k] - d[k1]);
      const Vector3d x = p[k] + t * (p[k1] - p[k]);
      (up[k] ? s.a : s.b) = x.head<2>();
    }
    s.n = Rt * m.face_normal(f);
    out.push_back(s);
  }
  return out;
}

// Structural checks of a section against the brute force: as many segments as crossed faces;
// every segment of every loop is one face's segment (same endpoints, same direction, same
// normal), each used once, so the loops chain the faces' segments end to start; every
// segment runs with the region on its left: D = b - a is a positive multiple of (-n.y, n.x).
void check_structure(const TriMesh& m, const Pose& T, const Section& s) {
  const std::vector<Segment> ref = brute_force_segments(m, T);
  ASSERT_EQ(s.num_segments(), ref.size());
  const double L = (m.bbox_max() - m.bbox_min()).norm() + T.translation().norm();
  const double tol = 1e-11 * L;
  // Candidates by the x of their start, to keep the matching near linear.
  std::vector<std::pair<double, int>> by_x;
  for (std::size_t i = 0; i < ref.size(); ++i) by_x.emplace_back(ref[i].a.x(), int(i));
  std::sort(by_x.begin(), by_x.end());
  std::vector<char> used(ref.size(), 0);
  std::size_t unmatched = 0, misoriented = 0, off_face = 0;
  for (const auto& l : s.loops) {
    ASSERT_EQ(l.normals.size(), l.points.size());
    ASSERT_GE(l.points.size(), 3u);
    for (std::size_t k = 0; k < l.points.size(); ++k) {
      const V2 a = l.points[k], b = l.points[(k + 1) % l.points.size()];
      const Vector3d& n = l.normals[k];
      int found = -1;
      for (auto it = std::lower_bound(by_x.begin(), by_x.end(), std::pair{a.x() - tol, -1}); it != by_x.end() && it->first <= a.x() + tol; ++it) {
        const Segment& r = ref[it->second];
        if (!used[it->second] && (r.a - a).norm() <= tol && (r.b - b).norm() <= tol && (r.n - n).norm() <= 1e-9) {
          found = it->second;
          break;
        }
      }
      if (found < 0) {
        ++unmatched;
      } else {
        used[found] = 1;
      }
      const V2 D = b - a;
      const double len = D.norm(), nxy = n.head<2>().norm();
      if (len <= tol || nxy < 1e-9) continue;  // zero-length segment (at a vertex on the plane) or face in the plane
      if (-n.y() * D.x() + n.x() * D.y() < -1e-12 * len * nxy) ++misoriented;
      if (std::abs(n.x() * D.x() + n.y() * D.y()) > 1e-9 * len * nxy) ++off_face;  // D lies in the face
    }
  }
  EXPECT_EQ(unmatched, 0u);
  EXPECT_EQ(misoriented, 0u);
  EXPECT_EQ(off_face, 0u);
}

// ---------------------------------------------------------------------------------------------
// The exact section of the ellipsoid x^T A x <= 1, A = diag(1/a^2, 1/b^2, 1/c^2), by the plane
// z = 0 of T: with x = o + E p (E = the plane's x and y axes), p^T Q p + 2 beta^T p + o^T A o <= 1,
// Q = E^T A E, beta = E^T A o: the ellipse (p - p0)^T (Q / k) (p - p0) <= 1 with p0 = -Q^-1 beta,
// k = 1 - o^T A o + beta^T Q^-1 beta. Its area is pi k / sqrt(det Q) and its second central
// moments area / 4 * k Q^-1.
struct ExactEllipse {
  double area;
  V2 centroid;
  Matrix2d mu;          // mu20 mu11; mu11 mu02
  double major, minor;  // semi-axes
};

std::optional<ExactEllipse> ellipsoid_section(const Vector3d& axes, const Pose& T) {
  const Matrix3d A = axes.cwiseInverse().cwiseAbs2().asDiagonal();
  const Eigen::Matrix<double, 3, 2> E = T.linear().leftCols<2>();
  const Vector3d o = T.translation();
  const Matrix2d Q = E.transpose() * A * E;
  const V2 beta = E.transpose() * A * o;
  const Matrix2d Qi = Q.inverse();
  const double k = 1 - o.dot(A * o) + beta.dot(Qi * beta);
  if (k <= 0) return std::nullopt;
  ExactEllipse e;
  e.centroid = -Qi * beta;
  e.area = M_PI * k / std::sqrt(Q.determinant());
  e.mu = e.area / 4 * k * Qi;
  const Eigen::SelfAdjointEigenSolver<Matrix2d> es(Q / k);
  e.major = 1 / std::sqrt(es.eigenvalues()(0));
  e.minor = 1 / std::sqrt(es.eigenvalues()(1));
  for (int i = 0; i < 64; ++i) {  // the truth itself: boundary points on the quadric
    const double t = 2 * M_PI * i / 64;
    const Vector3d x = o + E * (e.centroid + es.eigenvectors() * V2(e.major * std::cos(t), e.minor * std::sin(t)));
    EXPECT_NEAR(x.dot(A * x), 1, 1e-9);
  }
  return e;
}

// The inradius about the origin of a mesh whose vertices lie on the unit sphere: every point x
// of face f has |x| >= the distance d_f of f's plane from the origin, so the ball of radius
// min_f d_f lies inside the solid.
double unit_inradius(const TriMesh& unit) {
  double r = 1;
  for (std::size_t f = 0; f < unit.faces.size(); ++f)
    r = std::min(r, std::abs(unit.face_normal(f).dot(unit.vertices[unit.faces[f][0]])));
  return r;
}

// The ellipsoid mesh is the image of a unit-sphere mesh under L = diag(a, b, c): the solid lies
// between r_in E and E (r_in the sphere mesh's inradius), so its section by any plane lies between
// the two exact ellipses, and with D the part of the outer ellipse the polygon misses:
//   A(r_in E) <= A <= A(E);  |dc| <= |D| R / A;  |d mu_ij| <= |D| R^2 + A |dc|^2;
//   |d alpha| <= asin(|dMu|_F / (lambda1 - lambda2)) roughly doubled (Davis-Kahan),
// with R = the outer ellipse's major semi-axis and |D| = A(E) - A. Exact, no fudge factor.
struct EllipseErrors {
  double area_rel = 0, band_rel = 0;        // (A(E) - A) / A(E) and (A(E) - A(r_in E)) / A(E)
  double centroid = 0, centroid_bound = 0;  // mm
  double mu = 0, mu_bound = 0;              // max |d mu_ij|
  double alpha = 0, alpha_bound = 0;        // rad, where the ellipse is elongated enough
  bool alpha_checked = false;
};

EllipseErrors compare_with_ellipse(const Section& s, const ExactEllipse& outer, const ExactEllipse& inner) {
  const auto M = moments::moments_of(s);
  const auto f = features::features_of(M);
  EllipseErrors r;
  EXPECT_LE(M.area(), outer.area * (1 + 1e-12)) << "the section lies inside the exact ellipse";
  EXPECT_GE(M.area(), inner.area * (1 - 1e-12)) << "the section holds the inner ellipse";
  r.area_rel = (outer.area - M.area()) / outer.area;
  r.band_rel = (outer.area - inner.area) / outer.area;
  const double D = std::max(0.0, outer.area - M.area()), R = outer.major;
  r.centroid = (V2(f.xg, f.yg) - outer.centroid).norm();
  r.centroid_bound = D * R / M.area() * (1 + 1e-9) + 1e-12 * R;
  const Matrix2d mu{{M.mu[2][0], M.mu[1][1]}, {M.mu[1][1], M.mu[0][2]}};
  r.mu = (mu - outer.mu).cwiseAbs().maxCoeff();
  r.mu_bound = (D * R * R + M.area() * r.centroid_bound * r.centroid_bound) * (1 + 1e-9) + 1e-12 * outer.area * R * R;
  EXPECT_LE(r.centroid, r.centroid_bound);
  EXPECT_LE(r.mu, r.mu_bound);
  const Eigen::Vector2d lam = Eigen::SelfAdjointEigenSolver<Matrix2d>(outer.mu).eigenvalues();
  const double ratio = 2 * r.mu_bound / (lam(1) - lam(0));  // |dMu|_F <= 2 max |d mu_ij|
  if (ratio < 0.5) {
    r.alpha_checked = true;
    const double alpha = 0.5 * std::atan2(2 * outer.mu(0, 1), outer.mu(0, 0) - outer.mu(1, 1));
    r.alpha = std::abs(features::fold_angle(f.alpha - alpha));
    r.alpha_bound = 2 * std::asin(ratio);
    EXPECT_LE(r.alpha, r.alpha_bound);
  }
  return r;
}

// A random plane through a point well inside the ellipsoid (at most half way to the surface).
Pose random_plane_in_ellipsoid(std::mt19937& g, const Vector3d& axes) {
  std::uniform_real_distribution<double> u(-1, 1);
  Vector3d p;
  do p = Vector3d(u(g), u(g), u(g));
  while (p.norm() > 1);
  return make_pose(random_rotation(g), 0.5 * axes.cwiseProduct(p));
}

struct Worst {
  double area = 0, band = 0, centroid = 0, mu_rel = 0, alpha = 0;
  double area_ratio = 0, centroid_ratio = 0, mu_ratio = 0, alpha_ratio = 0;  // largest error / bound
  int alpha_checks = 0;
};

Worst ellipsoid_errors(const Vector3d& axes, int n, int poses, unsigned seed) {
  const TriMesh mesh = core::ellipsoid(axes.x(), axes.y(), axes.z(), n);
  TriMesh unit = mesh;  // the sphere mesh it is the image of
  for (auto& v : unit.vertices) {
    v = v.cwiseQuotient(axes);
    EXPECT_NEAR(v.squaredNorm(), 1, 1e-12);  // vertices on the ellipsoid
  }
  const double r_in = unit_inradius(unit);
  slicing::PlaneSlicer slicer(mesh);
  std::mt19937 g(seed);
  Worst w;
  for (int i = 0; i < poses; ++i) {
    const Pose T = random_plane_in_ellipsoid(g, axes);
    SCOPED_TRACE("pose " + std::to_string(i));
    const auto e = ellipsoid_section(axes, T), ei = ellipsoid_section(r_in * axes, T);
    EXPECT_TRUE(e && ei);
    if (!e || !ei) continue;
    const Section s = slicer.slice(T);
    EXPECT_EQ(s.loops.size(), 1u);
    check_structure(mesh, T, s);
    const EllipseErrors r = compare_with_ellipse(s, *e, *ei);
    w.area = std::max(w.area, r.area_rel);
    w.band = std::max(w.band, r.band_rel);
    w.area_ratio = std::max(w.area_ratio, r.area_rel / r.band_rel);
    w.centroid = std::max(w.centroid, r.centroid);
    w.centroid_ratio = std::max(w.centroid_ratio, r.centroid / r.centroid_bound);
    w.mu_rel = std::max(w.mu_rel, r.mu / (e->area * e->major * e->major));
    w.mu_ratio = std::max(w.mu_ratio, r.mu / r.mu_bound);
    if (r.alpha_checked) {
      w.alpha = std::max(w.alpha, r.alpha);
      w.alpha_ratio = std::max(w.alpha_ratio, r.alpha / r.alpha_bound);
      ++w.alpha_checks;
    }
  }
  return w;
}

void print(const char* what, const Worst& w) {
  std::printf("%s: worst area deficit %.3g rel (band %.3g, %.2f of it), centroid %.3g mm (%.2f of bound), mu %.3g rel (%.2f), "
              "alpha %.3g rad (%.2f, %d poses)\n",
              what, w.area, w.band, w.area_ratio, w.centroid, w.centroid_ratio, w.mu_rel, w.mu_ratio, w.alpha, w.alpha_ratio,
              w.alpha_checks);
}

// Moments scaled for comparison: m_ij relative to |area| * L^(i+j).
void expect_same_moments(const moments::Moments& a, const moments::Moments& b, double L, double rel) {
  const double A = std::max(std::abs(a.area()), std::abs(b.area()));
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      EXPECT_NEAR(a.m[i][j], b.m[i][j], rel * A * std::pow(L, i + j)) << "m" << i << j;
      EXPECT_NEAR(a.mu[i][j], b.mu[i][j], rel * A * std::pow(L, i + j)) << "mu" << i << j;
    }
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TEST(Slicing, EllipsoidSectionsMatchTheExactEllipse) {
  const Vector3d axes(30, 20, 12);
  const Worst w = ellipsoid_errors(axes, 16, 40, 1);
  EXPECT_GT(w.alpha_checks, 20);  // most random sections are elongated enough to have an orientation
  print("ellipsoid n=16", w);
}

TEST(Slicing, SphereSectionsMatchTheExactCircle) {
  const double radius = 15;
  const TriMesh mesh = scaled_sphere(12, radius);
  const double r_in = unit_inradius(core::geodesic_sphere(12));
  slicing::PlaneSlicer slicer(mesh);
  std::mt19937 g(2);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst = 0, band = 0;
  for (int i = 0; i < 30; ++i) {
    const Vector3d o(0.4 * radius * u(g), 0.4 * radius * u(g), 0.4 * radius * u(g));
    const Pose T = make_pose(random_rotation(g), o);
    const auto e = ellipsoid_section(Vector3d::Constant(radius), T), ei = ellipsoid_section(Vector3d::Constant(r_in * radius), T);
    ASSERT_TRUE(e && ei);
    // The truth for a sphere in plain terms: a disc of radius sqrt(r^2 - d^2) about the foot of
    // the centre.
    const double d = T.linear().col(2).dot(-o);
    EXPECT_NEAR(e->area, M_PI * (radius * radius - d * d), 1e-9 * e->area);
    EXPECT_NEAR((e->centroid - (T.inverse() * Vector3d::Zero()).head<2>()).norm(), 0, 1e-9);
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 1u);
    check_structure(mesh, T, s);
    const EllipseErrors r = compare_with_ellipse(s, *e, *ei);
    EXPECT_FALSE(r.alpha_checked);  // a circle has no orientation
    worst = std::max(worst, r.area_rel);
    band = std::max(band, r.band_rel);
  }
  std::printf("sphere n=12: worst area deficit %.3g rel (band %.3g)\n", worst, band);
}

TEST(Slicing, ErrorShrinksWithResolution) {
  // Area error ~ h^2: about four times smaller each time n doubles.
  const Vector3d axes(25, 18, 14);
  const Worst w6 = ellipsoid_errors(axes, 6, 15, 3), w12 = ellipsoid_errors(axes, 12, 15, 3), w24 = ellipsoid_errors(axes, 24, 15, 3);
  print("ellipsoid n=6", w6);
  print("ellipsoid n=12", w12);
  print("ellipsoid n=24", w24);
  EXPECT_LT(w12.area, w6.area / 3);
  EXPECT_LT(w24.area, w12.area / 3);
  EXPECT_LT(w24.mu_rel, w6.mu_rel / 9);
  EXPECT_GT(w6.area, 0);
}

TEST(Slicing, TorusMeridianPlaneThroughVerticesGivesTwoRegularPolygons) {
  // The plane y = 0 holds the vertex ring of the meridian u = 0 (and, to round-off, u = pi):
  // the section is two regular n_minor-gons of radius r centred at x = +-R.
  const double R = 20, r = 6;
  const int nu = 48, nv = 24;
  const TriMesh mesh = core::torus(R, r, nu, nv);
  slicing::PlaneSlicer slicer(mesh);
  Matrix3d Rm;
  Rm << Vector3d::UnitX(), Vector3d::UnitZ(), -Vector3d::UnitY();  // plane x = X, y = Z, normal -Y
  const Pose T = make_pose(Rm, Vector3d::Zero());
  const Section s = slicer.slice(T);
  ASSERT_EQ(s.loops.size(), 2u);
  check_structure(mesh, T, s);
  const double polygon = nv / 2.0 * r * r * std::sin(2 * M_PI / nv);
  std::vector<double> xs;
  for (const auto& l : s.loops) {
    EXPECT_NEAR(signed_area(l), polygon, 1e-12 * polygon);  // both outer: counter-clockwise
    const auto M = moments::moments_of(std::span(&l, 1));
    EXPECT_NEAR(std::abs(M.xg()), R, 1e-12 * R);
    EXPECT_NEAR(M.yg(), 0, 1e-12 * R);
    xs.push_back(M.xg());
  }
  EXPECT_NEAR(xs[0] + xs[1], 0, 1e-12 * R);
  EXPECT_NEAR(moments::moments_of(s).area(), 2 * polygon, 1e-12 * polygon);
}

TEST(Slicing, TorusMeridianPlanesGiveTwoDiscs) {
  // Any plane through the axis cuts the exact torus in two discs of radius r at distance R;
  // the surface normal lies in the plane (beta = 90 deg), so the section's boundary is within
  // the mesh's distance g from the surface of the circle's: |dA| <= 2 pi r g.
  const double R = 20, r = 6;
  const TriMesh mesh = core::torus(R, r, 64, 32);
  const double band = 2 * M_PI * r * torus_gap(mesh, R, r);
  slicing::PlaneSlicer slicer(mesh);
  double worst = 0;
  for (double u : {0.03, 0.3, 1.0, 2.2, 4.0}) {
    const Vector3d radial(std::cos(u), std::sin(u), 0);
    Matrix3d Rm;
    Rm << radial, Vector3d::UnitZ(), radial.cross(Vector3d::UnitZ());
    const Pose T = make_pose(Rm, Vector3d(0, 0, 0.01 * u));  // origin on the axis
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 2u) << u;
    check_structure(mesh, T, s);
    for (const auto& l : s.loops) {
      const auto M = moments::moments_of(std::span(&l, 1));
      EXPECT_GT(M.area(), 0);
      EXPECT_NEAR(M.area(), M_PI * r * r, band) << u;
      EXPECT_NEAR(std::abs(M.xg()), R, band * r / M.area()) << u;
      EXPECT_NEAR(M.yg(), -0.01 * u, band * r / M.area()) << u;
      worst = std::max(worst, std::abs(M.area() - M_PI * r * r) / band);
    }
  }
  std::printf("torus meridian discs: area error up to %.2f of the band bound\n", worst);
}

TEST(Slicing, TorusEquatorThroughVertexRingsGivesExactAnnulus) {
  // z = 0 holds the vertex rings v = 0 and (to round-off) v = pi: regular n_major-gons of
  // radius R + r (outer, counter-clockwise) and R - r (hole, clockwise).
  const double R = 20, r = 6;
  const int nu = 40, nv = 16;
  const TriMesh mesh = core::torus(R, r, nu, nv);
  slicing::PlaneSlicer slicer(mesh);
  const Pose T = Pose::Identity();
  const Section s = slicer.slice(T);
  ASSERT_EQ(s.loops.size(), 2u);
  check_structure(mesh, T, s);
  const double k = nu / 2.0 * std::sin(2 * M_PI / nu);
  std::vector<double> areas = {signed_area(s.loops[0]), signed_area(s.loops[1])};
  std::sort(areas.begin(), areas.end());
  EXPECT_NEAR(areas[0], -k * (R - r) * (R - r), 1e-12 * k * R * R);
  EXPECT_NEAR(areas[1], k * (R + r) * (R + r), 1e-12 * k * R * R);
  const auto M = moments::moments_of(s);
  EXPECT_NEAR(M.area(), k * 4 * R * r, 1e-12 * k * R * R);
  EXPECT_NEAR(M.xg(), 0, 1e-12 * R);
  EXPECT_NEAR(M.yg(), 0, 1e-12 * R);
}

TEST(Slicing, TorusHorizontalPlanesGiveTheExactAnnulus) {
  // z = c: the annulus between radii R -+ w, w = sqrt(r^2 - c^2), area 4 pi R w; the plane
  // meets the tube at sin(beta) = w / r, so the boundaries are within g r / w of the circles.
  const double R = 20, r = 6;
  const TriMesh mesh = core::torus(R, r, 96, 32);
  const double g = torus_gap(mesh, R, r);
  slicing::PlaneSlicer slicer(mesh);
  double worst = 0;
  for (double c : {0.37, -1.9, 3.3}) {
    const double w = std::sqrt(r * r - c * c), gw = g / (w / r);
    const Pose T = make_pose(Matrix3d::Identity(), Vector3d(0.5, -0.25, c));
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 2u) << c;
    check_structure(mesh, T, s);
    std::vector<double> a = {signed_area(s.loops[0]), signed_area(s.loops[1])};
    std::sort(a.begin(), a.end());
    EXPECT_NEAR(a[0], -M_PI * (R - w) * (R - w), 2 * M_PI * (R - w) * gw) << "hole, clockwise";
    EXPECT_NEAR(a[1], M_PI * (R + w) * (R + w), 2 * M_PI * (R + w) * gw) << "outer, counter-clockwise";
    const auto M = moments::moments_of(s);
    EXPECT_NEAR(M.area(), 4 * M_PI * R * w, 4 * M_PI * R * gw);
    EXPECT_NEAR(M.xg(), -0.5, 4 * M_PI * R * gw * (R + r) / M.area());
    EXPECT_NEAR(M.yg(), 0.25, 4 * M_PI * R * gw * (R + r) / M.area());
    worst = std::max(worst, std::abs(M.area() - 4 * M_PI * R * w) / (4 * M_PI * R * gw));
  }
  std::printf("torus horizontal annuli: area error up to %.2f of the band bound (gap %.3g mm)\n", worst, g);
}

namespace {
// Area and centroid of a torus section by a tilted plane through the axis region, by rays from
// the point where the plane meets the axis: along each ray the inside is one interval
// [rho1, rho2] of F = (sqrt(X^2 + Y^2) - R)^2 + Z^2 - r^2 <= 0, found by bisection; the
// periodic trapezoidal rule in the angle converges spectrally.
struct RaySection {
  double outer, hole;  // signed areas of the outer loop (> 0) and of the hole (< 0)
  V2 centroid;
  double min_sin;      // along both boundaries
};

RaySection torus_section_by_rays(double R, double r, const Pose& T) {
  const Vector3d ex = T.linear().col(0), ey = T.linear().col(1), ez = T.linear().col(2), o = T.translation();
  const double z0 = ez.dot(o) / ez.z();
  const Vector3d P0(0, 0, z0);
  const V2 q0(ex.dot(P0 - o), ey.dot(P0 - o));
  auto X = [&](const V2& q) { return Vector3d(o + q.x() * ex + q.y() * ey); };
  auto F = [&](const Vector3d& x) { return std::pow(std::hypot(x.x(), x.y()) - R, 2) + x.z() * x.z() - r * r; };
  auto root = [&](const V2& dir, double lo, double hi) {  // F(lo) and F(hi) of opposite signs
    const bool lo_out = F(X(q0 + lo * dir)) > 0;
    for (int it = 0; it < 100; ++it) {
      const double mid = (lo + hi) / 2;
      ((F(X(q0 + mid * dir)) > 0) == lo_out ? lo : hi) = mid;
    }
    return (lo + hi) / 2;
  };
  const int N = 2048;
  RaySection s{0, 0, V2::Zero(), 1};
  V2 first = V2::Zero();
  for (int k = 0; k < N; ++k) {
    const double phi = 2 * M_PI * k / N;
    const V2 dir(std::cos(phi), std::sin(phi));
    // Bracket: the ray crosses the tube's inner wall, then its outer wall.
    double a = 0, b = 0, step = r / 20;
    bool inside = false;
    for (double t = step; t < 3 * (R + r); t += step) {
      const bool in = F(X(q0 + t * dir)) <= 0;
      if (in && !inside && a == 0) a = t;
      if (!in && inside) {
        b = t;
        break;
      }
      inside = in;
    }
    EXPECT_GT(a, 0);
    EXPECT_GT(b, a);
    const double r1 = root(dir, a - step, a), r2 = root(dir, b - step, b);
    s.outer += 0.5 * r2 * r2 * 2 * M_PI / N;
    s.hole -= 0.5 * r1 * r1 * 2 * M_PI / N;
    first += (r2 * r2 * r2 - r1 * r1 * r1) / 3 * dir * 2 * M_PI / N;
    for (double rr : {r1, r2}) {
      const Vector3d x = X(q0 + rr * dir);
      const double rho = std::hypot(x.x(), x.y());
      const Vector3d n = Vector3d((rho - R) * x.x() / rho, (rho - R) * x.y() / rho, x.z()).normalized();
      s.min_sin = std::min(s.min_sin, std::sqrt(1 - n.dot(ez) * n.dot(ez)));
    }
  }
  s.centroid = q0 + first / (s.outer + s.hole);
  return s;
}
}  // namespace

TEST(Slicing, TorusTiltedPlaneGivesAnnulusWithHoleClockwise) {
  const double R = 20, r = 6;
  const TriMesh mesh = core::torus(R, r, 96, 32);
  const double g = torus_gap(mesh, R, r);
  slicing::PlaneSlicer slicer(mesh);
  for (double tilt_deg : {0.0, 4.0, 10.0}) {
    const Matrix3d Rm = Eigen::AngleAxisd(tilt_deg * M_PI / 180, Vector3d(1, 2, 0).normalized()).toRotationMatrix();
    const Pose T = make_pose(Rm, Vector3d(1.5, -0.7, 1.0));
    const RaySection truth = torus_section_by_rays(R, r, T);
    if (tilt_deg == 0) {  // the ray quadrature itself, against the annulus of z = 1
      const double w = std::sqrt(r * r - 1);
      EXPECT_NEAR(truth.outer, M_PI * (R + w) * (R + w), 1e-9 * R * R);
      EXPECT_NEAR(truth.hole, -M_PI * (R - w) * (R - w), 1e-9 * R * R);
      EXPECT_NEAR((truth.centroid - V2(-1.5, 0.7)).norm(), 0, 1e-9 * R);
    }
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 2u);
    check_structure(mesh, T, s);
    const double gw = g / truth.min_sin;
    std::vector<double> a = {signed_area(s.loops[0]), signed_area(s.loops[1])};
    std::sort(a.begin(), a.end());
    EXPECT_LT(a[0], 0);
    EXPECT_GT(a[1], 0);
    // Perimeters: at most those of the circles that hold each boundary (R -+ r over cos tilt).
    const double p_hole = 2 * M_PI * (R - r) / std::cos(tilt_deg * M_PI / 180) * 1.1, p_outer = 2 * M_PI * (R + r) / std::cos(tilt_deg * M_PI / 180) * 1.1;
    EXPECT_NEAR(a[0], truth.hole, p_hole * gw) << tilt_deg;
    EXPECT_NEAR(a[1], truth.outer, p_outer * gw) << tilt_deg;
    const auto M = moments::moments_of(s);
    EXPECT_NEAR(M.area(), truth.outer + truth.hole, (p_hole + p_outer) * gw);
    EXPECT_NEAR((V2(M.xg(), M.yg()) - truth.centroid).norm(), 0, (p_hole + p_outer) * gw * 1.5 * (R + r) / M.area());
    // The hole lies inside the outer loop.
    const auto& hole = a[0] == signed_area(s.loops[0]) ? s.loops[0] : s.loops[1];
    for (const auto& p : hole.points) EXPECT_LT((p - truth.centroid).norm(), R + r);
    std::printf("tilted torus (%.0f deg): area %.6g, truth %.6g (bound %.3g)\n", tilt_deg, M.area(), truth.outer + truth.hole,
                (p_hole + p_outer) * gw);
  }
}

TEST(Slicing, HollowSphereGivesARing) {
  const double ro = 20, ri = 10;
  const Vector3d center(1, -2, 0.5);
  TriMesh mesh = scaled_sphere(12, ro, center);
  TriMesh inner = scaled_sphere(8, ri, center);
  core::flip_faces(inner);
  core::append(mesh, inner);
  EXPECT_NEAR(mesh.signed_volume(), 4.0 / 3 * M_PI * (ro * ro * ro - ri * ri * ri), 0.02 * 4.0 / 3 * M_PI * ro * ro * ro);
  // Each sphere mesh lies between its inscribed ball (radius r_in r) and its sphere, so each loop
  // lies between two exact circles; the ring polygon differs from the exact ring by at most the
  // two deficits, which bounds the centroid's move.
  const double io = unit_inradius(core::geodesic_sphere(12)) * ro, ii = unit_inradius(core::geodesic_sphere(8)) * ri;
  slicing::PlaneSlicer slicer(mesh);
  std::mt19937 g(4);
  for (int i = 0; i < 10; ++i) {
    const double d = 0.5 * ri * i / 10;  // distance of the plane from the centre
    const Matrix3d Rm = random_rotation(g);
    const Pose T = make_pose(Rm, center + d * Rm.col(2) + 3.0 * Rm.col(0));
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 2u);
    check_structure(mesh, T, s);
    auto disc = [&](double rad) { return M_PI * (rad * rad - d * d); };
    std::vector<double> a = {signed_area(s.loops[0]), signed_area(s.loops[1])};
    std::sort(a.begin(), a.end());
    EXPECT_LE(-a[0], disc(ri) * (1 + 1e-12)) << "hole, clockwise";
    EXPECT_GE(-a[0], disc(ii) * (1 - 1e-12));
    EXPECT_LE(a[1], disc(ro) * (1 + 1e-12)) << "outer, counter-clockwise";
    EXPECT_GE(a[1], disc(io) * (1 - 1e-12));
    const auto M = moments::moments_of(s);
    EXPECT_NEAR(M.area(), a[0] + a[1], 1e-12 * M.area());
    const double D = (disc(ro) - a[1]) + (disc(ri) + a[0]);
    const V2 c = (T.inverse() * center).head<2>();
    EXPECT_LE((V2(M.xg(), M.yg()) - c).norm(), D * std::sqrt(ro * ro - d * d) / M.area() + 1e-12 * ro);
  }
}

TEST(Slicing, PlanesThroughVerticesOfAnOctahedron) {
  // |x| + |y| + |z| <= s: z = t cuts the square |x| + |y| <= s - |t| (area 2 (s - |t|)^2,
  // mu20 = mu02 = (s - |t|)^4 / 3); the plane x = y cuts |a| sqrt(2) + |z| <= s (area sqrt(2) s^2).
  // These planes hold vertices and whole edges of the mesh; the flat subdivision adds more.
  const double s = 10;
  for (const TriMesh& mesh : {octahedron(s), subdivide(octahedron(s)), subdivide(subdivide(octahedron(s)))}) {
    slicing::PlaneSlicer slicer(mesh);
    slicing::CgalReferenceSlicer cgal(mesh);
    for (double t : {0.0, s / 2, -s / 4, s / 8 * 3}) {
      SCOPED_TRACE("faces " + std::to_string(mesh.faces.size()) + ", z = " + std::to_string(t));
      const Pose T = make_pose(Matrix3d::Identity(), Vector3d(0, 0, t));
      const Section sec = slicer.slice(T);
      ASSERT_EQ(sec.loops.size(), 1u);
      check_structure(mesh, T, sec);
      const auto M = moments::moments_of(sec);
      const double e = s - std::abs(t);
      EXPECT_NEAR(M.area(), 2 * e * e, 1e-12 * s * s);
      EXPECT_NEAR(M.xg(), 0, 1e-12 * s);
      EXPECT_NEAR(M.yg(), 0, 1e-12 * s);
      EXPECT_NEAR(M.mu[2][0], std::pow(e, 4) / 3, 1e-12 * std::pow(s, 4));
      EXPECT_NEAR(M.mu[0][2], std::pow(e, 4) / 3, 1e-12 * std::pow(s, 4));
      EXPECT_NEAR(M.mu[1][1], 0, 1e-12 * std::pow(s, 4));
      const Section ref = cgal.slice(T);
      ASSERT_EQ(ref.loops.size(), 1u);
      expect_same_moments(M, moments::moments_of(ref), s, 1e-12);
    }
    // The plane x = y through the vertices (0, 0, +-s) and the midpoints of edges.
    Matrix3d Rm;
    Rm << Vector3d(1, 1, 0).normalized(), Vector3d::UnitZ(), Vector3d(1, -1, 0).normalized();
    const Pose T = make_pose(Rm, Vector3d::Zero());
    const Section sec = slicer.slice(T);
    ASSERT_EQ(sec.loops.size(), 1u);
    check_structure(mesh, T, sec);
    EXPECT_NEAR(moments::moments_of(sec).area(), std::sqrt(2.0) * s * s, 1e-12 * s * s);
    // A plane through the top vertex only touches the solid: nothing, or loops of zero area.
    const Section top = slicer.slice(make_pose(Matrix3d::Identity(), Vector3d(0, 0, s)));
    EXPECT_NEAR(moments::moments_of(top).area(), 0, 1e-20 * s * s);
  }
}

TEST(Slicing, PlanesThroughVerticesEdgesAndFacesOfACube) {
  // [0, 10]^3, each face split into 4 x 4 x 2 triangles: vertex rings at multiples of 2.5.
  const double s = 10;
  const TriMesh mesh = subdivide(subdivide(cube(s)));
  ASSERT_NEAR(mesh.signed_volume(), s * s * s, 1e-9);
  slicing::PlaneSlicer slicer(mesh);
  slicing::CgalReferenceSlicer cgal(mesh);
  for (int axis = 0; axis < 3; ++axis)
    for (double t : {2.5, 5.0, 3.1}) {
      SCOPED_TRACE("axis " + std::to_string(axis) + " at " + std::to_string(t));
      const Matrix3d Rm = frame_with_normal(Vector3d::Unit(axis));
      const Pose P = make_pose(Rm, t * Vector3d::Unit(axis));
      const Section sec = slicer.slice(P);
      ASSERT_EQ(sec.loops.size(), 1u);
      check_structure(mesh, P, sec);
      const auto M = moments::moments_of(sec);
      EXPECT_NEAR(M.area(), s * s, 1e-12 * s * s);
      // The centroid: the square's centre (5, 5) seen in the plane's frame.
      const Vector3d c3 = P.inverse() * Vector3d(5, 5, 5);
      EXPECT_NEAR((V2(M.xg(), M.yg()) - c3.head<2>()).norm(), 0, 1e-12 * s);
      EXPECT_NEAR(M.mu[2][0] + M.mu[0][2], 2 * std::pow(s, 4) / 12, 1e-12 * std::pow(s, 4));  // polar moment, any frame
      expect_same_moments(M, moments::moments_of(cgal.slice(P)), s, 1e-12);
    }
  // The diagonal plane x = y holds two vertical edges and vertices along the faces' diagonals.
  Matrix3d Rm;
  Rm << Vector3d(1, 1, 0).normalized(), Vector3d::UnitZ(), Vector3d(1, -1, 0).normalized();
  const Pose D = make_pose(Rm, Vector3d::Zero());
  const Section diag = slicer.slice(D);
  ASSERT_EQ(diag.loops.size(), 1u);
  check_structure(mesh, D, diag);
  EXPECT_NEAR(moments::moments_of(diag).area(), std::sqrt(2.0) * s * s, 1e-12 * s * s);
  // The plane of the top face: its vertices count as above, so the section is the limit from
  // below, the full square, made of the side faces' segments.
  const Pose top = make_pose(Matrix3d::Identity(), Vector3d(0, 0, s));
  const Section st = slicer.slice(top);
  ASSERT_EQ(st.loops.size(), 1u);
  check_structure(mesh, top, st);
  EXPECT_NEAR(moments::moments_of(st).area(), s * s, 1e-12 * s * s);
  // The plane of the bottom face: every vertex on or above it, so nothing is below: empty.
  EXPECT_TRUE(slicer.slice(Pose::Identity()).empty());
}

TEST(Slicing, GeodesicSphereCutThroughItsEquatorVertices) {
  // The icosahedron's corners (+-1, +-phi, 0) and the grid points between (p, 0, -1) and
  // (p, 0, 1) lie exactly on z = 0 (and the like on x = 0, y = 0). The section there must be
  // one closed loop whose area is the limit of the areas just above and below.
  const double radius = 12;
  const TriMesh mesh = scaled_sphere(8, radius);
  int on_plane = 0;
  for (const auto& v : mesh.vertices) on_plane += v.z() == 0;
  ASSERT_GE(on_plane, 8) << "the test needs vertices exactly on the plane";
  slicing::PlaneSlicer slicer(mesh);
  slicing::CgalReferenceSlicer cgal(mesh);
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE("axis " + std::to_string(axis));
    const Matrix3d Rm = frame_with_normal(Vector3d::Unit(axis));
    const Pose T = make_pose(Rm, Vector3d::Zero());
    const Section s = slicer.slice(T);
    ASSERT_EQ(s.loops.size(), 1u);
    check_structure(mesh, T, s);
    const auto M = moments::moments_of(s);
    const double eps = 1e-9 * radius;
    const double above = moments::moments_of(slicer.slice(make_pose(Rm, eps * Rm.col(2)))).area();
    const double below = moments::moments_of(slicer.slice(make_pose(Rm, -eps * Rm.col(2)))).area();
    // dA/dd is 2 pi d on the sphere (zero at the equator) plus the polyhedron's kinks, O(P).
    EXPECT_NEAR(M.area(), above, 2 * M_PI * radius * eps * 10);
    EXPECT_NEAR(M.area(), below, 2 * M_PI * radius * eps * 10);
    EXPECT_GT(M.area(), 0.97 * M_PI * radius * radius);
    EXPECT_LE(M.area(), M_PI * radius * radius);
    EXPECT_NEAR(M.xg(), 0, 1e-9 * radius);  // the mesh is symmetric about the plane's axes
    EXPECT_NEAR(M.yg(), 0, 1e-9 * radius);
    const Section ref = cgal.slice(T);
    ASSERT_EQ(ref.loops.size(), 1u);
    expect_same_moments(M, moments::moments_of(ref), radius, 1e-9);
  }
}

TEST(Slicing, PlaneThatMissesGivesEmptySection) {
  const TriMesh mesh = scaled_sphere(6, 10);
  slicing::PlaneSlicer slicer(mesh);
  std::mt19937 g(6);
  for (int i = 0; i < 20; ++i) {
    const Matrix3d Rm = random_rotation(g);
    // Just outside the circumscribed sphere (the vertices are at distance 10 exactly).
    const Section s = slicer.slice(make_pose(Rm, (10 * (1 + 1e-9) + i) * Rm.col(2) + 5 * Rm.col(0)));
    EXPECT_TRUE(s.empty());
    EXPECT_EQ(s.num_segments(), 0u);
  }
  // The section buffer is reused: a miss after a hit empties it.
  Section s = slicer.slice(Pose::Identity());
  EXPECT_FALSE(s.empty());
  slicer.slice(make_pose(Matrix3d::Identity(), Vector3d(0, 0, 11)), s);
  EXPECT_TRUE(s.empty());
}

TEST(Slicing, AgreesWithCgalAtRandomPoses) {
  struct Case {
    const char* name;
    TriMesh mesh;
  };
  std::vector<Case> cases;
  cases.push_back({"ellipsoid", core::ellipsoid(30, 20, 12, 16)});
  cases.push_back({"torus", core::torus(20, 6, 64, 24)});
  cases.push_back({"blob", core::blob(20, 0.35, 16)});
  std::mt19937 g(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const auto& c : cases) {
    slicing::PlaneSlicer slicer(c.mesh);
    slicing::CgalReferenceSlicer cgal(c.mesh);
    const Vector3d lo = c.mesh.bbox_min(), hi = c.mesh.bbox_max(), mid = (lo + hi) / 2, half = (hi - lo) / 2;
    const double L = 2 * half.norm();
    int cut = 0, multi = 0, holes = 0;
    double worst = 0;  // largest |m_ij - m_ij(CGAL)| / (|area| L^(i+j))
    for (int i = 0; i < 100; ++i) {
      SCOPED_TRACE(std::string(c.name) + " pose " + std::to_string(i));
      const Pose T = make_pose(random_rotation(g), mid + 0.7 * half.cwiseProduct(Vector3d(u(g), u(g), u(g))));
      const Section a = slicer.slice(T), b = cgal.slice(T);
      ASSERT_EQ(a.loops.size(), b.loops.size());
      if (a.empty()) continue;
      ++cut;
      multi += a.loops.size() > 1;
      if (i % 10 == 0) check_structure(c.mesh, T, a);
      const auto Ma = moments::moments_of(a), Mb = moments::moments_of(b);
      expect_same_moments(Ma, Mb, L, 1e-9);
      for (int p = 0; p <= 3; ++p)
        for (int q = 0; p + q <= 3; ++q)
          worst = std::max(worst, std::abs(Ma.m[p][q] - Mb.m[p][q]) / (std::abs(Ma.area()) * std::pow(L, p + q)));
      // Loop by loop: the same signed areas (CGAL orients by nesting, we by the face normals).
      std::vector<double> sa, sb;
      for (const auto& l : a.loops) sa.push_back(signed_area(l));
      for (const auto& l : b.loops) sb.push_back(signed_area(l));
      std::sort(sa.begin(), sa.end());
      std::sort(sb.begin(), sb.end());
      for (std::size_t k = 0; k < sa.size(); ++k) EXPECT_NEAR(sa[k], sb[k], 1e-9 * L * L);
      holes += int(std::count_if(sa.begin(), sa.end(), [](double x) { return x < 0; }));
    }
    std::printf("%s vs CGAL: %d sections cut, %d with several loops, %d holes; largest relative moment difference %.3g\n", c.name,
                cut, multi, holes, worst);
    EXPECT_GT(cut, 60) << c.name;
    if (std::string(c.name) == "torus") {
      EXPECT_GT(multi, 10) << "the torus poses should include several-loop sections";
    }
  }
}

TEST(Slicing, CopiesSliceIndependently) {
  const TriMesh mesh = core::blob(20, 0.3, 10);
  slicing::PlaneSlicer a(mesh);
  slicing::PlaneSlicer b = a;
  std::mt19937 g(10);
  for (int i = 0; i < 20; ++i) {
    const Pose T = make_pose(random_rotation(g), Vector3d(0.1 * i, -0.2 * i, 0.05 * i));
    const Section sa = a.slice(T), sb = b.slice(T);
    ASSERT_EQ(sa.loops.size(), sb.loops.size());
    const auto Ma = moments::moments_of(sa), Mb = moments::moments_of(sb);
    EXPECT_EQ(Ma.m[0][0], Mb.m[0][0]);
    EXPECT_EQ(Ma.m[1][0], Mb.m[1][0]);
    check_structure(mesh, T, sa);
  }
}

TEST(Slicing, RejectsOpenMesh) {
  TriMesh mesh = scaled_sphere(4, 10);
  mesh.faces.pop_back();
  EXPECT_THROW(slicing::PlaneSlicer{mesh}, std::invalid_argument);
  TriMesh flipped = scaled_sphere(4, 10);
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);  // one face against its neighbours
  EXPECT_THROW(slicing::PlaneSlicer{flipped}, std::invalid_argument);
}

// The remembered near faces (a slot) give the same sections as the full descent, along paths
// of small steps, slow turns and jumps, including where loops are born and vanish: a plane
// sweeping through the torus (one loop, then two, then one) and a blob's bumps.
TEST(Slicing, SlotGivesTheSameSectionsAsTheDescent) {
  for (const TriMesh& mesh : {core::torus(20, 6, 64, 24), core::blob(15, 0.3, 16)}) {
    slicing::PlaneSlicer slicer(mesh);
    const double diag = slicer.bbox_diagonal();
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    int warm_changes = 0;
    std::size_t loops_before = 0;
    for (int k = 0; k < 2000; ++k) {
      // A sweep across the object along a tilted direction, 2e-4 diag per step (within the
      // margin of 1e-3 diag, so most steps reuse the near faces), with a jump every 500 steps.
      const double s = -0.55 + 1.1 * (k % 500) / 500.0;
      Pose T = Pose::Identity();
      T.linear() = Eigen::AngleAxisd(0.3 + 1e-4 * k, Vector3d(1, 0.2, 0.1).normalized()).toRotationMatrix();
      T.translation() = s * diag * T.linear().col(2) + 2e-4 * diag * Vector3d(u(rng), u(rng), u(rng));
      Section warm, cold;
      slicer.slice(T, warm, 0);
      slicer.slice(T, cold);
      ASSERT_EQ(warm.loops.size(), cold.loops.size()) << "step " << k;
      const auto a = moments::moments_of(warm), b = moments::moments_of(cold);
      EXPECT_NEAR(a.area(), b.area(), 1e-12 * (1 + std::abs(b.area()))) << "step " << k;
      EXPECT_NEAR(a.m[1][0], b.m[1][0], 1e-12 * diag * (1 + std::abs(b.area()))) << "step " << k;
      EXPECT_NEAR(a.m[0][1], b.m[0][1], 1e-12 * diag * (1 + std::abs(b.area()))) << "step " << k;
      warm_changes += k > 0 && warm.loops.size() != loops_before;
      loops_before = warm.loops.size();
    }
    EXPECT_GT(warm_changes, 2);  // the sweeps did see loops appear and vanish
  }
}
