#include "usvs/moments/contour_moments.hpp"

#include <cmath>

namespace usvs::moments {

Moments moments_of(std::span<const core::Loop> loops) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (const auto& l : loops) {
    for (const auto& p : l.points) c += p;
    n += l.points.size();
  }
  Moments M;
  if (n == 0) return M;
  c /= double(n);

  // Local moments about c. For the segment (x0, y0) -> (x1, y1), Green's theorem gives the
  // signed triangle (c, p0, p1) integrals below, with cr = x0 y1 - x1 y0.
  double a[4][4] = {};
  for (const auto& l : loops) {
    const std::size_t k = l.points.size();
    for (std::size_t i = 0; i < k; ++i) {
      const Eigen::Vector2d p = l.points[i] - c, q = l.points[(i + 1) % k] - c;
      const double x0 = p.x(), y0 = p.y(), x1 = q.x(), y1 = q.y();
      const double cr = x0 * y1 - x1 * y0;
      const double xx = x0 * x0 + x0 * x1 + x1 * x1, yy = y0 * y0 + y0 * y1 + y1 * y1;
      a[0][0] += cr;
      a[1][0] += cr * (x0 + x1);
      a[0][1] += cr * (y0 + y1);
      a[2][0] += cr * xx;
      a[0][2] += cr * yy;
      a[1][1] += cr * (2 * x0 * y0 + x0 * y1 + x1 * y0 + 2 * x1 * y1);
      a[3][0] += cr * (x0 + x1) * (x0 * x0 + x1 * x1);
      a[0][3] += cr * (y0 + y1) * (y0 * y0 + y1 * y1);
      a[2][1] += cr * (x0 * x0 * (3 * y0 + y1) + 2 * x0 * x1 * (y0 + y1) + x1 * x1 * (y0 + 3 * y1));
      a[1][2] += cr * (y0 * y0 * (3 * x0 + x1) + 2 * y0 * y1 * (x0 + x1) + y1 * y1 * (x0 + 3 * x1));
    }
  }
  a[0][0] /= 2;
  a[1][0] /= 6;
  a[0][1] /= 6;
  a[2][0] /= 12;
  a[0][2] /= 12;
  a[1][1] /= 24;
  a[3][0] /= 20;
  a[0][3] /= 20;
  a[2][1] /= 60;
  a[1][2] /= 60;
  return moments_from_local(a, c);
}

void add_triangle_moments(double (&a)[4][4], const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
  const double x0 = p.x(), y0 = p.y(), x1 = q.x(), y1 = q.y();
  const double cr = x0 * y1 - x1 * y0;
  const double xx = x0 * x0 + x0 * x1 + x1 * x1, yy = y0 * y0 + y0 * y1 + y1 * y1;
  a[0][0] += cr / 2;
  a[1][0] += cr * (x0 + x1) / 6;
  a[0][1] += cr * (y0 + y1) / 6;
  a[2][0] += cr * xx / 12;
  a[0][2] += cr * yy / 12;
  a[1][1] += cr * (2 * x0 * y0 + x0 * y1 + x1 * y0 + 2 * x1 * y1) / 24;
  a[3][0] += cr * (x0 + x1) * (x0 * x0 + x1 * x1) / 20;
  a[0][3] += cr * (y0 + y1) * (y0 * y0 + y1 * y1) / 20;
  a[2][1] += cr * (x0 * x0 * (3 * y0 + y1) + 2 * x0 * x1 * (y0 + y1) + x1 * x1 * (y0 + 3 * y1)) / 60;
  a[1][2] += cr * (y0 * y0 * (3 * x0 + x1) + 2 * y0 * y1 * (x0 + x1) + y1 * y1 * (x0 + 3 * x1)) / 60;
}

Moments moments_from_local(const double (&a)[4][4], const Eigen::Vector2d& c) {
  Moments M;
  // Central moments from the local ones (shift by the local centroid g).
  const double gx = a[1][0] / a[0][0], gy = a[0][1] / a[0][0];
  auto& mu = M.mu;
  mu[0][0] = a[0][0];
  mu[2][0] = a[2][0] - gx * a[1][0];
  mu[0][2] = a[0][2] - gy * a[0][1];
  mu[1][1] = a[1][1] - gx * a[0][1];
  mu[3][0] = a[3][0] - 3 * gx * a[2][0] + 2 * gx * gx * a[1][0];
  mu[0][3] = a[0][3] - 3 * gy * a[0][2] + 2 * gy * gy * a[0][1];
  mu[2][1] = a[2][1] - 2 * gx * a[1][1] - gy * a[2][0] + 2 * gx * gx * a[0][1];
  mu[1][2] = a[1][2] - 2 * gy * a[1][1] - gx * a[0][2] + 2 * gy * gy * a[1][0];

  // Moments about the plane origin: m_ij = sum C(i,u) C(j,v) cx^(i-u) cy^(j-v) a_uv.
  static constexpr int C[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) {
      double s = 0;
      for (int u = 0; u <= i; ++u)
        for (int v = 0; v <= j; ++v)
          s += C[i][u] * C[j][v] * std::pow(c.x(), i - u) * std::pow(c.y(), j - v) * a[u][v];
      M.m[i][j] = s;
    }
  return M;
}

}  // namespace usvs::moments
