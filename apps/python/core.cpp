// The library core in Python: meshes and volumes, poses, sections, moments, features and
// interaction matrices, the servo loop (docs/python.md). A thin shell: every function calls
// the library function of the same name.
#include <Eigen/SVD>
#include <cmath>
#include <optional>
#include <sstream>

#include "convert.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/moments/contour_moments.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace usvs::python {

Array as_matrix(py::handle obj, py::ssize_t rows, py::ssize_t cols, const std::string& what) {
  Array a = Array::ensure(obj);  // null (error cleared) when obj is not convertible
  if (!a) {
    throw core::InputError(what + " must be an array of numbers");
  }
  if (a.ndim() == 1 && a.shape(0) == 0 && rows < 0) a = Array(std::vector<py::ssize_t>{0, cols});  // [] : no points
  if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || a.shape(1) != cols) {
    std::ostringstream shape;
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape << (i ? ", " : "") << a.shape(i);
    throw core::InputError(what + " must have shape (" + (rows >= 0 ? std::to_string(rows) : std::string("n")) + ", " +
                           std::to_string(cols) + "), not (" + shape.str() + ")");
  }
  return a;
}

core::Pose to_pose(py::handle obj, const std::string& what) {
  const Array a = as_matrix(obj, 4, 4, what);
  Eigen::Matrix4d M;
  const auto r = a.unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) M(i, j) = r(i, j);
  try {
    return core::pose_from_matrix(M);
  } catch (const core::InputError& e) {
    throw core::InputError(what + ": " + e.what());
  }
}

Eigen::Matrix4d from_pose(const core::Pose& T) { return T.matrix(); }

features::ProbeKind to_probe(const std::string& s) {
  if (s == "multi") return features::ProbeKind::multi;
  if (s == "single") return features::ProbeKind::single;
  throw core::InputError("probe must be multi or single, not '" + s + "'");
}
const char* probe_name(features::ProbeKind k) { return k == features::ProbeKind::multi ? "multi" : "single"; }

core::Section to_section(py::handle obj) {
  if (py::isinstance<core::Section>(obj)) return obj.cast<core::Section>();
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
    throw core::InputError("a section must be a usvs.Section or a list of (n, 2) loops");
  core::Section s;
  for (py::handle loop : obj) s.loops.push_back({to_points<2>(loop, "a loop"), {}});
  return s;
}

