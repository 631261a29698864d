// Fields of view and sections clipped by them (docs/field-of-view.md).
#include "usvs/features/field_of_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "usvs/core/errors.hpp"

namespace usvs::features {

namespace {
// A point counts as on the boundary of W or of S within this distance (mm): far below any
// image resolution, far above the round-off of coordinates of a few hundred mm.
constexpr double kOnTol = 1e-9;

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
Eigen::Vector2d left_of(const Eigen::Vector2d& d) { return {-d.y(), d.x()}; }

// The fan's directions: angle t (from +x, counter-clockwise) of its right edge (the +x side)
// and of its left edge; the depth axis +y is t = pi/2.
double fan_t_right(const FieldOfView& w) { return M_PI / 2 - w.half_angle; }
double fan_t_left(const FieldOfView& w) { return M_PI / 2 + w.half_angle; }

// W is the intersection of constraints g_k(p) >= 0 with g_k a distance (mm). Returns the
// smallest g_k at p (positive inside) and, in `outward`, the outward normal of that constraint.
double margin(const FieldOfView& w, const Eigen::Vector2d& p, Eigen::Vector2d* outward) {
  double best = INFINITY;
  Eigen::Vector2d n(0, -1);
  auto consider = [&](double g, const Eigen::Vector2d& out) {
    if (g < best) {
      best = g;
      n = out;
    }
  };
  if (w.shape == FieldOfView::Shape::rect) {
    consider(p.x() - w.xmin, {-1, 0});
    consider(w.xmax - p.x(), {1, 0});
    consider(p.y() - w.ymin, {0, -1});
    consider(w.ymax - p.y(), {0, 1});
  } else if (w.shape == FieldOfView::Shape::fan) {
    const Eigen::Vector2d q = p - Eigen::Vector2d(w.apex_x, w.apex_y);
    const double r = q.norm();
    const Eigen::Vector2d radial = r > 0 ? Eigen::Vector2d(q / r) : Eigen::Vector2d(0, 1);
    consider(w.r_max - r, radial);
    if (w.r_min > 0) consider(r - w.r_min, -radial);
    // Inward normals of the two edges' lines (the wedge is their intersection for half_angle <= pi/2).
    const double c = std::cos(w.half_angle), s = std::sin(w.half_angle);
    const Eigen::Vector2d in_right(-c, s), in_left(c, s);
    consider(q.dot(in_right), -in_right);
    consider(q.dot(in_left), -in_left);
  }
  if (outward) *outward = n;
  return best;
}

// Parameters t in (0, 1) where the segment A + t d crosses a curve of W's boundary, appended to
// ts: the line of each straight border piece (the rectangle's sides, the fan's edges) and the
// circle of each arc (the fan's radii).
void crossings_with_w(const std::vector<BorderPiece>& border, const Eigen::Vector2d& A, const Eigen::Vector2d& d,
                      std::vector<double>& ts) {
  auto add = [&](double t) {
    if (t > 0 && t < 1) ts.push_back(t);
  };
  for (const BorderPiece& P : border) {
    if (!P.arc) {
      const Eigen::Vector2d e = P.b - P.a;
      const double den = cross(e, d);
      if (den != 0) add(-cross(e, A - P.a) / den);
      continue;
    }
    const Eigen::Vector2d q = A - P.centre;
    const double a = d.squaredNorm(), b = 2 * q.dot(d), c = q.squaredNorm() - P.radius * P.radius, disc = b * b - 4 * a * c;
    if (disc < 0 || a == 0) continue;
    const double h = -0.5 * (b + std::copysign(std::sqrt(disc), b));  // stable roots h/a and c/h
    add(h / a);
    if (h != 0) add(c / h);
  }
}

// Winding number of the section's loops about m; `on` is set when m lies within kOnTol of a
// segment of the section.
int winding(const core::Section& s, const Eigen::Vector2d& m, bool& on) {
  int wn = 0;
  on = false;
  for (const auto& l : s.loops) {
    const std::size_t k = l.points.size();
    for (std::size_t i = 0; i < k; ++i) {
      const Eigen::Vector2d& a = l.points[i];
      const Eigen::Vector2d& b = l.points[(i + 1) % k];
      const Eigen::Vector2d ab = b - a;
      if (!on && m.x() >= std::min(a.x(), b.x()) - kOnTol && m.x() <= std::max(a.x(), b.x()) + kOnTol &&
          m.y() >= std::min(a.y(), b.y()) - kOnTol && m.y() <= std::max(a.y(), b.y()) + kOnTol) {
        const double L2 = ab.squaredNorm();
        const double t = L2 > 0 ? std::clamp((m - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
        if ((a + t * ab - m).squaredNorm() <= kOnTol * kOnTol) on = true;
      }
      if (a.y() <= m.y()) {
        if (b.y() > m.y() && cross(ab, m - a) > 0) ++wn;
      } else if (b.y() <= m.y() && cross(ab, m - a) < 0) {
        --wn;
      }
    }
  }
  return wn;
}

// Parameters u in (0, 1) where the border piece P crosses the section's segments.
void crossings_with_s(const BorderPiece& P, const core::Section& s, std::vector<double>& us) {
  for (const auto& l : s.loops) {
    const std::size_t k = l.points.size();
    for (std::size_t i = 0; i < k; ++i) {
      const Eigen::Vector2d& A = l.points[i];
      const Eigen::Vector2d d = l.points[(i + 1) % k] - A;
      if (!P.arc) {
        const Eigen::Vector2d e = P.b - P.a;
        const double den = cross(e, d);
        if (den == 0) continue;
        const double u = cross(A - P.a, d) / den, t = cross(A - P.a, e) / den;
        if (t >= 0 && t <= 1 && u > 0 && u < 1) us.push_back(u);
        continue;
      }
      const Eigen::Vector2d q = A - P.centre;
      const double a = d.squaredNorm(), b = 2 * q.dot(d), c = q.squaredNorm() - P.radius * P.radius;
      const double disc = b * b - 4 * a * c;
      if (disc < 0 || a == 0) continue;
      const double h = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      for (const double t : {h / a, h != 0 ? c / h : -1.0}) {
        if (!(t >= 0 && t <= 1)) continue;
        const Eigen::Vector2d p = q + t * d;
        double phi = std::atan2(p.y(), p.x());
        // The fan's arcs lie in angles [0, pi]; bring phi next to them.
        if (phi < -M_PI / 2) phi += 2 * M_PI;
        const double u = (phi - P.t0) / (P.t1 - P.t0);
        if (u > 0 && u < 1) us.push_back(u);
      }
    }
  }
}

BorderPiece sub_piece(const BorderPiece& P, double u0, double u1) {
  BorderPiece q = P;
  if (P.arc) {
    q.t0 = P.t0 + u0 * (P.t1 - P.t0);
    q.t1 = P.t0 + u1 * (P.t1 - P.t0);
  }
  q.a = u0 == 0 ? P.a : P.at(u0);
  q.b = u1 == 1 ? P.b : P.at(u1);
  return q;
}

double parse_number(const std::string& s, const std::string& what, const std::string& spec) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    throw core::InputError(what + ": '" + spec + "': '" + s + "' is not a finite number");
  return v;
}
}  // namespace

FieldOfView FieldOfView::rect(double xmin, double xmax, double ymin, double ymax) {
  if (!(std::isfinite(xmin) && std::isfinite(xmax) && std::isfinite(ymin) && std::isfinite(ymax)) || !(xmin < xmax) ||
      !(ymin < ymax))
    throw std::invalid_argument("a rectangle field of view needs finite XMIN < XMAX and YMIN < YMAX");
  FieldOfView w;
  w.shape = Shape::rect;
  w.xmin = xmin;
  w.xmax = xmax;
  w.ymin = ymin;
  w.ymax = ymax;
  return w;
}

FieldOfView FieldOfView::fan(double apex_x, double apex_y, double half_angle, double r_min, double r_max) {
  if (!(std::isfinite(apex_x) && std::isfinite(apex_y) && std::isfinite(r_max)) || !(half_angle > 0 && half_angle <= M_PI / 2) ||
      !(r_min >= 0) || !(r_min < r_max))
    throw std::invalid_argument("a fan field of view needs a finite apex, 0 < HALF_ANGLE_DEG <= 90 and 0 <= R_MIN < R_MAX");
  FieldOfView w;
  w.shape = Shape::fan;
  w.apex_x = apex_x;
  w.apex_y = apex_y;
  w.half_angle = half_angle;
  w.r_min = r_min;
  w.r_max = r_max;
  return w;
}

bool FieldOfView::contains(const Eigen::Vector2d& p) const { return none() || margin(*this, p, nullptr) >= 0; }

std::string FieldOfView::spec() const {
  char buf[256];
  if (shape == Shape::rect)
    std::snprintf(buf, sizeof buf, "rect:%.17g,%.17g,%.17g,%.17g", xmin, xmax, ymin, ymax);
  else if (shape == Shape::fan)
    std::snprintf(buf, sizeof buf, "fan:%.17g,%.17g,%.17g,%.17g,%.17g", apex_x, apex_y, half_angle * 180 / M_PI, r_min, r_max);
  else
    return "none";
  return buf;
}

FieldOfView parse_fov(const std::string& spec, const std::string& what) {
  const std::string usage = "none, rect:XMIN,XMAX,YMIN,YMAX or fan:APEX_X,APEX_Y,HALF_ANGLE_DEG,R_MIN,R_MAX";
  if (spec == "none") return {};
  const std::size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  if (colon == std::string::npos || (kind != "rect" && kind != "fan"))
    throw core::InputError(what + ": '" + spec + "' is not " + usage);
  std::vector<double> v;
  const std::string list = spec.substr(colon + 1);
  for (std::size_t p = 0, q; p <= list.size(); p = q + 1) {
    q = list.find(',', p);
    if (q == std::string::npos) q = list.size();
    v.push_back(parse_number(list.substr(p, q - p), what, spec));
  }
  try {
    if (kind == "rect") {
      if (v.size() != 4) throw std::invalid_argument("rect takes 4 numbers XMIN,XMAX,YMIN,YMAX");
      return FieldOfView::rect(v[0], v[1], v[2], v[3]);
    }
    if (v.size() != 5) throw std::invalid_argument("fan takes 5 numbers APEX_X,APEX_Y,HALF_ANGLE_DEG,R_MIN,R_MAX");
    return FieldOfView::fan(v[0], v[1], v[2] * M_PI / 180, v[3], v[4]);
  } catch (const std::invalid_argument& e) {
    throw core::InputError(what + ": '" + spec + "': " + e.what());
  }
}

double BorderPiece::length() const { return arc ? radius * std::abs(t1 - t0) : (b - a).norm(); }

Eigen::Vector2d BorderPiece::at(double u) const {
  if (!arc) return a + u * (b - a);
  const double t = t0 + u * (t1 - t0);
  return centre + radius * Eigen::Vector2d(std::cos(t), std::sin(t));
}

double ClippedSection::border_length() const {
  double s = 0;
  for (const auto& p : border) s += p.length();
  return s;
}

double ClippedSection::contour_length() const {
  double s = 0;
  for (const auto& p : contour) s += (p.b - p.a).norm();
  return s;
}

std::vector<BorderPiece> border_of(const FieldOfView& w) {
  std::vector<BorderPiece> out;
  auto segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    BorderPiece p;
    p.a = a;
    p.b = b;
    out.push_back(p);
  };
  if (w.shape == FieldOfView::Shape::rect) {
    const Eigen::Vector2d c0(w.xmin, w.ymin), c1(w.xmax, w.ymin), c2(w.xmax, w.ymax), c3(w.xmin, w.ymax);
    segment(c0, c1);
    segment(c1, c2);
    segment(c2, c3);
    segment(c3, c0);
  } else if (w.shape == FieldOfView::Shape::fan) {
    const Eigen::Vector2d o(w.apex_x, w.apex_y);
    const double tr = fan_t_right(w), tl = fan_t_left(w);
    const Eigen::Vector2d er(std::cos(tr), std::sin(tr)), el(std::cos(tl), std::sin(tl));
    const Eigen::Vector2d out_r = o + w.r_max * er, out_l = o + w.r_max * el;
    const Eigen::Vector2d in_r = o + w.r_min * er, in_l = o + w.r_min * el;
    auto arc = [&](double radius, double t0, double t1, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      BorderPiece p;
      p.arc = true;
      p.centre = o;
      p.radius = radius;
      p.t0 = t0;
      p.t1 = t1;
      p.a = a;
      p.b = b;
      out.push_back(p);
    };
    arc(w.r_max, tr, tl, out_r, out_l);  // counter-clockwise across the far end
    segment(out_l, in_l);                // the left edge, inwards
    if (w.r_min > 0) arc(w.r_min, tl, tr, in_l, in_r);  // clockwise across the near end
    segment(in_r, out_r);                // the right edge, outwards
  }
  return out;
}

ClippedSection clip(const core::Section& s, const FieldOfView& w) {
  ClippedSection r;
  r.has_normals = s.has_normals();
  bool dropped = false;
  const std::vector<BorderPiece> border = border_of(w);

  // 1. The object's contour inside W: each segment cut where it crosses the boundary curves
  // of W, its pieces kept by their midpoints.
  std::vector<double> ts;
  for (const auto& l : s.loops) {
    const std::size_t k = l.points.size();
    for (std::size_t i = 0; i < k; ++i) {
      const Eigen::Vector2d& A = l.points[i];
      const Eigen::Vector2d& B = l.points[(i + 1) % k];
      const Eigen::Vector2d d = B - A;
      const Eigen::Vector3d n = r.has_normals ? l.normals[i] : Eigen::Vector3d::Zero();
      if (w.none()) {
        r.contour.push_back({A, B, n});
        continue;
      }
      ts.assign({0.0, 1.0});
      crossings_with_w(border, A, d, ts);
      std::sort(ts.begin(), ts.end());
      bool open = false;  // the last piece pushed ends where this interval starts
      for (std::size_t j = 0; j + 1 < ts.size(); ++j) {
        const double t0 = ts[j], t1 = ts[j + 1];
        if (!(t1 > t0)) continue;
        Eigen::Vector2d out;
        const double g = margin(w, A + 0.5 * (t0 + t1) * d, &out);
        // Along the border: contour when S lies on W's side of it (then the border there is
        // not inside S; see the border pieces below).
        const bool keep = g > kOnTol || (g >= -kOnTol && left_of(d).dot(out) < 0);
        if (!keep) {
          dropped = true;
          open = false;
          continue;
        }
        const Eigen::Vector2d b = t1 == 1 ? B : Eigen::Vector2d(A + t1 * d);
        if (open) {
          r.contour.back().b = b;
        } else {
          r.contour.push_back({t0 == 0 ? A : Eigen::Vector2d(A + t0 * d), b, n});
          open = true;
        }
      }
    }
  }

  // 2. The image border inside S: each piece of ∂W cut where it crosses S, kept where its
  // midpoint is strictly inside S (nonzero winding: holes excluded).
  std::vector<double> us;
  for (const BorderPiece& P : border) {
    us.assign({0.0, 1.0});
    crossings_with_s(P, s, us);
    std::sort(us.begin(), us.end());
    bool open = false;
    for (std::size_t j = 0; j + 1 < us.size(); ++j) {
      const double u0 = us[j], u1 = us[j + 1];
      if (!(u1 > u0)) continue;
      bool on = false;
      const bool inside = winding(s, P.at(0.5 * (u0 + u1)), on) != 0 && !on;
      if (!inside) {
        open = false;
        continue;
      }
      if (open) {
        const BorderPiece q = sub_piece(P, 0, u1);
        r.border.back().b = q.b;
        r.border.back().t1 = q.t1;
      } else {
        r.border.push_back(sub_piece(P, u0, u1));
        open = true;
      }
    }
  }
  r.clipped = dropped || !r.border.empty();
  return r;
}

core::Section region_loops(const ClippedSection& r, int arc_chords) {
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  for (const auto& c : r.contour) pieces.push_back({c.a, c.b});
  for (const auto& b : r.border) {
    std::vector<Eigen::Vector2d> p;
    const int n = b.arc ? std::max(1, int(std::ceil(arc_chords * std::abs(b.t1 - b.t0) / M_PI))) : 1;
    for (int k = 0; k < n; ++k) p.push_back(b.at(double(k) / n));
    p.push_back(b.b);
    pieces.push_back(std::move(p));
  }
  core::Section out;
  std::vector<char> used(pieces.size(), 0);
  for (std::size_t s0 = 0; s0 < pieces.size(); ++s0) {
    if (used[s0]) continue;
    core::Loop loop;
    for (std::size_t cur = s0;;) {
      used[cur] = 1;
      loop.points.insert(loop.points.end(), pieces[cur].begin(), pieces[cur].end() - 1);
      const Eigen::Vector2d end = pieces[cur].back();
      if ((end - loop.points.front()).norm() < 1e-6) break;  // closed
      double best = 1e-6;
      std::size_t next = pieces.size();
      for (std::size_t k = 0; k < pieces.size(); ++k)
        if (!used[k] && (pieces[k].front() - end).norm() < best) {
          best = (pieces[k].front() - end).norm();
          next = k;
        }
      if (next == pieces.size()) break;  // no continuation: closed as it is
      cur = next;
    }
    if (loop.points.size() >= 3) out.loops.push_back(std::move(loop));
  }
  return out;
}

moments::Moments moments_of(const ClippedSection& r) {
  if (r.empty()) return {};
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : r.contour) c += p.a;
  for (const auto& p : r.border) c += p.a;
  c /= double(r.contour.size() + r.border.size());

