// Volumes -> surface meshes with CGAL Mesh_3 on a grey-level image: the only Mesh_3 unit.
#include "usvs/segmentation/volume_to_mesh.hpp"

#include <algorithm>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/ImageIO.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_3/initialize_triangulation_from_gray_image.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Mesh_3/Dump_c3t3.h>
#include <CGAL/exceptions.h>
#include <CGAL/make_mesh_3.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <iostream>
#include <limits>
#include <mutex>
#include <thread>
#include <map>
#include <sstream>
#include <stdexcept>

#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"

namespace usvs::segmentation {

namespace {

#ifdef USVS_MESH3_PARALLEL
using Concurrency_tag = CGAL::Parallel_tag;
#else
using Concurrency_tag = CGAL::Sequential_tag;  // deterministic: tests compare numbers
#endif
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, Concurrency_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;
namespace params = CGAL::parameters;

}  // namespace
}  // namespace usvs::segmentation

// On a failed assertion Mesh_3 writes its triangulation to dump-bug.* (dump-crash.*, ...) in
// the working directory before it throws: nothing is written for this program's complex.
template <>
struct CGAL::Dump_c3t3<usvs::segmentation::C3t3, true> {
  void dump_c3t3(const usvs::segmentation::C3t3&, const std::string&) const {}
};
template <>
struct CGAL::Dump_c3t3<usvs::segmentation::C3t3, false> {
  void dump_c3t3(const usvs::segmentation::C3t3&, const std::string&) const {}
};

namespace usvs::segmentation {
namespace {

// CGAL's seeding prints its progress on std::cout, which is the CLI's JSON channel: it is
// kept in a string instead (and one line of it reported).
class CaptureCout {
 public:
  CaptureCout() : saved_(std::cout.rdbuf(text_.rdbuf())) {}
  ~CaptureCout() { std::cout.rdbuf(saved_); }
  CaptureCout(const CaptureCout&) = delete;
  CaptureCout& operator=(const CaptureCout&) = delete;
  [[nodiscard]] std::string text() const { return text_.str(); }