namespace {

// ---- meshes and volumes ------------------------------------------------------------------

core::TriMesh make_mesh(py::handle vertices, py::handle faces) {
  core::TriMesh m;
  m.vertices = to_points<3>(vertices, "vertices");
  const Array f = as_matrix(faces, -1, 3, "faces");
  const auto r = f.unchecked<2>();
  for (py::ssize_t i = 0; i < f.shape(0); ++i) {
    std::array<int, 3> t{};
    for (int j = 0; j < 3; ++j) {
      const double x = r(i, j);
      if (!(x >= 0 && x < double(m.vertices.size()) && x == std::floor(x)))
        throw core::InputError("faces: entry (" + std::to_string(i) + ", " + std::to_string(j) + ") is not a vertex index");
      t[std::size_t(j)] = int(x);
    }
    m.faces.push_back(t);
  }
  return m;
}

py::array_t<int> faces_array(const core::TriMesh& m) {
  py::array_t<int> a({py::ssize_t(m.faces.size()), py::ssize_t(3)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < m.faces.size(); ++i)
    for (int j = 0; j < 3; ++j) w(py::ssize_t(i), j) = m.faces[i][std::size_t(j)];
  return a;
}

core::Volume make_volume(py::handle data, py::handle spacing, py::handle origin, py::handle direction) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(data);
  if (!a || a.ndim() != 3) {
    PyErr_Clear();
    throw core::InputError("volume data must be a 3-D array of numbers, indexed [k, j, i]");
  }
  core::Volume v;
  v.size = Eigen::Vector3i(int(a.shape(2)), int(a.shape(1)), int(a.shape(0)));
  v.data.assign(a.data(), a.data() + a.size());
  auto vec3 = [](py::handle o, const char* what) {
    const Array x = as_matrix(py::module_::import("numpy").attr("reshape")(o, py::make_tuple(1, -1)), 1, 3, what);
    return Eigen::Vector3d(x.at(0, 0), x.at(0, 1), x.at(0, 2));
  };
  v.spacing = vec3(spacing, "spacing");
  v.origin = vec3(origin, "origin");
  const py::object dir = direction.is_none() ? py::cast(Eigen::Matrix3d::Identity().eval()) : py::reinterpret_borrow<py::object>(direction);
  const Array d = as_matrix(dir, 3, 3, "direction");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v.direction(i, j) = d.at(i, j);
  if (!(v.spacing.minCoeff() > 0) || !v.origin.allFinite() || !v.direction.allFinite())
    throw core::InputError("volume: spacing must be > 0, origin and direction finite");
  return v;
}

slicing::PlaneSlicer& slicer_of(py::handle mesh, std::optional<slicing::PlaneSlicer>& own) {
  if (py::isinstance<slicing::PlaneSlicer>(mesh)) return mesh.cast<slicing::PlaneSlicer&>();
  if (!py::isinstance<core::TriMesh>(mesh)) throw core::InputError("mesh must be a usvs.Mesh or a usvs.PlaneSlicer");
  return own.emplace(mesh.cast<const core::TriMesh&>());
}

// ---- features ----------------------------------------------------------------------------

features::FeatureSet feature_set(features::ProbeKind kind, const std::string& name) {
  if (name == "paper") return features::paper_features(kind);
  if (name == "extended") {
    if (kind != features::ProbeKind::multi) throw core::InputError("the extended features need the multi-plane probe");
    return features::extended_features();
  }
  throw core::InputError("features must be paper or extended, not '" + name + "'");
}

const features::View& complete(const features::View& v) {
  if (v.missing >= 0) throw core::InputError(std::string("plane ") + features::plane_name(v.missing) + " does not cut the object");
  return v;
}

std::vector<std::string> feature_names(const features::FeatureSet& set) {
  std::vector<std::string> out;
  for (const auto& f : set) out.push_back(features::feature_name(f));
  return out;
}

py::dict interaction_dict(const features::PlaneInteraction& L) {
  py::dict d;
  auto row = [](const features::Row6& r) { return Eigen::VectorXd(r.transpose()); };
  d["area"] = row(L.area);
  d["xg"] = row(L.xg);
  d["yg"] = row(L.yg);
  d["alpha"] = row(L.alpha);
  d["sqrt_a"] = row(L.sqrt_a);
  d["phi1"] = row(L.phi1);
  d["phi2"] = row(L.phi2);
  d["out_of_plane"] = L.out_of_plane;
  return d;
}

// ---- servo -------------------------------------------------------------------------------

template <class E>
E parse_enum(const std::string& s, std::initializer_list<std::pair<const char*, E>> names, const char* what) {
  std::string list;
  for (const auto& [n, e] : names) {
    if (s == n) return e;
    list += (list.empty() ? "" : ", ") + std::string(n);
  }
  throw core::InputError(std::string(what) + " must be " + list + ", not '" + s + "'");
}

servo::Desired desired_from(slicing::PlaneSlicer& slicer, features::ProbeKind kind, py::handle goal) {
  if (py::isinstance<servo::Desired>(goal)) return goal.cast<servo::Desired>();
  return servo::desired_from_pose(slicer, kind, to_pose(goal, "goal"));
}

}  // namespace

