#include "usvs/slicing/plane_slicer.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace usvs::slicing {

namespace {
constexpr int kLeafSize = 4;

struct Node {
  Eigen::Vector3d center, half;  // bounding box of the faces below
  int first = 0;                 // leaf: first face; inner: right child (left child is next)
  int count = 0;                 // leaf: number of faces; inner: 0
};
}  // namespace

struct PlaneSlicer::Data {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> tri;       // faces in hierarchy order
  std::vector<std::array<int, 3>> opposite;  // face across edge k = (tri[k], tri[k+1])
  std::vector<Eigen::Vector3d> normal;       // unit outward face normals
  std::vector<Node> nodes;
  double diagonal = 0;

  int build(std::vector<int>& order, int begin, int end, const std::vector<Eigen::Vector3d>& centroid,
            const core::TriMesh& mesh) {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo, clo = lo, chi = hi;
    for (int i = begin; i < end; ++i) {
      for (int v : mesh.faces[order[i]]) {
        lo = lo.cwiseMin(mesh.vertices[v]);
        hi = hi.cwiseMax(mesh.vertices[v]);
      }
      clo = clo.cwiseMin(centroid[order[i]]);
      chi = chi.cwiseMax(centroid[order[i]]);
    }
    const int id = int(nodes.size());
    nodes.push_back({(lo + hi) / 2, (hi - lo) / 2, begin, end - begin});
    if (end - begin <= kLeafSize) return id;
    int axis;
    (chi - clo).maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int a, int b) { return centroid[a][axis] < centroid[b][axis]; });
    nodes[id].count = 0;
    build(order, begin, mid, centroid, mesh);
    const int right = build(order, mid, end, centroid, mesh);
    nodes[id].first = right;
    return id;
  }
};

PlaneSlicer::PlaneSlicer(const core::TriMesh& mesh) {
  const std::size_t nf = mesh.faces.size();
  if (nf == 0) throw std::invalid_argument("PlaneSlicer: empty mesh");
  auto d = std::make_shared<Data>();
  d->vertices = mesh.vertices;

  // Hierarchy over face centroids; faces are stored in its leaf order for locality.
  std::vector<Eigen::Vector3d> centroid(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& [a, b, c] = mesh.faces[f];
    centroid[f] = (mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0;
  }
  std::vector<int> order(nf);
  std::iota(order.begin(), order.end(), 0);
  d->nodes.reserve(2 * nf / kLeafSize + 2);
  d->build(order, 0, int(nf), centroid, mesh);
  d->diagonal = 2 * d->nodes[0].half.norm();

  d->tri.resize(nf);
  d->normal.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    d->tri[i] = mesh.faces[order[i]];
    d->normal[i] = mesh.face_normal(order[i]);
  }

  // Face adjacency: the two half-edges of an undirected edge, opposite in direction.
  struct HalfEdge {
    int lo, hi, face, k;
    bool operator<(const HalfEdge& o) const { return lo != o.lo ? lo < o.lo : hi != o.hi ? hi < o.hi : face < o.face; }
  };
  std::vector<HalfEdge> he;
  he.reserve(3 * nf);
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = d->tri[f][k], b = d->tri[f][(k + 1) % 3];
      he.push_back({std::min(a, b), std::max(a, b), int(f), k});
    }
  std::sort(he.begin(), he.end());
  d->opposite.assign(nf, {-1, -1, -1});
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
    const bool pair = j - i == 2 && d->tri[he[i].face][he[i].k] != d->tri[he[i + 1].face][he[i + 1].k];
    if (!pair)
      throw std::invalid_argument("PlaneSlicer: mesh is not closed, manifold and consistently oriented");
    d->opposite[he[i].face][he[i].k] = he[i + 1].face;
    d->opposite[he[i + 1].face][he[i + 1].k] = he[i].face;
    i = j;
  }
  data_ = std::move(d);
  stamp_.assign(nf, 0);
}

PlaneSlicer::PlaneSlicer(const PlaneSlicer& o) : data_(o.data_), stamp_(o.stamp_.size(), 0) {}
PlaneSlicer& PlaneSlicer::operator=(const PlaneSlicer& o) {
  if (this != &o) {
    data_ = o.data_;
    stamp_.assign(o.stamp_.size(), 0);
    generation_ = 0;
  }
  return *this;
}
PlaneSlicer::PlaneSlicer(PlaneSlicer&&) noexcept = default;
PlaneSlicer& PlaneSlicer::operator=(PlaneSlicer&&) noexcept = default;
PlaneSlicer::~PlaneSlicer() = default;

