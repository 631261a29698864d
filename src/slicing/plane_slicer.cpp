#include "usvs/slicing/plane_slicer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#if defined(__GNUC__) || defined(__clang__)
#define USVS_PREFETCH(p) __builtin_prefetch(p)
#else
#define USVS_PREFETCH(p) ((void)0)
#endif

namespace usvs::slicing {

namespace {
// Faces per leaf of the hierarchy. Larger leaves mean fewer boxes to test per slice but more
// faces to test; 16 measured best overall at 10k to 1M faces (docs/benchmarks.md).
constexpr int kLeafSize = 16;

// A box containing the faces below, in single precision (half the memory of double: the
// descent is bound by memory latency), rounded outwards so that it contains the exact box.
struct Node {
  float center[3], half[3];
  int first = 0;  // leaf: first face; inner: right child (left child is next)
  int count = 0;  // leaf: number of faces; inner: 0
};

constexpr int kNext[3] = {1, 2, 0};  // (k + 1) % 3
constexpr int kPrev[3] = {2, 0, 1};  // (k + 2) % 3
// For the signs of a face's vertices (bit k: vertex k on or above the plane), the edge
// k = (vertex k above, vertex k + 1 below) along which the face boundary, counter-clockwise
// about the outward normal, goes down through the plane; -1 if the plane misses the face.
constexpr int kEnter[8] = {-1, 0, 1, 1, 2, 0, 2, -1};

float round_up(double x) {
  const float f = float(x);
  return double(f) >= x ? f : std::nextafter(f, std::numeric_limits<float>::infinity());
}
}  // namespace

struct PlaneSlicer::Data {
  std::vector<Eigen::Vector3d> vertices;     // numbered in order of first use by `tri`
  std::vector<std::array<int, 3>> tri;       // faces in hierarchy order
  std::vector<std::array<int, 3>> across;    // across edge k = (tri[k], tri[k+1]): 4 * face + the edge's index there
  std::vector<Eigen::Vector3d> normal;       // unit outward face normals
  std::vector<Node> nodes;
  double diagonal = 0;
  double scale = 0;  // the largest |vertex|: with |plane offset|, the size of rounding errors in distances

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
    const Eigen::Vector3d center = (lo + hi) / 2, half = (hi - lo) / 2;
    Node node{{}, {}, begin, end - begin};
    for (int k = 0; k < 3; ++k) {
      node.center[k] = float(center[k]);
      node.half[k] = round_up(half[k] + std::abs(center[k] - double(node.center[k])));
    }
    nodes.push_back(node);
    if (id == 0) diagonal = 2 * half.norm();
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
  const std::size_t nf = mesh.faces.size(), nv = mesh.vertices.size();
  if (nf == 0) throw std::invalid_argument("PlaneSlicer: empty mesh");
  if (nf >= (std::size_t(1) << 29)) throw std::invalid_argument("PlaneSlicer: too many faces");
  for (const auto& t : mesh.faces)
    for (int v : t)
      if (v < 0 || std::size_t(v) >= nv) throw std::invalid_argument("PlaneSlicer: a face refers to a missing vertex");
  auto d = std::make_shared<Data>();

