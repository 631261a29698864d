// Synthetic CT-like and US-like volumes of the egg phantom (phantoms.hpp, volumes/README.md).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "usvs/phantoms/phantoms.hpp"

namespace usvs::phantoms {

namespace {

// The egg of egg(): x = L t, radius sqrt(1 - t^2)(1 + k t) R / peak, t in [-1, 1].
constexpr double kEggK = 0.2, kEggL = 19.5, kEggR = 9.0;
// peak = max sqrt(1 - t^2)(1 + k t), at 2k t^2 + t - k = 0.
const double kEggPeak = [] {
  const double t = (-1 + std::sqrt(1 + 8 * kEggK * kEggK)) / (4 * kEggK);
  return std::sqrt(1 - t * t) * (1 + kEggK * t);
}();

struct Levels {
  double spacing;    // mm, isotropic
  double gel, egg;   // values before noise
  double iso;        // suggested threshold
  int supersample;   // per axis, for the partial volume of boundary voxels
};
Levels levels(Modality m) {
  if (m == Modality::ct) return {0.45, 20, 120, 70, 4};
  return {0.3, 40, 200, 100, 3};
}
const Eigen::Vector3d kBlock(50, 35, 35);  // mm

// Uniform in (0, 1) and standard normal draws from the raw 64-bit stream, so that the volumes
// are the same with any standard library.
struct Draw {
  std::mt19937_64 g;
  explicit Draw(unsigned seed) : g(seed) {}
  double uniform() { return (double(g() >> 11) + 0.5) * 0x1.0p-53; }
  double normal() {
    const double u = uniform(), w = uniform();
    return std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * w);
  }
};

core::Volume block(double h) {
  core::Volume v;
  for (int a = 0; a < 3; ++a) {
    v.size(a) = int(std::lround(kBlock(a) / h));
    v.spacing(a) = h;
    v.origin(a) = -0.5 * (v.size(a) - 1) * h;  // the block centred on the origin
  }
  v.direction.setIdentity();
  v.data.assign(std::size_t(v.size.prod()), 0.f);
  return v;
}

// The fraction of each voxel's cell inside the egg: s^3 samples where the cell's corners
// disagree (the egg's smallest radius of curvature, ~4 mm at the tips, is far above a voxel,
// so a cell whose corners agree is wholly in or out).
std::vector<double> egg_fraction(const core::Volume& v, const core::Pose& O_T_egg, int s) {
  const core::Pose egg_T_O = O_T_egg.inverse();
  const double h = v.spacing.x();
  std::vector<double> f(v.data.size());
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const Eigen::Vector3d c = v.to_world(Eigen::Vector3d(i, j, k));
        int corners = 0;
        for (int q = 0; q < 8; ++q) {
          const Eigen::Vector3d d(q & 1 ? 0.5 : -0.5, q & 2 ? 0.5 : -0.5, q & 4 ? 0.5 : -0.5);
          corners += inside_egg(egg_T_O * (c + h * d));
        }
        double in = corners == 8 ? 1.0 : 0.0;
        if (corners > 0 && corners < 8) {
          int hits = 0;
          for (int a = 0; a < s; ++a)
            for (int b = 0; b < s; ++b)
              for (int e = 0; e < s; ++e) {
                const Eigen::Vector3d d((a + 0.5) / s - 0.5, (b + 0.5) / s - 0.5, (e + 0.5) / s - 0.5);
                hits += inside_egg(egg_T_O * (c + h * d));
              }
          in = double(hits) / (s * s * s);
        }
        f[v.index(i, j, k)] = in;
      }
  return f;
}