std::size_t PlaneSlicer::num_faces() const { return data_->tri.size(); }
double PlaneSlicer::bbox_diagonal() const { return data_->diagonal; }

core::Section PlaneSlicer::slice(const core::Pose& O_T_plane) {
  core::Section s;
  slice(O_T_plane, s);
  return s;
}

void PlaneSlicer::slice(const core::Pose& O_T_plane, core::Section& out) {
  const Data& d = *data_;
  const Eigen::Matrix3d Rt = O_T_plane.linear().transpose();  // rows: plane x, y, z axes
  const Eigen::Vector3d ex = Rt.row(0), ey = Rt.row(1), ez = Rt.row(2);
  const Eigen::Vector3d o = O_T_plane.translation();
  const double ez_o = ez.dot(o), ex_o = ex.dot(o), ey_o = ey.dot(o);
  const Eigen::Vector3d ez_abs = ez.cwiseAbs();

  if (++generation_ == 0) {
    std::fill(stamp_.begin(), stamp_.end(), 0);
    generation_ = 1;
  }
  std::size_t used = 0;  // loops filled in `out`, whose storage is reused

  auto dist = [&](int v) { return ez.dot(d.vertices[v]) - ez_o; };
  // Signs of the three vertices (bit k: vertex k is on or above the plane).
  auto signs = [&](int f) {
    const auto& t = d.tri[f];
    return int(dist(t[0]) >= 0) | int(dist(t[1]) >= 0) << 1 | int(dist(t[2]) >= 0) << 2;
  };
  // The edge k along which the face's boundary goes from above to below (enters) or from
  // below to above (leaves), face boundary counter-clockwise about the outward normal.
  auto edge_where = [](int bits, bool above_to_below) {
    for (int k = 0; k < 3; ++k) {
      const bool a = bits >> k & 1, b = bits >> ((k + 1) % 3) & 1;
      if (above_to_below ? (a && !b) : (!a && b)) return k;
    }
    return -1;
  };
  // Crossing of edge (a, b), computed from the sorted pair so both faces get the same point.
  auto crossing = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    const Eigen::Vector3d& pa = d.vertices[a];
    const Eigen::Vector3d& pb = d.vertices[b];
    const double da = dist(a), db = dist(b);
    const double t = da / (da - db);
    const Eigen::Vector2d qa(ex.dot(pa) - ex_o, ey.dot(pa) - ey_o), qb(ex.dot(pb) - ex_o, ey.dot(pb) - ey_o);
    return Eigen::Vector2d(qa + t * (qb - qa));
  };

  auto walk = [&](int f0, int bits0) {
    if (used == out.loops.size()) out.loops.emplace_back();
    core::Loop& loop = out.loops[used++];
    loop.points.clear();
    loop.normals.clear();
    int f = f0, bits = bits0;
    int k_in = edge_where(bits, true);
    loop.points.push_back(crossing(d.tri[f][k_in], d.tri[f][(k_in + 1) % 3]));
    for (std::size_t steps = 0;; ++steps) {
      if (steps > d.tri.size()) throw std::logic_error("PlaneSlicer: a section loop does not close");
      stamp_[f] = generation_;
      loop.normals.push_back(Rt * d.normal[f]);
      const int k_out = edge_where(bits, false);
      const int g = d.opposite[f][k_out];
      if (g == f0) break;
      loop.points.push_back(crossing(d.tri[f][k_out], d.tri[f][(k_out + 1) % 3]));
      f = g;
      bits = signs(f);
    }
  };

  // Descend the hierarchy: a box is kept when the plane passes within its half-extent.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = d.nodes[stack[--top]];
    const double c = ez.dot(n.center) - ez_o, r = ez_abs.dot(n.half);
    if (std::abs(c) > r * (1 + 1e-12) + 1e-12 * d.diagonal) continue;
    if (n.count == 0) {
      const int self = int(&n - d.nodes.data());
      stack[top++] = n.first;
      stack[top++] = self + 1;
      continue;
    }
    for (int f = n.first; f < n.first + n.count; ++f) {
      if (stamp_[f] == generation_) continue;
      const int bits = signs(f);
      if (bits == 0 || bits == 7) continue;
      walk(f, bits);
    }
  }
  out.loops.resize(used);
}

}  // namespace usvs::slicing
