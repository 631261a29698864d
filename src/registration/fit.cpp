// The fit measure (fit.hpp): symmetric contour distances and the Dice overlap of two
// sections. Boost.Geometry (header-only) for the exact intersection area, in this unit only.
#include "usvs/registration/fit.hpp"

#include <algorithm>
#include <boost/geometry.hpp>
#include <boost/geometry/geometries/point_xy.hpp>
#include <boost/geometry/geometries/polygon.hpp>
#include <boost/geometry/geometries/multi_polygon.hpp>
#include <cmath>
#include <limits>

#include "usvs/core/polygon.hpp"

namespace usvs::registration {

namespace bg = boost::geometry;

namespace {
using Point = bg::model::d2::point_xy<double>;
using Polygon = bg::model::polygon<Point, false, false>;  // counter-clockwise outers, open rings
using Region = bg::model::multi_polygon<Polygon>;


// The region of a section: each counter-clockwise loop a polygon, each clockwise loop a hole
// of the smallest outer loop that encloses it (conventions.md's orientation).
Region region_of(const core::Section& s) {
  const std::size_t n = s.loops.size();
  std::vector<double> a(n);
  for (std::size_t i = 0; i < n; ++i) a[i] = core::signed_area(s.loops[i].points);
  Region r;
  std::vector<int> index(n, -1);
  auto ring = [](const core::Loop& l) {
    Polygon::ring_type out;
    for (const auto& p : l.points) out.emplace_back(p.x(), p.y());
    return out;
  };
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] > 0 && s.loops[i].points.size() >= 3) {
      index[i] = int(r.size());
      r.emplace_back();
      r.back().outer() = ring(s.loops[i]);
    }
  for (std::size_t i = 0; i < n; ++i) {
    if (a[i] >= 0 || s.loops[i].points.size() < 3) continue;
    int parent = -1;
    for (std::size_t j = 0; j < n; ++j)
      if (index[j] >= 0 && a[j] > -a[i] && (parent < 0 || a[j] < a[parent]) && core::contains(s.loops[j].points, s.loops[i].points.front()))
        parent = int(j);
    if (parent >= 0) r[index[parent]].inners().push_back(ring(s.loops[i]));
  }
  return r;
}

double net_area(const core::Section& s) {
  double a = 0;
  for (const auto& l : s.loops) a += core::signed_area(l.points);
  return a;
}

// The area of A ∩ B by even-odd sampling on a grid of cells `cell` wide (the fallback when
// Boost.Geometry refuses an input it finds invalid, e.g. a self-touching loop).
double common_area_sampled(const core::Section& A, const core::Section& B, double cell) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  for (const auto* s : {&A, &B})
    for (const auto& l : s->loops)
      for (const auto& p : l.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  double area = 0;
  for (double y = lo.y() + cell / 2; y < hi.y(); y += cell) {
    // The even-odd crossings of the scan line with each section, then the overlap of their spans.
    auto spans = [&](const core::Section& s) {
      std::vector<double> x;
      for (const auto& l : s.loops)
        for (std::size_t i = 0, j = l.points.size() - 1; i < l.points.size(); j = i++) {
          const auto &p = l.points[i], &q = l.points[j];
          if ((p.y() > y) != (q.y() > y)) x.push_back(p.x() + (y - p.y()) * (q.x() - p.x()) / (q.y() - p.y()));
        }
      std::sort(x.begin(), x.end());
      return x;
    };
    const auto a = spans(A), b = spans(B);
    for (std::size_t i = 0; i + 1 < a.size(); i += 2)
      for (std::size_t j = 0; j + 1 < b.size(); j += 2) area += std::max(0.0, std::min(a[i + 1], b[j + 1]) - std::max(a[i], b[j])) * cell;
  }
  return area;
}

