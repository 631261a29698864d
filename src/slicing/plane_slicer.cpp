#include "usvs/slicing/plane_slicer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>

#ifdef __linux__
#include <sys/mman.h>
#endif

#if defined(__GNUC__) || defined(__clang__)
#define USVS_PREFETCH(p) __builtin_prefetch(p)
#else
#define USVS_PREFETCH(p) ((void)0)
#endif

namespace usvs::slicing {

namespace {
// Faces per leaf of the hierarchy. Larger leaves mean fewer boxes to test per slice but more
// faces to test; with midpoint splits 32 measured best at 10k to 1M faces, 3-6 % ahead of 16
// (docs/benchmarks.md).
constexpr int kLeafSize = 32;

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

// Large arrays on transparent huge pages (2 MB, given on madvise): the slicer's arrays are
// built once and then read at random, so 4 KB pages cost a page fault each while building and
// many TLB misses while slicing (docs/benchmarks.md).
template <class T>
struct HugePages {
  using value_type = T;
  static constexpr std::size_t kHuge = std::size_t(2) << 20;
  HugePages() = default;
  template <class U>
  HugePages(const HugePages<U>&) {}
  T* allocate(std::size_t n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kHuge) return static_cast<T*>(::operator new(bytes));
    const std::size_t size = (bytes + kHuge - 1) / kHuge * kHuge;
    void* p = std::aligned_alloc(kHuge, size);
    if (!p) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
    (void)madvise(p, size, MADV_HUGEPAGE);  // a hint: without it, ordinary pages
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < kHuge) ::operator delete(p);
    else std::free(p);
  }
  template <class U>
  bool operator==(const HugePages<U>&) const { return true; }
  template <class U>
  bool operator!=(const HugePages<U>&) const { return false; }
};
template <class T>
using Array = std::vector<T, HugePages<T>>;

// A face in the hierarchy build: its centroid (single precision: only the split depends on it)
// kept with it, so that partitioning reads contiguous memory.
struct Item {
  float c[3];
  int face;
};

float round_up(double x) {
  const float f = float(x);
  return double(f) >= x ? f : std::nextafter(f, std::numeric_limits<float>::infinity());
}
}  // namespace

struct PlaneSlicer::Data {
  Array<Eigen::Vector3d> vertices;     // numbered in order of first use by `tri`
  Array<std::array<int, 3>> tri;       // faces in hierarchy order
  Array<std::array<int, 3>> across;    // across edge k = (tri[k], tri[k+1]): 4 * face + the edge's index there
  Array<Eigen::Vector3d> normal;       // unit outward face normals
  Array<Node> nodes;
  double diagonal = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // of the bounding box
  double scale = 0;  // the largest |vertex|: with |plane offset|, the size of rounding errors in distances

