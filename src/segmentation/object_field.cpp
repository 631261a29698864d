// The object as a field (> 0 inside), and the distance from a mesh to its zero level set.
#include <algorithm>
#include <cmath>
#include <string>

#include "usvs/core/errors.hpp"
#include "usvs/segmentation/mesh_fidelity.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::segmentation {

namespace {
std::string number(double x) {
  std::string s = std::to_string(x);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}
}  // namespace

core::Volume object_field(const core::Volume& v, const MeshOptions& o) {
  const bool by_iso = !std::isnan(o.iso);
  if (by_iso == o.label.has_value()) throw core::InputError("volume_to_mesh: give either an iso value or a label (not both)");
  if (by_iso && !std::isfinite(o.iso)) throw core::InputError("volume_to_mesh: the iso value must be finite");
  if (o.label && !std::isfinite(*o.label)) throw core::InputError("volume_to_mesh: the label must be finite");
  core::Volume f = v;  // same geometry
  std::size_t inside = 0;
  for (float& x : f.data) {
    if (by_iso) x = float(o.below ? o.iso - double(x) : double(x) - o.iso);
    else x = double(x) == *o.label ? 0.5f : -0.5f;
    inside += x > 0;
  }
  if (inside == 0)
    throw core::InputError(by_iso ? "volume_to_mesh: no voxel is " + std::string(o.below ? "below" : "above") + " the iso value " + number(o.iso)
                                  : "volume_to_mesh: no voxel has the label " + number(*o.label));
  return f;
}

namespace {

// The distance from p along the line p + t d (|d| = 1) to the nearest sign change of the field
// within |t| <= reach; < 0 when there is none.
double distance_along(const core::Volume& f, const Eigen::Vector3d& p, const Eigen::Vector3d& d, double step, double reach) {
  auto inside = [&](double t) { return f.sample(p + t * d, -1.0) > 0; };
  const bool at0 = inside(0);
  for (double t = step; t <= reach + 1e-12; t += step)
    for (const double s : {t, -t})
      if (inside(s) != at0) {
        double a = s > 0 ? s - step : s + step, b = s;  // inside(a) == at0 != inside(b)
        for (int k = 0; k < 60 && std::abs(b - a) > 1e-6 * step; ++k) {
          const double m = 0.5 * (a + b);
          (inside(m) == at0 ? a : b) = m;
        }
        return std::abs(0.5 * (a + b));
      }
  return -1;
}

}  // namespace

MeshFidelity mesh_fidelity(const core::Volume& v, const MeshOptions& o, const core::TriMesh& m) {
  const core::Volume f = object_field(v, o);
  MeshFidelity out;
  out.voxel_mm = v.spacing.maxCoeff();
  const double step = v.spacing.minCoeff() / 32, reach = 2 * out.voxel_mm, h = 1e-3 * v.spacing.minCoeff();
  // Search direction: the gradient of the interpolant (central differences), else `normal`.
  auto measure = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& normal, IsoDistance& acc) {
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(a);
      g[a] = f.sample(p + e, -1.0) - f.sample(p - e, -1.0);
    }
    // Both lines give an upper bound: the smaller one is kept.
    double dist = g.norm() > 0 ? distance_along(f, p, g.normalized(), step, reach) : -1;
    if (normal.norm() > 0) {
      const double along_normal = distance_along(f, p, normal, step, std::min(reach, dist < 0 ? reach : dist));
      if (along_normal >= 0 && (dist < 0 || along_normal < dist)) dist = along_normal;
    }
    ++acc.points;
    if (dist < 0) {
      ++acc.unresolved;
      dist = reach;  // counted at the search's reach (a lower bound for that point)
    }
    acc.mean_mm += dist;
    acc.max_mm = std::max(acc.max_mm, dist);
  };
  // Vertex normals: area-weighted face normals.
  std::vector<Eigen::Vector3d> vn(m.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : m.faces) {
    const Eigen::Vector3d n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) vn[std::size_t(t[k])] += n;
    const double len = n.norm();
    measure((m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3, len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero(),
            out.centroids);
  }
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    measure(m.vertices[i], vn[i].norm() > 0 ? Eigen::Vector3d(vn[i].normalized()) : Eigen::Vector3d::Zero(), out.vertices);
  for (IsoDistance* d : {&out.vertices, &out.centroids})
    if (d->points) d->mean_mm /= double(d->points);
  return out;
}

}  // namespace usvs::segmentation