double common_area(const core::Section& A, const core::Section& B) {
  try {
    Region a = region_of(A), b = region_of(B), c;
    bg::correct(a);
    bg::correct(b);
    if (bg::is_valid(a) && bg::is_valid(b)) {
      bg::intersection(a, b, c);
      return bg::area(c);
    }
  } catch (const std::exception&) {
    // falls through to sampling
  }
  double extent = 0;
  for (const auto* s : {&A, &B})
    for (const auto& l : s->loops)
      for (const auto& p : l.points) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  return common_area_sampled(A, B, std::max(1e-3, extent / 2000));
}

// Distances from points along `from` (its vertices and every sample_mm along its segments) to
// the nearest segment of `to`.
void distances(const core::Section& from, const core::Section& to, double sample_mm, std::vector<double>& out) {
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segs;
  for (const auto& l : to.loops)
    for (std::size_t k = 0; k < l.points.size(); ++k) segs.emplace_back(l.points[k], l.points[(k + 1) % l.points.size()]);
  auto nearest = [&](const Eigen::Vector2d& p) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [a, b] : segs) {
      const Eigen::Vector2d ab = b - a;
      const double L2 = ab.squaredNorm();
      const double t = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
      best = std::min(best, (a + t * ab - p).squaredNorm());
    }
    return std::sqrt(best);
  };
  for (const auto& l : from.loops)
    for (std::size_t k = 0; k < l.points.size(); ++k) {
      const Eigen::Vector2d a = l.points[k], b = l.points[(k + 1) % l.points.size()];
      const int n = std::max(1, int(std::ceil((b - a).norm() / sample_mm)));
      for (int i = 0; i < n; ++i) out.push_back(nearest(a + (b - a) * (double(i) / n)));
    }
}
}  // namespace

PlaneFit plane_fit(const core::Section& intraop, const core::Section& preop, double sample_mm) {
  PlaneFit f;
  f.area_intraop_mm2 = net_area(intraop);
  f.area_preop_mm2 = net_area(preop);
  if (intraop.empty() || preop.empty()) {
    const double inf = std::numeric_limits<double>::infinity();
    f.mean_mm = f.p95_mm = f.max_mm = intraop.empty() && preop.empty() ? 0 : inf;
    f.dice = intraop.empty() && preop.empty() ? 1 : 0;
    return f;
  }
  std::vector<double> d;
  distances(intraop, preop, sample_mm, d);
  distances(preop, intraop, sample_mm, d);
  double sum = 0;
  for (double x : d) sum += x;
  f.mean_mm = sum / double(d.size());
  std::sort(d.begin(), d.end());
  f.max_mm = d.back();
  f.p95_mm = d[std::min(d.size() - 1, std::size_t(std::ceil(0.95 * double(d.size())) - 1))];
  f.area_common_mm2 = common_area(intraop, preop);
  const double total = f.area_intraop_mm2 + f.area_preop_mm2;
  f.dice = total > 0 ? 2 * f.area_common_mm2 / total : 0;
  return f;
}

double Fit::worst_p95_mm() const {
  double w = 0;
  for (const auto& p : planes) w = std::max(w, p.p95_mm);
  return w;
}

double Fit::worst_dice() const {
  double w = 1;
  for (const auto& p : planes) w = std::min(w, p.dice);
  return w;
}

Fit fit_sections(const std::vector<core::Section>& intraop, const std::vector<core::Section>& preop, double pixel_mm,
                 const FitTolerance& tol) {
  Fit f;
  const std::size_t n = std::min<std::size_t>({intraop.size(), preop.size(), 3});
  for (std::size_t i = 0; i < n; ++i) f.planes[i] = plane_fit(intraop[i], preop[i]);
  f.measured = n > 0;
  f.gated = pixel_mm >= 0;
  if (f.gated) {
    f.p95_tolerance_mm = std::max(tol.min_p95_mm, tol.k_p95 * pixel_mm);
    f.min_dice = tol.min_dice;
    f.max_uncertainty_mm = tol.max_uncertainty_mm;
    f.max_uncertainty_deg = tol.max_uncertainty_deg;
    for (std::size_t i = 0; i < n; ++i)
      f.within = f.within && f.planes[i].p95_mm <= f.p95_tolerance_mm && f.planes[i].dice >= tol.min_dice;
  }
  return f;
}

}  // namespace usvs::registration
