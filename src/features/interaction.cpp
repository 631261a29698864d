#include "usvs/features/interaction.hpp"

#include "usvs/features/field_of_view.hpp"

#include <cmath>
#include <limits>

namespace usvs::features {

namespace {
// Gauss-Legendre rules on [0, 1]: 2 points are exact for the integrands of degree 3 (all rows
// but phi2's), 3 points for degree 4 (phi2).
constexpr double kNode2[2] = {0.5 - 0.28867513459481287, 0.5 + 0.28867513459481287};
constexpr double kWeight2[2] = {0.5, 0.5};
constexpr double kNode3[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
constexpr double kWeight3[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};

// Adds to S[a][b] (a + b <= D) the integral over segment (A, A + D) of x^a y^b sigma, by the
// Q-point rule.
template <int Deg, int Q>
void accumulate(double (&S)[5][5], const Eigen::Vector2d& A, const Eigen::Vector2d& D, double sigma, const double* node,
                const double* weight) {
  for (int q = 0; q < Q; ++q) {
    const double x = A.x() + node[q] * D.x(), y = A.y() + node[q] * D.y();
    double xp = weight[q] * sigma;
    for (int a = 0; a <= Deg; ++a, xp *= x) {
      double t = xp;
      for (int b = 0; a + b <= Deg; ++b, t *= y) S[a][b] += t;
    }
  }
}

// The rows of the features from those of the moments of g = x'^p y'^q about the centroid with
// the centroid frozen, L_frozen(p, q) (docs/interaction-matrix.md, section 4).
template <class Frozen>
PlaneInteraction rows(const moments::Moments& M, const Frozen& L_frozen, bool with_phi2, bool normals) {
  PlaneInteraction L;
  L.out_of_plane = normals;
  const auto& mu = M.mu;
  const double m00 = M.m[0][0];
  auto mu_at = [&](int p, int q) { return p < 0 || q < 0 ? 0.0 : mu[p][q]; };
  L.area = L_frozen(0, 0);
  L.xg = L_frozen(1, 0) / m00;
  L.yg = L_frozen(0, 1) / m00;
  // L_mu_pq = L^fr_pq - p mu_{p-1,q} L_xg - q mu_{p,q-1} L_yg (the correction vanishes for order 2).
  auto L_mu = [&](int p, int q) { return Row6(L_frozen(p, q) - p * mu_at(p - 1, q) * L.xg - q * mu_at(p, q - 1) * L.yg); };
  const Row6 L20 = L_mu(2, 0), L02 = L_mu(0, 2), L11 = L_mu(1, 1);
  const double d = mu[2][0] - mu[0][2], Delta = d * d + 4 * mu[1][1] * mu[1][1];
  L.alpha = (d * L11 - mu[1][1] * (L20 - L02)) / Delta;
  L.sqrt_a = L.area / (2 * std::sqrt(m00));
  const double N = mu[1][1] * mu[1][1] - mu[2][0] * mu[0][2];
  const Row6 LN = 2 * mu[1][1] * L11 - mu[0][2] * L20 - mu[2][0] * L02;
  const Row6 LD = 2 * d * (L20 - L02) + 8 * mu[1][1] * L11;
  L.phi1 = (Delta * LN - N * LD) / (Delta * Delta);

  if (!with_phi2) {
    L.phi2.setConstant(std::numeric_limits<double>::quiet_NaN());
    return L;
  }
  const Row6 L30 = L_mu(3, 0), L21 = L_mu(2, 1), L12 = L_mu(1, 2), L03 = L_mu(0, 3);
  const double A = mu[3][0] - 3 * mu[1][2], B = 3 * mu[2][1] - mu[0][3];
  const double C = mu[3][0] + mu[1][2], E = mu[2][1] + mu[0][3];
  const Row6 LA = L30 - 3 * L12, LB = 3 * L21 - L03, LC = L30 + L12, LE = L21 + L03;
  const double den = C * C + E * E;
  L.phi2 = (2 * (A * LA + B * LB) * den - 2 * (A * A + B * B) * (C * LC + E * LE)) / (den * den);
  return L;
}
}  // namespace

PlaneInteraction interaction_of(const core::Section& s, const moments::Moments& M, bool with_phi2) {
  const auto& mu = M.mu;
  const double xg = M.xg(), yg = M.yg();

  // S[a][b] = contour integral of x'^a y'^b sigma, with (x', y') about the centroid, a + b <= 4.
  double S[5][5] = {};
  const bool normals = s.has_normals();
  if (normals)
    for (const auto& l : s.loops) {
      const std::size_t k = l.points.size();
      for (std::size_t i = 0; i < k; ++i) {
        const Eigen::Vector3d& n = l.normals[i];
        const double nxy2 = n.x() * n.x() + n.y() * n.y();
        if (nxy2 < 1e-24) continue;
        const Eigen::Vector2d A = l.points[i] - Eigen::Vector2d(xg, yg), D = l.points[(i + 1) % k] - l.points[i];
        const double sigma = n.z() * (n.x() * D.y() - n.y() * D.x()) / nxy2;
        if (with_phi2) accumulate<4, 3>(S, A, D, sigma, kNode3, kWeight3);
        else accumulate<3, 2>(S, A, D, sigma, kNode2, kWeight2);
      }
    }

  // L of the moment of g = x'^p y'^q with the centroid frozen (section 2 and 4):
  //   in-plane  (vx, vy, wz) = (-p mu_{p-1,q}, -q mu_{p,q-1},
  //                            p (mu_{p-1,q+1} + yg mu_{p-1,q}) - q (mu_{p+1,q-1} + xg mu_{p,q-1}))
  //   out-of-plane (vz, wx, wy) = (-S_pq, -(S_{p,q+1} + yg S_pq), S_{p+1,q} + xg S_pq)
  auto mu_at = [&](int p, int q) { return p < 0 || q < 0 ? 0.0 : mu[p][q]; };
  auto L_frozen = [&](int p, int q) {
    Row6 r;
    r(0) = -p * mu_at(p - 1, q);
    r(1) = -q * mu_at(p, q - 1);
    r(5) = p * (mu_at(p - 1, q + 1) + yg * mu_at(p - 1, q)) - q * (mu_at(p + 1, q - 1) + xg * mu_at(p, q - 1));
    r(2) = -S[p][q];
    r(3) = -(S[p][q + 1] + yg * S[p][q]);
    r(4) = S[p + 1][q] + xg * S[p][q];
    return r;
  };

  return rows(M, L_frozen, with_phi2, normals);
}

PlaneInteraction interaction_of(const ClippedSection& r, const moments::Moments& M, bool with_phi2) {
  const double xg = M.xg(), yg = M.yg();
  // Reynolds' transport theorem over the boundary of R = S ∩ W: the image border does not move
  // (u . n = 0), so only the contour pieces count, and every column stays a line integral over
  // them; the closed-contour identities of the unclipped rows (in-plane columns from area
  // moments) do not hold here (docs/field-of-view.md). About the centroid (x', y'):
  //   S[a][b] = integral of x'^a y'^b sigma,  X[a][b] = of x'^a y'^b dx,  Y[a][b] = of x'^a y'^b dy.
  double S[5][5] = {}, X[5][5] = {}, Y[5][5] = {};
  for (const ContourPiece& c : r.contour) {
    const Eigen::Vector2d A = c.a - Eigen::Vector2d(xg, yg), D = c.b - c.a;
    if (with_phi2) {
      accumulate<4, 3>(X, A, D, D.x(), kNode3, kWeight3);
      accumulate<4, 3>(Y, A, D, D.y(), kNode3, kWeight3);
    } else {
      accumulate<3, 2>(X, A, D, D.x(), kNode2, kWeight2);
      accumulate<3, 2>(Y, A, D, D.y(), kNode2, kWeight2);
    }
    if (!r.has_normals) continue;
    const Eigen::Vector3d& n = c.normal;
    const double nxy2 = n.x() * n.x() + n.y() * n.y();
    if (nxy2 < 1e-24) continue;
    const double sigma = n.z() * (n.x() * D.y() - n.y() * D.x()) / nxy2;
    if (with_phi2) accumulate<4, 3>(S, A, D, sigma, kNode3, kWeight3);
    else accumulate<3, 2>(S, A, D, sigma, kNode2, kWeight2);
  }
  // L_g = integral over the contour pieces of g [-dy, dx, -sigma, -y sigma, x sigma, x dx + y dy]
  // (docs/interaction-matrix.md, section 2) for g = x'^p y'^q, with x = x' + xg, y = y' + yg.
  auto L_frozen = [&](int p, int q) {
    Row6 row;
    row(0) = -Y[p][q];
    row(1) = X[p][q];
    row(2) = -S[p][q];
    row(3) = -(S[p][q + 1] + yg * S[p][q]);
    row(4) = S[p + 1][q] + xg * S[p][q];
    row(5) = X[p + 1][q] + xg * X[p][q] + Y[p][q + 1] + yg * Y[p][q];
    return row;
  };
  return rows(M, L_frozen, with_phi2, r.has_normals);
}

}  // namespace usvs::features
