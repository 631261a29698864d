// The connected pieces of a closed mesh: shells, solids with their cavities, and the filter.
#include "usvs/segmentation/mesh_pieces.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include "usvs/core/errors.hpp"

namespace usvs::segmentation {

std::string KeepPieces::to_string() const {
  if (mode == Mode::all) return "all";
  if (mode == Mode::largest) return "largest";
  std::string s = std::to_string(fraction);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

KeepPieces parse_keep_pieces(const std::string& text) {
  if (text == "all") return KeepPieces::all();
  if (text == "largest") return KeepPieces::largest();
  char* end = nullptr;
  const double f = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(f > 0 && f <= 1))
    throw core::InputError("pieces: '" + text + "' is not 'all', 'largest' or a fraction of the largest piece in (0, 1]");
  return KeepPieces::above(f);
}

namespace {

// Does the ray from p along a fixed, generic direction cross the shell's faces an odd number
// of times (Moller-Trumbore)? The direction avoids the axes and the facets' common planes.
bool inside_shell(const core::TriMesh& m, const std::vector<int>& faces, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = Eigen::Vector3d(0.5773, 0.6133, 0.5390).normalized();
  int crossings = 0;
  for (const int fi : faces) {
    const auto& t = m.faces[std::size_t(fi)];
    const Eigen::Vector3d &a = m.vertices[t[0]], e1 = m.vertices[t[1]] - a, e2 = m.vertices[t[2]] - a;
    const Eigen::Vector3d q = d.cross(e2);
    const double det = e1.dot(q);
    if (std::abs(det) < 1e-15) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(q) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d r = s.cross(e1);
    const double w = d.dot(r) / det;
    if (w < 0 || u + w > 1) continue;
    if (e2.dot(r) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

}  // namespace

core::TriMesh keep_pieces(const core::TriMesh& m, const KeepPieces& rule, PiecesReport* report) {
  // Shells: faces joined through shared vertices (the mesh is welded).
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  for (const auto& f : m.faces)
    for (int k = 1; k < 3; ++k) parent[std::size_t(find(f[k]))] = find(f[0]);
  std::vector<int> shell_of_root(m.vertices.size(), -1), shell_of_face(m.faces.size());
  std::vector<std::vector<int>> shell_faces;
  std::vector<double> shell_volume;
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    const auto& t = m.faces[i];
    int& s = shell_of_root[std::size_t(find(t[0]))];
    if (s < 0) {
      s = int(shell_faces.size());
      shell_faces.emplace_back();
      shell_volume.push_back(0);
    }
    shell_of_face[i] = s;
    shell_faces[std::size_t(s)].push_back(int(i));
    // Signed volume of the shell: divergence theorem, one tetrahedron per face.
    shell_volume[std::size_t(s)] += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6;
  }
  const std::size_t n_shells = shell_faces.size();

  // Solids: each outer shell (positive volume); each cavity goes to the smallest outer shell
  // that encloses one of its vertices.
  std::vector<int> solid_of_shell(n_shells, -1);
  std::vector<int> outer;
  for (std::size_t s = 0; s < n_shells; ++s)
    if (shell_volume[s] > 0) solid_of_shell[s] = int(s), outer.push_back(int(s));
  std::sort(outer.begin(), outer.end(), [&](int a, int b) { return shell_volume[std::size_t(a)] < shell_volume[std::size_t(b)]; });
  std::size_t cavities = 0;
  for (std::size_t s = 0; s < n_shells; ++s) {
    if (shell_volume[s] > 0) continue;
    ++cavities;
    const Eigen::Vector3d& p = m.vertices[m.faces[std::size_t(shell_faces[s].front())][0]];
    for (const int o : outer)
      if (shell_volume[std::size_t(o)] > -shell_volume[s] && inside_shell(m, shell_faces[std::size_t(o)], p)) {
        solid_of_shell[s] = o;
        break;
      }
  }
  std::vector<double> solid_volume(n_shells, 0);
  for (std::size_t s = 0; s < n_shells; ++s)
    if (solid_of_shell[s] >= 0) solid_volume[std::size_t(solid_of_shell[s])] += shell_volume[s];
  double largest = 0;
  int largest_solid = -1;
  for (const int o : outer)
    if (solid_volume[std::size_t(o)] >= largest) largest = solid_volume[std::size_t(o)], largest_solid = o;

  std::vector<bool> keep_solid(n_shells, false);
  PiecesReport r;
  r.pieces = outer.size();
  r.cavities = cavities;
  r.largest_mm3 = largest;
  for (const int o : outer) {
    const double vol = solid_volume[std::size_t(o)];
    const bool keep = rule.mode == KeepPieces::Mode::all || o == largest_solid ||
                      (rule.mode == KeepPieces::Mode::fraction && vol >= rule.fraction * largest);
    keep_solid[std::size_t(o)] = keep;
    (keep ? r.kept : r.dropped) += 1;
    (keep ? r.kept_mm3 : r.dropped_mm3) += vol;
    if (keep) r.kept_volumes_mm3.push_back(vol);
  }
  // A cavity no outer shell encloses (not from volume_to_mesh): kept only when all are.
  for (std::size_t s = 0; s < n_shells; ++s)
    if (shell_volume[s] <= 0 && solid_of_shell[s] < 0) {
      const bool keep = rule.mode == KeepPieces::Mode::all;
      (keep ? r.kept : r.dropped) += 1;
      (keep ? r.kept_mm3 : r.dropped_mm3) += shell_volume[s];
    }
  std::sort(r.kept_volumes_mm3.rbegin(), r.kept_volumes_mm3.rend());

  core::TriMesh out;
  std::vector<int> index(m.vertices.size(), -1);
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    const int s = shell_of_face[i], solid = solid_of_shell[std::size_t(s)];
    if (!(solid >= 0 ? keep_solid[std::size_t(solid)] : rule.mode == KeepPieces::Mode::all)) continue;
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) {
      int& j = index[std::size_t(m.faces[i][k])];
      if (j < 0) j = int(out.vertices.size()), out.vertices.push_back(m.vertices[std::size_t(m.faces[i][k])]);
      t[k] = j;
    }
    out.faces.push_back(t);
  }
  if (report) *report = r;
  return out;
}

}  // namespace usvs::segmentation