 private:
  std::ostringstream text_;
  std::streambuf* saved_;
};

}  // namespace

double default_facet_size(const core::Volume& v) { return std::max(1.0, 2 * v.spacing.maxCoeff()); }

double default_facet_distance(const core::Volume& v, double facet_size_mm) {
  return std::max(facet_size_mm / 20, 0.5 * v.spacing.maxCoeff());
}

core::TriMesh volume_to_mesh(const core::Volume& v, double iso, bool below, double facet_size_mm,
                             const std::function<void(const std::string&)>& progress) {
  if (!(facet_size_mm > 0) || !std::isfinite(facet_size_mm)) throw std::invalid_argument("volume_to_mesh: facet size must be positive");
  if (!std::isfinite(iso)) throw std::invalid_argument("volume_to_mesh: iso value must be finite");
  MeshOptions o;
  o.iso = iso;
  o.below = below;
  o.facet_size_mm = facet_size_mm;
  return volume_to_mesh(v, o, progress);
}

core::TriMesh volume_to_mesh(const core::Volume& v, const MeshOptions& o, const std::function<void(const std::string&)>& progress) {
  std::mutex say_mutex;  // the ticker thread below says things too
  auto say = [&](const std::string& s) {
    const std::lock_guard<std::mutex> lock(say_mutex);
    if (progress) progress(s);
  };
  const double facet_size_mm = o.facet_size_mm > 0 ? o.facet_size_mm : default_facet_size(v);
  const double distance = o.facet_distance_mm > 0 ? o.facet_distance_mm : default_facet_distance(v, facet_size_mm);
  if (!std::isfinite(facet_size_mm) || !(o.facet_size_mm >= 0)) throw std::invalid_argument("volume_to_mesh: facet size must be positive");
  if (!std::isfinite(distance) || !(o.facet_distance_mm >= 0)) throw std::invalid_argument("volume_to_mesh: facet distance must be positive");
  if (v.size.minCoeff() < 2 || v.data.size() != std::size_t(v.size.x()) * std::size_t(v.size.y()) * std::size_t(v.size.z()))
    throw core::InputError("volume_to_mesh: the volume must have at least two voxels along each axis");
  const core::Volume field = object_field(v, o);  // the object is field > 0

  // The level is moved off the grid values, always. A sample exactly on the level (an integer
  // iso on an integer image) makes the surface pass through grid points, where Mesh_3's
  // bisections along the grid lines of its seeding land on the same point twice ("... is
  // already inserted on surface"); and an iso halfway between grid values (75 on 0/50/100,
  // 100.5 on integers) puts the saddles of the trilinear interpolant exactly on the level, where
  // the surface crosses itself and the manifold refinement never ends. The level is raised by
  // an irrational-looking fraction (0.000618) of the smallest gap between it and a sample above
  // it: no sample equals it (a value equal to the iso stays outside, the rule), no sum of
  // samples is exactly balanced on it, and the surface moves by less than a thousandth of a voxel.
  float gap = std::numeric_limits<float>::infinity();
  bool tie = false;
  std::size_t inside = 0;
  Eigen::Vector3i lo = v.size, hi = Eigen::Vector3i::Constant(-1);  // the inside voxels' box
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const float x = field.at(i, j, k);
        tie |= x == 0;
        if (x > 0) {
          gap = std::min(gap, x), ++inside;
          lo = lo.cwiseMin(Eigen::Vector3i(i, j, k)), hi = hi.cwiseMax(Eigen::Vector3i(i, j, k));
        }
      }
  const float shift = gap * 0.000618034f;
  // Mesh_3 sees the inside voxels' box and one voxel of background around it (clamped to the
  // volume): the field is negative beyond it, so the surface is the same, for less seeding work.
  lo = (lo.array() - 1).max(0).matrix();
  hi = (hi.array() + 1).min(v.size.array() - 1).matrix();
  for (int a = 0; a < 3; ++a)  // at least two voxels along each axis
    if (hi[a] == lo[a]) (lo[a] > 0 ? lo[a] : hi[a]) += lo[a] > 0 ? -1 : 1;
  const Eigen::Vector3i crop = hi - lo + Eigen::Vector3i::Ones();
  _image* im = _createImage(std::size_t(crop.x()), std::size_t(crop.y()), std::size_t(crop.z()), 1, v.spacing.x(), v.spacing.y(),
                            v.spacing.z(), sizeof(float), WK_FLOAT, SGN_SIGNED);
  if (im == nullptr) throw std::bad_alloc();
  auto* data = static_cast<float*>(im->data);
  for (int k = 0; k < crop.z(); ++k)
    for (int j = 0; j < crop.y(); ++j)
      for (int i = 0; i < crop.x(); ++i)
        data[std::size_t(i) + std::size_t(crop.x()) * (std::size_t(j) + std::size_t(crop.y()) * std::size_t(k))] =
            field.at(lo.x() + i, lo.y() + j, lo.z() + k) - shift;
  // Crop voxel (i, j, k) at (i sx, j sy, k sz) in CGAL's frame; volume voxel lo + (i, j, k).
  const Eigen::Vector3d crop_origin = v.origin + v.direction * v.spacing.cwiseProduct(lo.cast<double>());
  const CGAL::Image_3 image(im);  // owns im
  say(std::to_string(v.size.x()) + " x " + std::to_string(v.size.y()) + " x " + std::to_string(v.size.z()) + " voxels, " +
      std::to_string(inside) + " inside the object" + (tie ? " (samples on the iso value: counted outside)" : "") + "; meshing " +
      std::to_string(crop.x()) + " x " + std::to_string(crop.y()) + " x " + std::to_string(crop.z()) + " about it");

  // Beyond the voxel centres' box the value is -1: background, so pieces touching the box are
  // closed along it. Only the sign of the interpolated field matters to Mesh_3 (bisection on
  // the label value > 0).
  const Domain domain = Domain::create_gray_image_mesh_domain(image, params::iso_value = 0.0f, params::value_outside = -1.0f,
                                                              params::relative_error_bound = 1e-5);
  const Criteria criteria(params::facet_angle = 30, params::facet_size = facet_size_mm, params::facet_distance = distance,
                          params::cell_radius_edge_ratio = 3);

  // The refinement stops at the vertex limit instead of running on.
  CGAL::Mesh_error_code error = CGAL::CGAL_MESH_3_NO_ERROR;
  CGAL::parameters::internal::Mesh_3_options limits;
  limits.maximal_number_of_vertices = o.max_vertices;
  limits.pointer_to_error_code = &error;
  std::atomic<bool> stop{false};  // set by the ticker past o.max_seconds
  limits.pointer_to_stop_atomic_boolean = &stop;

  // Mesh_3 has no progress callback: a ticker thread says how long the refinement has run.
  std::mutex tick_mutex;
  std::condition_variable tick;
  bool done = false;
  const auto t0 = std::chrono::steady_clock::now();
  std::thread ticker([&] {
    std::unique_lock<std::mutex> lock(tick_mutex);
    for (int s = 2; !tick.wait_for(lock, std::chrono::seconds(2), [&] { return done; }); s += 2) {
      say("meshing, " + std::to_string(s) + " s");
      if (o.max_seconds > 0 && s >= o.max_seconds) stop = true;
    }
  });
  auto stop_ticker = [&] {
    {
      const std::lock_guard<std::mutex> lock(tick_mutex);
      done = true;
    }
    tick.notify_all();
    if (ticker.joinable()) ticker.join();
  };