void bind_core(py::module_& m) {
  // ---- poses ----
  m.def("pose_from_vector", [](py::handle v) {
    const Array a = as_matrix(py::module_::import("numpy").attr("reshape")(v, py::make_tuple(1, -1)), 1, 6, "pose vector");
    core::Vector6d x;
    for (int i = 0; i < 6; ++i) x(i) = a.at(0, i);
    if (!x.allFinite()) throw core::InputError("pose vector: a number is not finite");
    return from_pose(core::pose_from_vector(x));
  }, py::arg("v"), "(tx, ty, tz mm, rx, ry, rz: rotation vector theta*u in degrees) -> 4x4 pose");
  m.def("pose_to_vector", [](py::handle T) { return Eigen::VectorXd(core::pose_to_vector(to_pose(T, "pose"))); }, py::arg("T"),
        "4x4 pose -> (tx, ty, tz mm, rx, ry, rz deg), rotation angle in [0, 180]");
  m.def("parse_pose", [](const std::string& s) { return from_pose(core::parse_pose(s)); }, py::arg("text"),
        "the command line's pose text (6 or 16 numbers, or a file holding them) -> 4x4 pose");
  m.def("exp_se3", [](const core::Vector6d& twist) { return from_pose(core::exp_se3(twist)); }, py::arg("twist"),
        "twist (vx, vy, vz, wx, wy, wz; mm, rad) -> 4x4 pose: the exponential map of SE(3)");
  m.def("log_se3", [](py::handle T) { return Eigen::VectorXd(core::log_se3(to_pose(T, "pose"))); }, py::arg("T"),
        "4x4 pose -> twist (inverse of exp_se3)");
  py::class_<core::PoseError>(m, "PoseError", "E = T_est^-1 T_true: |translation| (mm), rotation angle (deg), six components")
      .def_readonly("t_mm", &core::PoseError::t_mm)
      .def_readonly("r_deg", &core::PoseError::r_deg)
      .def_property_readonly("components", [](const core::PoseError& e) { return Eigen::VectorXd(e.components); })
      .def("__repr__", [](const core::PoseError& e) {
        return "PoseError(t_mm=" + std::to_string(e.t_mm) + ", r_deg=" + std::to_string(e.r_deg) + ")";
      });
  m.def("pose_error", [](py::handle T_est, py::handle T_true) {
    return core::pose_error(to_pose(T_est, "T_est"), to_pose(T_true, "T_true"));
  }, py::arg("T_est"), py::arg("T_true"));
  m.def("probe_T_plane", [](int i) {
    if (i < 0 || i > 2) throw core::InputError("plane index must be 0, 1 or 2");
    return from_pose(features::probe_T_plane(i));
  }, py::arg("i"), "plane i's frame in the probe frame (US0, US1, US2; docs/conventions.md)");

  // ---- meshes ----
  py::class_<core::TriMesh>(m, "Mesh", "A closed triangle mesh: vertices (n, 3) mm, faces (m, 3) vertex indices, outward")
      .def(py::init(&make_mesh), py::arg("vertices"), py::arg("faces"))
      .def_property("vertices", [](const core::TriMesh& t) { return from_points<3>(t.vertices); },
                    [](core::TriMesh& t, py::handle v) { t.vertices = to_points<3>(v, "vertices"); }, "(n, 3) float64, a copy")
      .def_property_readonly("faces", &faces_array, "(m, 3) int32, a copy")
      .def("signed_volume", &core::TriMesh::signed_volume)
      .def("surface_area", &core::TriMesh::surface_area)
      .def("bbox_min", &core::TriMesh::bbox_min)
      .def("bbox_max", &core::TriMesh::bbox_max)
      .def("__repr__", [](const core::TriMesh& t) {
        return "Mesh(" + std::to_string(t.vertices.size()) + " vertices, " + std::to_string(t.faces.size()) + " faces)";
      });
  m.def("load_mesh", &io::load_mesh, py::arg("path"), py::call_guard<py::gil_scoped_release>(),
        "read, check (closed, manifold) and orient a mesh file (STL, OBJ, PLY, OFF, ...)");
  m.def("save_mesh", &io::save_mesh, py::arg("path"), py::arg("mesh"), py::call_guard<py::gil_scoped_release>());
  m.def("check_mesh", [](const core::TriMesh& t) {
    const io::MeshCheck c = io::check_mesh(t);
    py::dict d;
    d["border_edges"] = c.border_edges;
    d["nonmanifold_edges"] = c.nonmanifold_edges;
    d["misoriented_edges"] = c.misoriented_edges;
    d["degenerate_faces"] = c.degenerate_faces;
    d["ok"] = c.ok();
    return d;
  }, py::arg("mesh"));
  m.def("geodesic_sphere", &core::geodesic_sphere, py::arg("n"), "unit sphere, 20 n^2 faces");
  m.def("ellipsoid", &core::ellipsoid, py::arg("a"), py::arg("b"), py::arg("c"), py::arg("n"));
  m.def("torus", &core::torus, py::arg("R"), py::arg("r"), py::arg("n_major"), py::arg("n_minor"));
  m.def("blob", &core::blob, py::arg("radius"), py::arg("bump"), py::arg("n"));

  // ---- volumes ----
  py::class_<core::Volume>(m, "Volume",
                           "A scalar volume: voxel (i, j, k) at origin + direction @ (spacing * (i, j, k)) mm; data[k, j, i]")
      .def(py::init(&make_volume), py::arg("data"), py::arg("spacing") = std::vector<double>{1, 1, 1},
           py::arg("origin") = std::vector<double>{0, 0, 0}, py::arg("direction") = py::none())
      .def_property_readonly("data", [](py::object self) {
        auto& v = self.cast<core::Volume&>();
        return py::array_t<float>({py::ssize_t(v.size.z()), py::ssize_t(v.size.y()), py::ssize_t(v.size.x())}, v.data.data(), self);
      }, "(nk, nj, ni) float32, a view of the volume's voxels")
      .def_property_readonly("size", [](const core::Volume& v) { return py::make_tuple(v.size.x(), v.size.y(), v.size.z()); },
                             "(ni, nj, nk)")
      .def_readonly("spacing", &core::Volume::spacing)
      .def_readonly("origin", &core::Volume::origin)
      .def_readonly("direction", &core::Volume::direction)
      .def("to_world", &core::Volume::to_world, py::arg("ijk"))
      .def("to_index", &core::Volume::to_index, py::arg("world"))
      .def("sample", &core::Volume::sample, py::arg("world"), py::arg("outside") = 0.0)
      .def("__repr__", [](const core::Volume& v) {
        return "Volume(" + std::to_string(v.size.x()) + " x " + std::to_string(v.size.y()) + " x " + std::to_string(v.size.z()) + ")";
      });
  m.def("load_volume", &io::load_volume, py::arg("path"), py::call_guard<py::gil_scoped_release>(),
        "MetaImage, NRRD, NIfTI or INRIMAGE; physical coordinates in LPS");
  m.def("save_volume", &io::save_volume, py::arg("path"), py::arg("volume"), py::call_guard<py::gil_scoped_release>());

  // ---- sections and moments ----
  py::class_<core::Section>(m, "Section",
                            "Closed polygons in a plane's (x, y) mm: outer loops counter-clockwise, holes clockwise")
      .def(py::init([](py::handle loops) { return to_section(loops); }), py::arg("loops"))
      .def_property_readonly("loops", [](const core::Section& s) {
        py::list l;
        for (const auto& loop : s.loops) l.append(from_points<2>(loop.points));
        return l;
      }, "list of (n, 2) float64 arrays")
      .def_property_readonly("normals", [](const core::Section& s) {
        py::list l;
        for (const auto& loop : s.loops) l.append(from_points<3>(loop.normals));
        return l;
      }, "per loop, (n, 3): the outward surface normal along segment k (points[k] -> points[k+1]) in the plane frame; (0, 3) without")
      .def_property_readonly("num_segments", &core::Section::num_segments)
      .def_property_readonly("empty", &core::Section::empty)
      .def("__len__", [](const core::Section& s) { return s.loops.size(); });

  py::class_<slicing::PlaneSlicer>(m, "PlaneSlicer", "Exact sections of a closed mesh by planes at any pose")
      .def(py::init<const core::TriMesh&>(), py::arg("mesh"), py::call_guard<py::gil_scoped_release>())
      .def("slice", [](slicing::PlaneSlicer& s, py::handle O_T_plane) { return s.slice(to_pose(O_T_plane, "O_T_plane")); },
           py::arg("O_T_plane"), "the section by the plane z = 0 of the frame O_T_plane (4x4: plane -> object)")
      .def_property_readonly("num_faces", &slicing::PlaneSlicer::num_faces)
      .def_property_readonly("bbox_diagonal", &slicing::PlaneSlicer::bbox_diagonal);

  py::class_<moments::Moments>(m, "Moments", "m[i, j] = integral of x^i y^j dA (i + j <= 3); mu: central")
      .def_property_readonly("m", [](const moments::Moments& M) {
        Eigen::Matrix4d a;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) a(i, j) = M.m[i][j];
        return a;
      })
      .def_property_readonly("mu", [](const moments::Moments& M) {
        Eigen::Matrix4d a;
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) a(i, j) = M.mu[i][j];
        return a;
      })
      .def_property_readonly("area", &moments::Moments::area)
      .def_property_readonly("xg", &moments::Moments::xg)
      .def_property_readonly("yg", &moments::Moments::yg);
  m.def("moments", [](py::handle section) { return moments::moments_of(to_section(section)); }, py::arg("section"),
        "moments of a Section or of a list of (n, 2) loops, by Green's theorem");

  py::class_<features::PlaneFeatures>(m, "PlaneFeatures", "xg, yg (mm), alpha (rad, modulo pi), area (mm^2), phi1, phi2")
      .def_readonly("xg", &features::PlaneFeatures::xg)
      .def_readonly("yg", &features::PlaneFeatures::yg)
      .def_readonly("alpha", &features::PlaneFeatures::alpha)
      .def_readonly("area", &features::PlaneFeatures::area)
      .def_readonly("phi1", &features::PlaneFeatures::phi1)
      .def_readonly("phi2", &features::PlaneFeatures::phi2);
  m.def("features_of", &features::features_of, py::arg("moments"));
  m.def("interaction", [](py::handle section, bool with_phi2) {
    const core::Section s = to_section(section);
    return interaction_dict(features::interaction_of(s, moments::moments_of(s), with_phi2));
  }, py::arg("section"), py::arg("with_phi2") = true,
        "one section's interaction rows (6,) per moment feature, in the plane's own frame");

  // ---- the probe ----
  m.def("plane_name", [](int i) {
    if (i < 0 || i > 2) throw core::InputError("plane index must be 0, 1 or 2");
    return std::string(features::plane_name(i));
  }, py::arg("i"));
  py::class_<features::PlaneView>(m, "PlaneView", "One plane's section, moments, features and interaction rows")
      .def_readonly("section", &features::PlaneView::section)
      .def_readonly("moments", &features::PlaneView::moments)
      .def_readonly("features", &features::PlaneView::features)
      .def_property_readonly("interaction", [](const features::PlaneView& p) { return interaction_dict(p.interaction); });
  py::class_<features::View>(m, "View", "What the probe sees at a pose: one PlaneView per plane")
      .def_property_readonly("probe", [](const features::View& v) { return probe_name(v.kind); })
      .def_readonly("planes", &features::View::planes)
      .def_property_readonly("missing", [](const features::View& v) -> std::optional<std::string> {
        if (v.missing < 0) return std::nullopt;
        return std::string(features::plane_name(v.missing));
      }, "the first plane that misses the object, or None")
      .def("feature_names", [](const features::View& v, const std::string& set) { return feature_names(feature_set(v.kind, set)); },
           py::arg("features") = "paper")
      .def("feature_vector", [](const features::View& v, const std::string& set) {
        return features::feature_vector(complete(v), feature_set(v.kind, set));
      }, py::arg("features") = "paper")
      .def("interaction_full", [](const features::View& v, const std::string& set) {
        return features::interaction_full(complete(v), feature_set(v.kind, set));
      }, py::arg("features") = "paper")
      .def("interaction_simplified", [](const features::View& v, const std::string& set) {
        return features::interaction_simplified(complete(v), feature_set(v.kind, set));
      }, py::arg("features") = "paper")
      .def_property_readonly("s", [](const features::View& v) {
        return features::feature_vector(complete(v), features::paper_features(v.kind));
      }, "the paper's features (multi: xg0, yg0, xg1, alpha1, alpha2, alpha0)")
      .def_property_readonly("L_full", [](const features::View& v) {
        return features::interaction_full(complete(v), features::paper_features(v.kind));
      }, "ds/dt = L_full v, v the probe twist in the probe frame (6 x 6)")
      .def_property_readonly("L_simplified", [](const features::View& v) -> std::optional<Eigen::MatrixXd> {
        if (v.kind != features::ProbeKind::multi) return std::nullopt;
        return features::interaction_simplified(complete(v), features::paper_features(v.kind));
      }, "the paper's simplified matrix (multi-plane probe; None for single)")
      .def_property_readonly("singular_values_full", [](const features::View& v) {
        return Eigen::VectorXd(
            Eigen::JacobiSVD<Eigen::MatrixXd>(features::interaction_full(complete(v), features::paper_features(v.kind))).singularValues());
      });
  m.def("observe", [](py::object mesh, py::handle preop_T_probe, const std::string& probe, bool interaction) {
    std::optional<slicing::PlaneSlicer> own;
    slicing::PlaneSlicer* slicer = &slicer_of(mesh, own);
    features::View v;
    features::observe(*slicer, to_probe(probe), to_pose(preop_T_probe, "preop_T_probe"), v, interaction);
    return v;
  }, py::arg("mesh"), py::arg("preop_T_probe"), py::arg("probe") = "multi", py::arg("interaction") = true,
        "slice a Mesh (or a PlaneSlicer) with the probe's planes at the 4x4 pose: a View");
  m.def("observe_sections", [](std::vector<core::Section> sections, const std::string& probe) {
    const features::ProbeKind kind = to_probe(probe);
    if (int(sections.size()) != features::num_planes(kind))
      throw core::InputError("observe_sections needs " + std::to_string(features::num_planes(kind)) + " sections");
    features::View v;
    features::observe_sections(kind, std::move(sections), v);
    return v;
  }, py::arg("sections"), py::arg("probe") = "multi", "a View from sections already in the planes' frames");

  // ---- servo ----
  using servo::ServoOptions;
  py::class_<ServoOptions>(m, "ServoOptions", "The servo loop's options (include/usvs/servo/servo_loop.hpp); strings for the choices")
      .def(py::init<>())
      .def_property("probe", [](const ServoOptions& o) { return probe_name(o.probe); },
                    [](ServoOptions& o, const std::string& s) { o.probe = to_probe(s); })
      .def_property("matrix", [](const ServoOptions& o) { return o.matrix == servo::MatrixKind::full ? "full" : "simplified"; },
                    [](ServoOptions& o, const std::string& s) {
                      o.matrix = parse_enum<servo::MatrixKind>(s, {{"full", servo::MatrixKind::full}, {"simplified", servo::MatrixKind::simplified}}, "matrix");
                    })
      .def_property("features", [](const ServoOptions& o) { return o.features == servo::FeatureChoice::paper ? "paper" : "extended"; },
                    [](ServoOptions& o, const std::string& s) {
                      o.features = parse_enum<servo::FeatureChoice>(s, {{"paper", servo::FeatureChoice::paper}, {"extended", servo::FeatureChoice::extended}}, "features");
                    })
      .def_readwrite("gain", &ServoOptions::gain)
      .def_readwrite("max_iterations", &ServoOptions::max_iterations)
      .def_readwrite("tolerance", &ServoOptions::tolerance)
      .def_readwrite("step_tolerance", &ServoOptions::step_tolerance)
      .def_readwrite("residual_tolerance", &ServoOptions::residual_tolerance)
      .def_readwrite("max_step_mm", &ServoOptions::max_step_mm)
      .def_readwrite("max_step_deg", &ServoOptions::max_step_deg)
      .def_readwrite("damping", &ServoOptions::damping)
      .def_readwrite("observability", &ServoOptions::observability)
      .def_readwrite("stagnation_window", &ServoOptions::stagnation_window)
      .def_readwrite("invariant_tolerance", &ServoOptions::invariant_tolerance)
      .def_readwrite("restarts", &ServoOptions::restarts)
      .def_readwrite("restart_mm", &ServoOptions::restart_mm)
      .def_readwrite("restart_deg", &ServoOptions::restart_deg)
      .def_readwrite("search_samples", &ServoOptions::search_samples)
      .def_readwrite("search_mm", &ServoOptions::search_mm)
      .def_readwrite("search_deg", &ServoOptions::search_deg)
      .def_property("symmetry", [](const ServoOptions& o) -> std::optional<py::tuple> {
        if (!o.symmetry) return std::nullopt;
        return py::make_tuple(o.symmetry->centre, o.symmetry->direction);
      }, [](ServoOptions& o, std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> axis) {
        if (!axis) o.symmetry.reset();
        else o.symmetry = servo::RevolutionAxis{axis->first, axis->second.normalized()};
      }, "None, or (centre, direction) of an axis of revolution in the object frame: the roll about it is not driven")
      .def_readwrite("keep_history", &ServoOptions::keep_history);

  py::class_<servo::Desired>(m, "Desired", "What the probe should see: the desired view")
      .def_readonly("view", &servo::Desired::view);
  m.def("desired_from_pose", [](slicing::PlaneSlicer& slicer, py::handle O_T_goal, const std::string& probe) {
    return servo::desired_from_pose(slicer, to_probe(probe), to_pose(O_T_goal, "O_T_goal"));
  }, py::arg("slicer"), py::arg("O_T_goal"), py::arg("probe") = "multi");
  m.def("desired_from_sections", [](std::vector<core::Section> sections, const std::string& probe) {
    const features::ProbeKind kind = to_probe(probe);
    if (int(sections.size()) != features::num_planes(kind))
      throw core::InputError("desired_from_sections needs " + std::to_string(features::num_planes(kind)) + " sections");
    return registration::desired_from_sections(kind, std::move(sections));
  }, py::arg("sections"), py::arg("probe") = "multi", "the desired view from sections in the planes' frames (intraoperative images)");

  py::class_<servo::Iteration>(m, "Iteration", "One servo iteration: the paper's features s, s - s_star, |s - s_star|, the pose")
      .def_readonly("k", &servo::Iteration::k)
      .def_readonly("phase", &servo::Iteration::phase)
      .def_readonly("s", &servo::Iteration::s)
      .def_readonly("error", &servo::Iteration::error)
      .def_readonly("error_norm", &servo::Iteration::error_norm)
      .def_property_readonly("pose", [](const servo::Iteration& it) { return from_pose(it.pose); });
  py::class_<servo::InvariantCheck>(m, "InvariantCheck")
      .def_readonly("name", &servo::InvariantCheck::name)
      .def_readonly("value", &servo::InvariantCheck::value)
      .def_readonly("desired", &servo::InvariantCheck::desired)
      .def_readonly("deviation", &servo::InvariantCheck::deviation);
  py::class_<servo::ServoResult>(m, "ServoResult", "How the servo loop ended, with its final pose and history")
      .def_property_readonly("status", [](const servo::ServoResult& r) { return std::string(servo::to_string(r.status)); })
      .def_property_readonly("success", &servo::ServoResult::success)
      .def_readonly("iterations", &servo::ServoResult::iterations)
      .def_readonly("restarts", &servo::ServoResult::restarts)
      .def_readonly("feature_error", &servo::ServoResult::feature_error)
      .def_property_readonly("pose", [](const servo::ServoResult& r) { return from_pose(r.pose); }, "final pose, 4x4 (O_T_probe)")
      .def_readonly("history", &servo::ServoResult::history)
      .def_property_readonly("error_norms", [](const servo::ServoResult& r) {
        Eigen::VectorXd e(Eigen::Index(r.history.size()));
        for (std::size_t i = 0; i < r.history.size(); ++i) e(Eigen::Index(i)) = r.history[i].error_norm;
        return e;
      }, "|s - s_star| per iteration of the attempt kept")
      .def_readonly("invariants", &servo::ServoResult::invariants)
      .def_readonly("singular_values", &servo::ServoResult::singular_values)
      .def_readonly("condition_number", &servo::ServoResult::condition_number)
      .def_readonly("unobservable", &servo::ServoResult::unobservable)
      .def_readonly("ms_per_iteration", &servo::ServoResult::ms_per_iteration)
      .def("__repr__", [](const servo::ServoResult& r) {
        return std::string("ServoResult(status='") + servo::to_string(r.status) + "', iterations=" + std::to_string(r.iterations) + ")";
      });
  m.def("servo", [](py::object mesh, py::handle start, py::handle goal, std::optional<ServoOptions> options, py::kwargs kw) {
    py::object opt = py::cast(options.value_or(ServoOptions{}));
    for (auto [key, value] : kw) {
      const std::string k = py::str(key);
      if (!py::hasattr(opt, k.c_str())) throw core::InputError("servo: unknown option '" + k + "'");
      py::setattr(opt, k.c_str(), value);
    }
    const ServoOptions o = opt.cast<ServoOptions>();
    std::optional<slicing::PlaneSlicer> own;
    slicing::PlaneSlicer* slicer = &slicer_of(mesh, own);
    const core::Pose T0 = to_pose(start, "start");
    const servo::Desired desired = desired_from(*slicer, o.probe, goal);
    if (int(desired.view.planes.size()) != features::num_planes(o.probe)) throw core::InputError("servo: the goal's probe differs from options.probe");
    features::View v0;
    features::observe(*slicer, o.probe, T0, v0, false);
    if (v0.missing >= 0) throw core::InputError(std::string("servo: at the start the probe's ") + features::plane_name(v0.missing) + " misses the object");
    if (desired.view.missing >= 0) throw core::InputError(std::string("servo: at the goal the probe's ") + features::plane_name(desired.view.missing) + " misses the object");
    py::gil_scoped_release release;
    return servo::servo(*slicer, T0, desired, o);
  }, py::arg("mesh"), py::arg("start"), py::arg("goal"), py::arg("options") = py::none(),
        "servo a virtual probe on a Mesh (or PlaneSlicer) from the 4x4 pose start until it sees what it sees at goal (a 4x4 pose "
        "or a Desired); options: a ServoOptions, or its fields as keywords");

  // ---- registration stages (the front door, Registration, is in registration.cpp) ----
  m.def("revolution_axis", [](const core::TriMesh& mesh, double rel_tol) -> std::optional<py::tuple> {
    const auto a = registration::revolution_axis(mesh, rel_tol);
    if (!a) return std::nullopt;
    return py::make_tuple(a->centre, a->direction);
  }, py::arg("mesh"), py::arg("rel_tol") = 0.02, "(centre, direction) of a body of revolution's axis, or None");
  m.def("pose_error_modulo_roll", [](py::handle T_est, py::handle T_true, const std::pair<Eigen::Vector3d, Eigen::Vector3d>& axis) {
    double roll = 0;
    const core::PoseError e = registration::pose_error_modulo_roll(to_pose(T_est, "T_est"), to_pose(T_true, "T_true"),
                                                                   {axis.first, axis.second.normalized()}, &roll);
    return py::make_tuple(e, roll);
  }, py::arg("T_est"), py::arg("T_true"), py::arg("axis"),
        "(PoseError, roll_deg): the error with the unobservable turn about axis = (centre, direction) factored out");
  m.def("contour_points_in_probe", [](const std::vector<core::Section>& sections, double spacing_mm) {
    if (sections.size() != 3) throw core::InputError("contour_points_in_probe needs the three planes' sections");
    if (!(spacing_mm > 0)) throw core::InputError("spacing_mm must be > 0");
    return from_points<3>(registration::contour_points_in_probe(sections, spacing_mm));
  }, py::arg("sections"), py::arg("spacing_mm"), "points along the contours, in the probe frame: (n, 3)");
}

}  // namespace usvs::python