  // Hierarchy over face centroids; faces are stored in its leaf order for locality.
  std::vector<Eigen::Vector3d> centroid(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& [a, b, c] = mesh.faces[f];
    centroid[f] = (mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0;
  }
  std::vector<int> order(nf);
  std::iota(order.begin(), order.end(), 0);
  d->nodes.reserve(4 * nf / kLeafSize + 2);
  d->build(order, 0, int(nf), centroid, mesh);

  // Faces in hierarchy order; vertices renumbered in order of first use by them, so that
  // neighbouring faces' vertices are near in memory too (unused vertices are dropped).
  d->tri.resize(nf);
  d->normal.resize(nf);
  std::vector<int> renumber(nv, -1);
  d->vertices.reserve(nv);
  for (std::size_t i = 0; i < nf; ++i) {
    d->tri[i] = mesh.faces[order[i]];
    d->normal[i] = mesh.face_normal(order[i]);
    for (int& v : d->tri[i]) {
      if (renumber[v] < 0) {
        renumber[v] = int(d->vertices.size());
        d->vertices.push_back(mesh.vertices[v]);
        d->scale = std::max(d->scale, mesh.vertices[v].norm());
      }
      v = renumber[v];
    }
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
      const int a = d->tri[f][k], b = d->tri[f][kNext[k]];
      he.push_back({std::min(a, b), std::max(a, b), int(f), k});
    }
  std::sort(he.begin(), he.end());
  d->across.assign(nf, {-1, -1, -1});
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].lo == he[i].lo && he[j].hi == he[i].hi) ++j;
    const bool pair = j - i == 2 && d->tri[he[i].face][he[i].k] != d->tri[he[i + 1].face][he[i + 1].k];
    if (!pair)
      throw std::invalid_argument("PlaneSlicer: mesh is not closed, manifold and consistently oriented");
    d->across[he[i].face][he[i].k] = 4 * he[i + 1].face + he[i + 1].k;
    d->across[he[i + 1].face][he[i + 1].k] = 4 * he[i].face + he[i].k;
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
  // A box is skipped only when the plane misses it by more than this, far above the rounding
  // errors of the distances (so that no face the signs below call crossed is skipped), also
  // for a plane origin or a mesh far from the object origin.
  const double slack = 1e-12 * (d.diagonal + d.scale + std::abs(ez_o));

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
  // A vertex in the plane frame: signed distance z (the same number as dist) and in-plane
  // coordinates q.
  struct Vx {
    double z;
    Eigen::Vector2d q;
  };
  auto vx = [&](int v) {
    const Eigen::Vector3d& p = d.vertices[v];
    return Vx{ez.dot(p) - ez_o, Eigen::Vector2d(ex.dot(p) - ex_o, ey.dot(p) - ey_o)};
  };
  // Crossing of edge (a, b), computed from the sorted pair so that both faces of the edge would
  // get the same point.
  auto crossing = [](int a, int b, const Vx* A, const Vx* B) {
    if (a > b) std::swap(A, B);
    const double t = A->z / (A->z - B->z);
    return Eigen::Vector2d(A->q + t * (B->q - A->q));
  };

  // Walks the loop through face f0 (crossed, signs bits0). The boundary of each crossed face
  // goes down through the plane along its entry edge (a above, b below), so its third vertex c
  // alone decides the exit edge: (b, c) when c is above, (c, a) when below. The next face is
  // entered along the exit edge reversed, so one new vertex is looked at per segment. The two
  // faces the loop may go on to are prefetched while c is fetched.
  auto walk = [&](int f0, int bits0) {
    if (used == out.loops.size()) out.loops.emplace_back();
    core::Loop& loop = out.loops[used++];
    loop.points.clear();
    loop.normals.clear();
    int f = f0;
    int k_in = kEnter[bits0];
    int a = d.tri[f][k_in], b = d.tri[f][kNext[k_in]];
    Vx A = vx(a), B = vx(b);
    loop.points.push_back(crossing(a, b, &A, &B));
    for (std::size_t steps = 0;; ++steps) {
      if (steps > d.tri.size()) throw std::logic_error("PlaneSlicer: a section loop does not close");
      const int k_bc = kNext[k_in], k_ca = kPrev[k_in];  // the two other edges
      const int g_bc = d.across[f][k_bc], g_ca = d.across[f][k_ca];
      USVS_PREFETCH(&d.tri[g_bc >> 2]);
      USVS_PREFETCH(&d.tri[g_ca >> 2]);
      USVS_PREFETCH(&d.across[g_bc >> 2]);
      USVS_PREFETCH(&d.across[g_ca >> 2]);
      stamp_[f] = generation_;
      loop.normals.push_back(Rt * d.normal[f]);
      const int c = d.tri[f][k_ca];
      const Vx C = vx(c);
      const bool c_above = C.z >= 0;
      const int next = c_above ? g_bc : g_ca;
      if (next >> 2 == f0) break;
      if (c_above) {  // exit (b, c): enter the next face along (c above, b below)
        loop.points.push_back(crossing(b, c, &B, &C));
        a = c;
        A = C;
      } else {  // exit (c, a): enter it along (a above, c below)
        loop.points.push_back(crossing(c, a, &C, &A));
        b = c;
        B = C;
      }
      f = next >> 2;
      k_in = next & 3;
    }
  };

  // Descend the hierarchy: a box is kept when the plane passes within its half-extent.
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = d.nodes[stack[--top]];
    const double c = ez.x() * n.center[0] + ez.y() * n.center[1] + ez.z() * n.center[2] - ez_o;
    const double r = ez_abs.x() * n.half[0] + ez_abs.y() * n.half[1] + ez_abs.z() * n.half[2];
    if (std::abs(c) > r * (1 + 1e-12) + slack) continue;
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