// Separable Gaussian blur, sigma in voxels along each axis, values beyond the edge clamped.
void blur(std::vector<double>& x, const Eigen::Vector3i& n, const Eigen::Vector3d& sigma) {
  std::vector<double> tmp(x.size());
  const std::size_t stride[3] = {1, std::size_t(n.x()), std::size_t(n.x()) * std::size_t(n.y())};
  for (int a = 0; a < 3; ++a) {
    if (!(sigma(a) > 0)) continue;
    const int r = int(std::ceil(3 * sigma(a)));
    std::vector<double> w(2 * r + 1);
    double sum = 0;
    for (int t = -r; t <= r; ++t) sum += w[t + r] = std::exp(-0.5 * t * t / (sigma(a) * sigma(a)));
    for (double& c : w) c /= sum;
    for (int k = 0; k < n.z(); ++k)
      for (int j = 0; j < n.y(); ++j)
        for (int i = 0; i < n.x(); ++i) {
          const int ijk[3] = {i, j, k};
          const std::size_t base = std::size_t(i) + stride[1] * std::size_t(j) + stride[2] * std::size_t(k) - stride[a] * std::size_t(ijk[a]);
          double acc = 0;
          for (int t = -r; t <= r; ++t) {
            const int q = std::clamp(ijk[a] + t, 0, n(a) - 1);
            acc += w[t + r] * x[base + stride[a] * std::size_t(q)];
          }
          tmp[base + stride[a] * std::size_t(ijk[a])] = acc;
        }
    x.swap(tmp);
  }
}

}  // namespace

bool inside_egg(const Eigen::Vector3d& p) {
  const double t = p.x() / kEggL;
  if (!(std::abs(t) < 1)) return false;
  const double r = std::sqrt(1 - t * t) * (1 + kEggK * t) * kEggR / kEggPeak;
  return p.y() * p.y() + p.z() * p.z() < r * r;
}

double egg_volume_iso(Modality m) { return levels(m).iso; }

core::Volume egg_volume(Modality m, const core::Pose& O_T_egg, unsigned seed) {
  const Levels L = levels(m);
  core::Volume v = block(L.spacing);
  const std::vector<double> f = egg_fraction(v, O_T_egg, L.supersample);
  Draw draw(seed);
  const std::size_t n = v.data.size();
  if (m == Modality::ct) {
    constexpr double kNoiseHU = 10;
    for (std::size_t i = 0; i < n; ++i) v.data[i] = float(std::nearbyint(L.gel + (L.egg - L.gel) * f[i] + kNoiseHU * draw.normal()));
    return v;
  }

  // US: echo level blurred by the point-spread function, times speckle, times attenuation.
  const double h = L.spacing;
  std::vector<double> echo(n);
  for (std::size_t i = 0; i < n; ++i) echo[i] = L.gel + (L.egg - L.gel) * f[i];
  blur(echo, v.size, Eigen::Vector3d(0.5, 0.3, 0.7) / h);
  // Speckle: Rayleigh draws (fully developed speckle of one scatterer cell per voxel),
  // correlated over a speckle grain, rescaled to mean 1 and the chosen contrast.
  constexpr double kSpeckleStd = 0.10, kAttenuation = 0.01;  // relative std; 1/mm
  std::vector<double> speckle(n);
  for (std::size_t i = 0; i < n; ++i) speckle[i] = std::sqrt(-2 * std::log(draw.uniform()));
  blur(speckle, v.size, Eigen::Vector3d(0.35, 0.2, 0.5) / h);
  double mean = 0, var = 0;
  for (double s : speckle) mean += s;
  mean /= double(n);
  for (double s : speckle) var += (s - mean) * (s - mean);
  const double gain = kSpeckleStd / std::sqrt(var / double(n));
  const double top = v.origin.y() - 0.5 * h;  // the block's face the probe sits on
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j) {
      const double depth = v.to_world(Eigen::Vector3d(0, j, k)).y() - top;
      const double a = std::exp(-kAttenuation * depth);
      for (int i = 0; i < v.size.x(); ++i) {
        const std::size_t q = v.index(i, j, k);
        const double s = std::max(0.0, 1 + gain * (speckle[q] - mean));
        v.data[q] = float(std::clamp(std::nearbyint(echo[q] * s * a), 0.0, 255.0));
      }
    }
  return v;
}

}  // namespace usvs::phantoms