  // Seeds on every connected piece of the thresholded voxels (make_mesh_3's default seeding
  // shoots random rays and can miss small pieces).
  // The seeding shoots rays in random directions from CGAL's default generator, which is
  // seeded from the clock: reseeded here so that a volume always gives the same mesh.
  CGAL::get_default_random() = CGAL::Random(0);
  C3t3 c3t3;
  try {
    {
      const CaptureCout capture;
      initialize_triangulation_from_gray_image(c3t3, domain, image, criteria, 0.0f, float());
      const std::string log = capture.text();
      const auto at = log.find(" components were found");  // "  N components were found."
      if (at != std::string::npos) {
        const auto start = log.find_last_not_of("0123456789", at - 1);
        say("seeded " + log.substr(start + 1, at - start - 1) + " connected pieces");
      }
    }
    say("refining (facet size " + std::to_string(facet_size_mm) + " mm, distance " + std::to_string(distance) + " mm)");
    CGAL::refine_mesh_3(c3t3, domain, criteria, params::no_exude(), params::no_perturb(), params::manifold(), limits);
  } catch (const CGAL::Failure_exception& e) {
    stop_ticker();
    std::string what = e.message().empty() ? e.expression() : e.message();
    while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
    for (char& c : what)
      if (c == '\n') c = ' ';
    throw MeshingError("volume_to_mesh: CGAL Mesh_3 failed (" + what + " at " + e.filename() + ":" + std::to_string(e.line_number()) +
                       "); try another iso value or facet size");
  } catch (...) {
    stop_ticker();
    throw;
  }
  stop_ticker();
  if (error == CGAL::CGAL_MESH_3_MAXIMAL_NUMBER_OF_VERTICES_REACHED)
    throw MeshingError("volume_to_mesh: Mesh_3 stopped at " + std::to_string(o.max_vertices) +
                       " vertices: the surface is finer than the criteria follow (noise at this iso value?); try a larger facet "
                       "distance or size, or another iso value");
  if (error == CGAL::CGAL_MESH_3_STOPPED)
    throw MeshingError("volume_to_mesh: Mesh_3 stopped after " + std::to_string(o.max_seconds) +
                       " s (the time limit): the surface is finer than the criteria follow (noise at this iso value?); try a "
                       "larger facet distance or size, another iso value, or a longer limit");
  if (error != CGAL::CGAL_MESH_3_NO_ERROR) throw MeshingError("volume_to_mesh: Mesh_3 stopped before the end");
  say("refined in " + std::to_string(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()).substr(0, 5) + " s");

  // The boundary facets -> a welded triangle soup, each facet turned away from its inside
  // cell; orient_outward then makes every piece consistent and outward.
  const Tr& tr = c3t3.triangulation();
  const auto point = tr.geom_traits().construct_point_3_object();
  core::TriMesh mesh;
  std::map<Tr::Vertex_handle, int> index;
  auto vertex = [&](Tr::Vertex_handle h) {
    const auto [it, fresh] = index.emplace(h, int(mesh.vertices.size()));
    if (fresh) {
      const auto p = point(tr.point(h));
      mesh.vertices.push_back(crop_origin + v.direction * Eigen::Vector3d(p.x(), p.y(), p.z()));
    }
    return it->second;
  };
  for (auto f = c3t3.facets_in_complex_begin(); f != c3t3.facets_in_complex_end(); ++f) {
    Tr::Facet facet = *f;
    if (!c3t3.is_in_complex(facet.first)) facet = tr.mirror_facet(facet);
    const Tr::Cell_handle c = facet.first;
    const int i = facet.second;
    std::array<int, 3> t = {vertex(c->vertex((i + 1) & 3)), vertex(c->vertex((i + 2) & 3)), vertex(c->vertex((i + 3) & 3))};
    if (!tr.is_infinite(c->vertex(i))) {
      const auto q = point(tr.point(c->vertex(i)));
      const Eigen::Vector3d apex = crop_origin + v.direction * Eigen::Vector3d(q.x(), q.y(), q.z());
      const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &d = mesh.vertices[t[2]];
      if ((b - a).cross(d - a).dot(a - apex) < 0) std::swap(t[1], t[2]);
    }
    mesh.faces.push_back(t);
  }
  if (mesh.faces.empty())
    throw core::InputError("volume_to_mesh: no surface (the object is smaller than the facet size?)");
  say("refined: " + std::to_string(mesh.faces.size()) + " surface facets");

  io::orient_outward(mesh);
  const io::MeshCheck check = io::check_mesh(mesh);
  if (!check.ok())
    throw MeshingError("volume_to_mesh: the surface is not a closed manifold (" +
                           std::to_string(check.border_edges) + " border, " + std::to_string(check.nonmanifold_edges) +
                           " non-manifold, " + std::to_string(check.misoriented_edges) + " misoriented edges, " +
                           std::to_string(check.degenerate_faces) + " degenerate faces)");
  return mesh;
}

}  // namespace usvs::segmentation
