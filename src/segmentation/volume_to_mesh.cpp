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
#include <CGAL/make_mesh_3.h>

#include <cmath>
#include <iostream>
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

core::TriMesh volume_to_mesh(const core::Volume& v, double iso, bool below, double facet_size_mm,
                             const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  if (!(facet_size_mm > 0) || !std::isfinite(facet_size_mm)) throw std::invalid_argument("volume_to_mesh: facet size must be positive");
  if (!std::isfinite(iso)) throw std::invalid_argument("volume_to_mesh: iso value must be finite");
  const std::size_t n = v.data.size();
  if (v.size.minCoeff() < 2 || n != std::size_t(v.size.x()) * std::size_t(v.size.y()) * std::size_t(v.size.z()))
    throw core::InputError("volume_to_mesh: the volume must have at least two voxels along each axis");

  // The object is value > level in the image CGAL sees: the values are negated for `below`.
  const double sign = below ? -1.0 : 1.0, level = sign * iso;
  _image* im = _createImage(std::size_t(v.size.x()), std::size_t(v.size.y()), std::size_t(v.size.z()), 1,
                            v.spacing.x(), v.spacing.y(), v.spacing.z(), sizeof(float), WK_FLOAT, SGN_SIGNED);
  if (im == nullptr) throw std::bad_alloc();
  auto* data = static_cast<float*>(im->data);
  std::size_t inside = 0;
  for (std::size_t i = 0; i < n; ++i) {
    data[i] = float(sign * v.data[i]);
    inside += data[i] > level;
  }
  const CGAL::Image_3 image(im);  // owns im; voxel (i, j, k) at (i sx, j sy, k sz)
  if (inside == 0)
    throw core::InputError("volume_to_mesh: no voxel is " + std::string(below ? "below" : "above") + " the iso value " +
                           std::to_string(iso));
  say(std::to_string(v.size.x()) + " x " + std::to_string(v.size.y()) + " x " + std::to_string(v.size.z()) + " voxels, " +
      std::to_string(inside) + " on the object's side of " + std::to_string(iso));

  // Beyond the voxel centres' box the value is `level - 1`: background, so pieces touching
  // the box are closed along it.
  const Domain domain = Domain::create_gray_image_mesh_domain(image, params::iso_value = level,
                                                              params::value_outside = level - 1.0,
                                                              params::relative_error_bound = 1e-5);
  // For a labelled (two-valued) image the distance bound stays above half a voxel: below that
  // it would chase the voxel staircase instead of the organ's surface.
  const auto [lo, hi] = std::minmax_element(v.data.begin(), v.data.end());
  const bool labelled = std::all_of(v.data.begin(), v.data.end(), [&](float x) { return x == *lo || x == *hi; });
  const double distance = labelled ? std::max(facet_size_mm / 20, 0.5 * v.spacing.maxCoeff()) : facet_size_mm / 20;
  const Criteria criteria(params::facet_angle = 30, params::facet_size = facet_size_mm,
                          params::facet_distance = distance, params::cell_radius_edge_ratio = 3);

  // Seeds on every connected piece of the thresholded voxels (make_mesh_3's default seeding
  // shoots random rays and can miss small pieces).
  // The seeding shoots rays in random directions from CGAL's default generator, which is
  // seeded from the clock: reseeded here so that a volume always gives the same mesh.
  CGAL::get_default_random() = CGAL::Random(0);
  C3t3 c3t3;
  {
    const CaptureCout capture;
    initialize_triangulation_from_gray_image(c3t3, domain, image, criteria, level, float());
    const std::string log = capture.text();
    const auto at = log.find(" components were found");  // "  N components were found."
    if (at != std::string::npos) {
      const auto start = log.find_last_not_of("0123456789", at - 1);
      say("seeded " + log.substr(start + 1, at - start - 1) + " connected pieces");
    }
  }
  say("refining (facet size " + std::to_string(facet_size_mm) + " mm)");
  CGAL::refine_mesh_3(c3t3, domain, criteria, params::no_exude(), params::no_perturb(), params::manifold());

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
      mesh.vertices.push_back(v.origin + v.direction * Eigen::Vector3d(p.x(), p.y(), p.z()));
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
      const Eigen::Vector3d apex = v.origin + v.direction * Eigen::Vector3d(q.x(), q.y(), q.z());
      const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &d = mesh.vertices[t[2]];
      if ((b - a).cross(d - a).dot(a - apex) < 0) std::swap(t[1], t[2]);
    }
    mesh.faces.push_back(t);
  }
  if (mesh.faces.empty())
    throw core::InputError("volume_to_mesh: no surface at iso " + std::to_string(iso) + " (the object is smaller than the facet size?)");
  say("refined: " + std::to_string(mesh.faces.size()) + " surface facets");

  io::orient_outward(mesh);
  const io::MeshCheck check = io::check_mesh(mesh);
  if (!check.ok())
    throw core::InputError("volume_to_mesh: the surface at iso " + std::to_string(iso) + " is not a closed manifold (" +
                           std::to_string(check.border_edges) + " border, " + std::to_string(check.nonmanifold_edges) +
                           " non-manifold, " + std::to_string(check.misoriented_edges) + " misoriented edges, " +
                           std::to_string(check.degenerate_faces) + " degenerate faces)");
  return mesh;
}

}  // namespace usvs::segmentation