  // Builds the subtree over items[begin, end) and returns its node (nodes in preorder: children
  // after parents). Split at the middle of the centroids' longest extent (one partition pass);
  // at the median instead when that leaves a side empty, and from depth 40 on (so the depth,
  // hence the slice's stack of 128, stays below 40 + log2(faces)). The boxes come later (set_boxes), once the faces are
  // stored in this order.
  int build(Array<Item>& items, int begin, int end, int depth = 0) {
    const int id = int(nodes.size());
    nodes.push_back(Node{{}, {}, begin, end - begin});
    if (end - begin <= kLeafSize) return id;
    float clo[3] = {1e30f, 1e30f, 1e30f}, chi[3] = {-1e30f, -1e30f, -1e30f};
    for (int i = begin; i < end; ++i)
      for (int k = 0; k < 3; ++k) {
        clo[k] = std::min(clo[k], items[i].c[k]);
        chi[k] = std::max(chi[k], items[i].c[k]);
      }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    const float split = (clo[axis] + chi[axis]) / 2;
    int mid = depth < 40 ? int(std::partition(items.begin() + begin, items.begin() + end,
                                              [&](const Item& a) { return a.c[axis] < split; }) -
                               items.begin())
                         : begin;
    if (mid == begin || mid == end) {
      mid = (begin + end) / 2;
      std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                       [axis](const Item& a, const Item& b) { return a.c[axis] < b.c[axis]; });
    }
    nodes[id].count = 0;
    build(items, begin, mid, depth + 1);
    nodes[id].first = build(items, mid, end, depth + 1);
    return id;
  }

  // The boxes, children first: a leaf's exact box from its vertices, an inner node's the union of
  // its children's; stored in single precision, rounded outwards.
  void set_boxes() {
    Array<Eigen::Vector3d> lo(nodes.size()), hi(nodes.size());
    for (std::size_t i = nodes.size(); i-- > 0;) {
      const Node& n = nodes[i];
      if (n.count > 0) {
        lo[i] = hi[i] = vertices[tri[n.first][0]];
        for (int f = n.first; f < n.first + n.count; ++f)
          for (int v : tri[f]) {
            lo[i] = lo[i].cwiseMin(vertices[v]);
            hi[i] = hi[i].cwiseMax(vertices[v]);
          }
      } else {
        lo[i] = lo[i + 1].cwiseMin(lo[n.first]);
        hi[i] = hi[i + 1].cwiseMax(hi[n.first]);
      }
    }
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Eigen::Vector3d center = (lo[i] + hi[i]) / 2, half = (hi[i] - lo[i]) / 2;
      for (int k = 0; k < 3; ++k) {
        nodes[i].center[k] = float(center[k]);
        nodes[i].half[k] = round_up(half[k] + std::abs(center[k] - double(nodes[i].center[k])));
      }
    }
    diagonal = (hi[0] - lo[0]).norm();
    center = (lo[0] + hi[0]) / 2;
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
  Array<Item> items(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto& [a, b, c] = mesh.faces[f];
    const Eigen::Vector3f g = ((mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0).cast<float>();
    items[f] = Item{{g.x(), g.y(), g.z()}, int(f)};
  }
  d->nodes.reserve(4 * nf / kLeafSize + 2);
  d->build(items, 0, int(nf));

  // Faces in hierarchy order; vertices renumbered in order of first use by them, so that
  // neighbouring faces' vertices are near in memory too (unused vertices are dropped).
  d->tri.resize(nf);
  d->normal.resize(nf);
  Array<int> renumber(nv, -1);
  d->vertices.reserve(nv);
  for (std::size_t i = 0; i < nf; ++i) {
    d->tri[i] = mesh.faces[items[i].face];
    for (int& v : d->tri[i]) {
      if (renumber[v] < 0) {
        renumber[v] = int(d->vertices.size());
        d->vertices.push_back(mesh.vertices[v]);
        d->scale = std::max(d->scale, mesh.vertices[v].norm());
      }
      v = renumber[v];
    }
  }

  for (std::size_t i = 0; i < nf; ++i) {  // as TriMesh::face_normal, on the same vertex order
    const auto& [a, b, c] = d->tri[i];
    const Eigen::Vector3d n = (d->vertices[b] - d->vertices[a]).cross(d->vertices[c] - d->vertices[a]);
    const double len = n.norm();
    d->normal[i] = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  d->set_boxes();

  // Face adjacency: edge k = (a, b) of face f is shared with the one face g that has the edge
  // reversed, (b, a): among the faces around a (vertex -> corners, by counting sort), the
  // outgoing edge a -> b of f meets the incoming edge b -> a of g.
  const std::size_t nv2 = d->vertices.size();
  Array<int> first(nv2 + 1, 0), corner(3 * nf);  // corner: 4 * face + the vertex's index there
  for (const auto& t : d->tri)
    for (int v : t) ++first[v + 1];
  for (std::size_t v = 0; v < nv2; ++v) first[v + 1] += first[v];
  {
    Array<int> fill(first.begin(), first.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int j = 0; j < 3; ++j) corner[fill[d->tri[f][j]]++] = int(4 * f + j);
  }
  d->across.resize(nf);
  std::vector<int> next, prev, edge;  // around the current vertex a: per corner, a -> next, prev -> a
  for (std::size_t a = 0; a < nv2; ++a) {
    next.clear(), prev.clear(), edge.clear();
    for (int i = first[a]; i < first[a + 1]; ++i) {
      const int g = corner[i] >> 2, l = corner[i] & 3;
      next.push_back(d->tri[g][kNext[l]]);
      prev.push_back(d->tri[g][kPrev[l]]);
      edge.push_back(4 * g + kPrev[l]);  // g's edge kPrev[l] is prev -> a
    }
    for (std::size_t i = 0; i < next.size(); ++i) {
      int found = -1, reverse = 0, same = 0;
      for (std::size_t m = 0; m < next.size(); ++m) {
        if (prev[m] == next[i]) found = edge[m], ++reverse;
        same += next[m] == next[i];  // i itself, or another a -> b
      }
      if (reverse != 1 || same != 1)
        throw std::invalid_argument("PlaneSlicer: mesh is not closed, manifold and consistently oriented");
      const int f = corner[first[a] + int(i)] >> 2, j = corner[first[a] + int(i)] & 3;
      d->across[f][j] = found;  // f's edge j is a -> next[i]
    }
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
    near_.clear();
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

void PlaneSlicer::slice(const core::Pose& O_T_plane, core::Section& out, int slot) {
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

  // Walks the loop through face f (vertex distances z) if it is crossed.
  auto visit = [&](int f, double z0, double z1, double z2) {
    const int bits = int(z0 >= 0) | int(z1 >= 0) << 1 | int(z2 >= 0) << 2;  // bit k: vertex k on or above
    if (bits != 0 && bits != 7) walk(f, bits);
  };

  // The remembered faces serve when the plane lies within `margin` of the remembered plane
  // over the bounding sphere (centre, radius diagonal / 2): a face this plane crosses has a
  // point on it, which is within the margin of the remembered plane, so the face was near it.
  const double margin = 1e-3 * d.diagonal;
  auto moved_from = [&](const Eigen::Vector3d& ez0, double o0) {  // the bound of |z - z0| over the sphere
    return std::abs((ez - ez0).dot(d.center) - (ez_o - o0)) + (ez - ez0).norm() * d.diagonal / 2;
  };
  Near* near = nullptr;  // set: remember the faces near this plane
  if (slot >= 0) {
    if (std::size_t(slot) >= near_.size()) near_.resize(std::size_t(slot) + 1);
    Near& m = near_[std::size_t(slot)];
    const bool small_step = moved_from(m.last_ez, m.last_o) < margin;
    m.last_ez = ez;
    m.last_o = ez_o;
    if (m.valid && moved_from(m.ref_ez, m.ref_o) + 2 * slack < margin) {
      for (int f : m.faces) {
        if (stamp_[f] == generation_) continue;  // a loop went through it
        const auto& t = d.tri[f];
        visit(f, dist(t[0]), dist(t[1]), dist(t[2]));
      }
      out.loops.resize(used);
      return;
    }
    m.valid = false;
    m.faces.clear();
    if (small_step) near = &m;
  }

  // Descend the hierarchy: a box is kept when the plane passes within its half-extent (plus
  // the margin, when the faces near the plane are remembered).
  const double keep = slack + (near ? margin + slack : 0.0);
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = d.nodes[stack[--top]];
    const double c = ez.x() * n.center[0] + ez.y() * n.center[1] + ez.z() * n.center[2] - ez_o;
    const double r = ez_abs.x() * n.half[0] + ez_abs.y() * n.half[1] + ez_abs.z() * n.half[2];
    if (std::abs(c) > r * (1 + 1e-12) + keep) continue;
    if (n.count == 0) {
      const int self = int(&n - d.nodes.data());
      stack[top++] = n.first;
      stack[top++] = self + 1;
      continue;
    }
    const int end = n.first + n.count;
    if (!near) {
      for (int f = n.first; f < end; ++f) {
        if (stamp_[f] == generation_) continue;
        const auto& t = d.tri[f];
        visit(f, dist(t[0]), dist(t[1]), dist(t[2]));
      }
      continue;
    }
    for (int f = n.first; f < end; ++f) {
      if (stamp_[f] == generation_) {  // crossed, so near
        near->faces.push_back(f);
        continue;
      }
      const auto& t = d.tri[f];
      const double z0 = dist(t[0]), z1 = dist(t[1]), z2 = dist(t[2]);
      if (std::max(z0, std::max(z1, z2)) >= -(margin + slack) && std::min(z0, std::min(z1, z2)) <= margin + slack)
        near->faces.push_back(f);
      visit(f, z0, z1, z2);
    }
  }
  if (near) {
    near->ref_ez = ez;
    near->ref_o = ez_o;
    near->valid = true;
  }
  out.loops.resize(used);
}

}  // namespace usvs::slicing