  double a[4][4] = {};
  for (const auto& p : r.contour) moments::add_triangle_moments(a, p.a - c, p.b - c);
  for (const auto& p : r.border) {
    if (!p.arc) {
      moments::add_triangle_moments(a, p.a - c, p.b - c);
      continue;
    }
    // The fan from c over the arc = triangle (c, a, o) + sector (o; t0..t1) + triangle (c, o, b),
    // o the arc's centre (docs/field-of-view.md).
    const Eigen::Vector2d o = p.centre - c;
    moments::add_triangle_moments(a, p.a - c, o);
    moments::add_triangle_moments(a, o, p.b - c);
    // Sector moments about o: r^(i+j+2)/(i+j+2) * integral of cos^i t sin^j t dt, by antiderivatives.
    auto F = [](int i, int j, double t) {
      const double cs = std::cos(t), sn = std::sin(t);
      switch (i * 4 + j) {
        case 0: return t;
        case 4: return sn;
        case 1: return -cs;
        case 8: return t / 2 + std::sin(2 * t) / 4;
        case 2: return t / 2 - std::sin(2 * t) / 4;
        case 5: return sn * sn / 2;
        case 12: return sn - sn * sn * sn / 3;
        case 3: return -cs + cs * cs * cs / 3;
        case 9: return -cs * cs * cs / 3;
        case 6: return sn * sn * sn / 3;
      }
      return 0.0;
    };
    double sec[4][4] = {};
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j)
        sec[i][j] = std::pow(p.radius, i + j + 2) / (i + j + 2) * (F(i, j, p.t1) - F(i, j, p.t0));
    // Shift to c: (X + o.x)^i (Y + o.y)^j.
    static constexpr int C[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
    for (int i = 0; i <= 3; ++i)
      for (int j = 0; i + j <= 3; ++j)
        for (int u = 0; u <= i; ++u)
          for (int v = 0; v <= j; ++v)
            a[i][j] += C[i][u] * C[j][v] * std::pow(o.x(), i - u) * std::pow(o.y(), j - v) * sec[u][v];
  }
  return moments::moments_from_local(a, c);
}

}  // namespace usvs::features
