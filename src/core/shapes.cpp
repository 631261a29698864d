#include "usvs/core/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <unordered_map>

#include "usvs/core/errors.hpp"

namespace usvs::core {

TriMesh geodesic_sphere(int n) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  const std::vector<Eigen::Vector3d> V = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                                          {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  const int F[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                        {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  TriMesh m;
  // A grid point is keyed canonically by its icosahedron corners and integer weights, so
  // points on shared edges are computed once, identically.
  std::map<std::array<int, 6>, int> index;
  auto vertex = [&](const int c[3], int wa, int wb, int wc) {
    constexpr int kNone = 1 << 30;  // corners of zero weight sort last and drop out of the key
    std::array<std::pair<int, int>, 3> cw = {{{wa ? c[0] : kNone, wa}, {wb ? c[1] : kNone, wb}, {wc ? c[2] : kNone, wc}}};
    std::sort(cw.begin(), cw.end());
    std::array<int, 6> key{};
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      key[2 * i] = cw[i].first;
      key[2 * i + 1] = cw[i].second;
      if (cw[i].second) x += double(cw[i].second) * V[cw[i].first];
    }
    auto [it, fresh] = index.emplace(key, int(m.vertices.size()));
    if (fresh) m.vertices.push_back(x.normalized());
    return it->second;
  };
  for (const auto& c : F) {
    for (int i = 0; i < n; ++i)        // rows from corner a
      for (int j = 0; j < n - i; ++j) {  // weights: a = n-i-j, b = j, c = i
        const int a0 = vertex(c, n - i - j, j, i), b0 = vertex(c, n - i - j - 1, j + 1, i),
                  c0 = vertex(c, n - i - j - 1, j, i + 1);
        m.faces.push_back({a0, b0, c0});
        if (j < n - i - 1) {
          const int d0 = vertex(c, n - i - j - 2, j + 1, i + 1);
          m.faces.push_back({b0, d0, c0});
        }
      }
  }
  return m;
}

TriMesh mapped_sphere(int n, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& f) {
  TriMesh m = geodesic_sphere(n);
  for (auto& v : m.vertices) v = f(v);
  return m;
}

TriMesh ellipsoid(double a, double b, double c, int n) {
  return mapped_sphere(n, [&](const Eigen::Vector3d& u) -> Eigen::Vector3d { return Eigen::Vector3d(a * u.x(), b * u.y(), c * u.z()); });
}

TriMesh torus(double R, double r, int n_major, int n_minor) {
  TriMesh m;
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      const double u = 2 * M_PI * i / n_major, v = 2 * M_PI * j / n_minor;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return (i % n_major) * n_minor + (j % n_minor); };
  for (int i = 0; i < n_major; ++i)
    for (int j = 0; j < n_minor; ++j) {
      m.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TriMesh blob(double radius, double bump, int n) {
  return mapped_sphere(n, [&](const Eigen::Vector3d& u) -> Eigen::Vector3d {
    // Low-order bumps with no symmetry plane or axis; stretched so that no two axes match.
    const double r = 1.0 + bump * (0.9 * u.x() * u.y() + 0.7 * u.z() * u.z() * u.x() + 0.5 * std::sin(2.0 * u.y() + 1.0) * u.z() +
                                   0.4 * u.x() * u.x() * u.x() - 0.3 * u.y() * u.z() * u.z());
    return Eigen::Vector3d(1.35 * u.x(), 1.0 * u.y(), 0.8 * u.z()) * (radius * r);
  });
}

void flip_faces(TriMesh& mesh) {
  for (auto& f : mesh.faces) std::swap(f[1], f[2]);
}

void weld_vertices(TriMesh& mesh, double tol) {
  struct Hash {
    std::size_t operator()(const std::array<double, 3>& k) const {
      std::size_t h = 0;
      for (double x : k) h = h * 1000003u ^ std::hash<double>()(x);
      return h;
    }
  };
  std::unordered_map<std::array<double, 3>, int, Hash> index;
  std::vector<int> remap(mesh.vertices.size());
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    std::array<double, 3> key{v.x() + 0.0, v.y() + 0.0, v.z() + 0.0};  // + 0.0 folds -0 into 0
    if (tol > 0)
      for (auto& k : key) k = std::round(k / tol);
    auto [it, fresh] = index.emplace(key, int(kept.size()));
    if (fresh) kept.push_back(v);
    remap[i] = it->second;
  }
  for (auto& f : mesh.faces)
    for (int& i : f) {
      if (i < 0 || std::size_t(i) >= remap.size())
        throw InputError("a face refers to vertex " + std::to_string(i) + " of " + std::to_string(remap.size()));
      i = remap[i];
    }
  mesh.vertices = std::move(kept);
}

void append(TriMesh& a, const TriMesh& b) {
  const int off = int(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto f : b.faces) a.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
}

void transform(TriMesh& mesh, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  for (auto& v : mesh.vertices) v = R * v + t;
}

}  // namespace usvs::core
