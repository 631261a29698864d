// The registration front door in Python (docs/python.md): Preop/Intraop descriptions,
// Settings and the named presets, Registration and its Result, the evaluation, and case files
// run as `usvs register CASE --json` runs them.
#include <cmath>

#include "convert.hpp"
#include "usvs/registration/case_file.hpp"
#include "usvs/registration/registration.hpp"

namespace usvs::python {

namespace {
using namespace registration;

const char* method_name(Method m) { return m == Method::vvs ? "vvs" : m == Method::icp ? "icp" : "icp-plane"; }
Method to_method(const std::string& s) {
  if (s == "vvs") return Method::vvs;
  if (s == "icp") return Method::icp;
  if (s == "icp-plane") return Method::icp_plane;
  throw core::InputError("method must be vvs, icp or icp-plane, not '" + s + "'");
}

/// A Settings, or a preset's name.
Settings to_settings(py::handle obj) {
  if (obj.is_none()) return Settings{};
  if (py::isinstance<py::str>(obj)) return preset(obj.cast<std::string>());
  if (py::isinstance<Settings>(obj)) return obj.cast<Settings>();
  throw core::InputError("settings must be a usvs.Settings or a preset's name");
}

std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> axis_tuple(const std::optional<Axis>& a) {
  if (!a) return std::nullopt;
  return std::pair{a->centre, a->direction};
}

py::dict fit_dict(const Fit& fit) {
  py::list planes;
  for (std::size_t i = 0; i < fit.planes.size(); ++i) {
    const PlaneFit& f = fit.planes[i];
    py::dict d;
    d["plane"] = features::plane_name(int(i));
    d["mean_mm"] = f.mean_mm;
    d["p95_mm"] = f.p95_mm;
    d["max_mm"] = f.max_mm;
    d["dice"] = f.dice;
    d["area_intraop_mm2"] = f.area_intraop_mm2;
    d["area_preop_mm2"] = f.area_preop_mm2;
    d["area_common_mm2"] = f.area_common_mm2;
    planes.append(d);
  }
  py::dict d;
  d["planes"] = planes;
  d["measured"] = fit.measured;
  d["gated"] = fit.gated;
  d["within_tolerance"] = fit.within;
  d["p95_tolerance_mm"] = fit.p95_tolerance_mm;
  d["min_dice"] = fit.min_dice;
  d["uncertainty_mm"] = fit.uncertainty_mm;
  d["uncertainty_deg"] = fit.uncertainty_deg;
  return d;
}

/// An image of one plane: a 2-D array (rows = v, columns = u), spacing (mm per pixel), origin
/// (the pixel position of the plane origin).
imaging::PlaneImage to_image(py::handle pixels, py::handle spacing, py::handle origin) {
  auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(pixels);
  if (!a || a.ndim() != 2) throw core::InputError("an image must be a 2-D array of numbers (rows, columns)");
  imaging::PlaneImage im;
  im.height = int(a.shape(0));
  im.width = int(a.shape(1));
  im.pixels.assign(a.data(), a.data() + a.size());
  const Array s = as_matrix(py::module_::import("numpy").attr("reshape")(spacing, py::make_tuple(1, -1)), 1, 2, "image spacing");
  const Array o = as_matrix(py::module_::import("numpy").attr("reshape")(origin, py::make_tuple(1, -1)), 1, 2, "image origin");
  im.spacing = Eigen::Vector2d(s.at(0, 0), s.at(0, 1));
  im.origin = Eigen::Vector2d(o.at(0, 0), o.at(0, 1));
  if (!(im.spacing.minCoeff() > 0) || !im.origin.allFinite()) throw core::InputError("image spacing must be > 0, origin finite");
  return im;
}

py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

}  // namespace

void bind_registration(py::module_& m) {
  // ---- descriptions ----
  py::class_<Preop>(m, "Preop",
                    "The preoperative side: a mesh (preoperative frame, mm), or a volume to segment at iso (or label); "
                    "pieces: 'all', 'largest' or a fraction of the largest (default as usvs mesh)")
      .def(py::init([](std::optional<core::TriMesh> mesh, std::optional<core::Volume> volume, std::optional<double> iso, bool below,
                       double facet_size_mm, std::optional<double> label, std::optional<std::string> pieces) {
             Preop p;
             if (mesh.has_value() == volume.has_value()) throw core::InputError("Preop needs a mesh or a volume (one of them)");
             if (mesh) p.mesh = std::move(*mesh);
             if (volume) {
               if (iso.has_value() == label.has_value()) throw core::InputError("Preop: a volume needs an iso value or a label (one of them)");
               if ((iso && !std::isfinite(*iso)) || (label && !std::isfinite(*label)))
                 throw core::InputError("Preop: the iso value or label must be finite");
               if (!(facet_size_mm >= 0)) throw core::InputError("Preop: facet_size_mm must be >= 0");
               PreopVolume v{std::move(*volume), iso.value_or(0), below, facet_size_mm, label};
               if (pieces) v.pieces = segmentation::parse_keep_pieces(*pieces);
               p.volume = std::move(v);
             }
             return p;
           }),
           py::kw_only(), py::arg("mesh") = py::none(), py::arg("volume") = py::none(), py::arg("iso") = py::none(),
           py::arg("below") = false, py::arg("facet_size_mm") = 0.0, py::arg("label") = py::none(), py::arg("pieces") = py::none());

  py::class_<Intraop>(m, "Intraop",
                      "What the intraoperative probe sees: sections (US0, US1, US2 in the planes' frames), images, a volume or "
                      "a mesh at intraop_T_probe")
      .def(py::init([](std::optional<std::vector<core::Section>> sections, std::optional<py::list> images,
                       std::optional<core::Volume> volume, std::optional<core::TriMesh> mesh, py::object intraop_T_probe,
                       py::object iso, bool below, double smoothing_mm, double min_area_fraction, double pixel_mm,
                       double half_width_mm, double sweep_mm) {
             Intraop q;
             const int given = int(sections.has_value()) + int(images.has_value()) + int(volume.has_value()) + int(mesh.has_value());
             if (given != 1) throw core::InputError("Intraop needs one of sections, images, volume or mesh");
             if (sections) {
               if (sections->size() != 3) throw core::InputError("Intraop: sections must be three (US0, US1, US2)");
               q.sections = std::move(*sections);
             }
             if (images) {
               if (images->size() != 3) throw core::InputError("Intraop: images must be three (US0, US1, US2), each (pixels, spacing, origin)");
               for (py::handle im : *images) {
                 const py::tuple t(py::reinterpret_borrow<py::object>(im));
                 if (t.size() != 3) throw core::InputError("Intraop: each image is (pixels, spacing, origin)");
                 q.images.push_back(to_image(t[0], t[1], t[2]));
               }
             }
             if (volume) q.volume = std::move(*volume);
             if (mesh) q.mesh = std::move(*mesh);
             if (!intraop_T_probe.is_none()) q.intraop_T_probe = to_pose(intraop_T_probe, "intraop_T_probe");
             if ((volume || mesh) && !q.intraop_T_probe) throw core::InputError("Intraop: a volume or a mesh needs intraop_T_probe");
             if (iso.is_none() || (py::isinstance<py::str>(iso) && iso.cast<std::string>() == "otsu")) q.segment.iso = std::nan("");
             else if (py::isinstance<py::str>(iso)) throw core::InputError("Intraop: iso must be a number or 'otsu'");
             else q.segment.iso = iso.cast<double>();
             q.segment.below = below;
             q.segment.smoothing_mm = smoothing_mm;
             q.segment.min_area_fraction = min_area_fraction;
             q.geometry.pixel_mm = pixel_mm;
             q.geometry.half_width_mm = half_width_mm;
             q.geometry.elevation_limit_mm = sweep_mm / 2;
             return q;
           }),
           py::kw_only(), py::arg("sections") = py::none(), py::arg("images") = py::none(), py::arg("volume") = py::none(),
           py::arg("mesh") = py::none(), py::arg("intraop_T_probe") = py::none(), py::arg("iso") = py::none(),
           py::arg("below") = false, py::arg("smoothing_mm") = imaging::SegmentOptions{}.smoothing_mm,
           py::arg("min_area_fraction") = imaging::SegmentOptions{}.min_area_fraction,
           py::arg("pixel_mm") = imaging::SliceGeometry{}.pixel_mm, py::arg("half_width_mm") = imaging::SliceGeometry{}.half_width_mm,
           py::arg("sweep_mm") = 0.0,
           "images: three (pixels 2-D array, spacing (mm per pixel, u and v), origin (pixel of the plane origin)); iso None or "
           "'otsu': Otsu's threshold; sweep_mm: the elevation imaged (volume; 0: none)")
      .def_property_readonly("intraop_T_probe", [](const Intraop& q) -> std::optional<Eigen::Matrix4d> {
        if (!q.intraop_T_probe) return std::nullopt;
        return from_pose(*q.intraop_T_probe);
      });

  // ---- settings and presets ----
  py::class_<IcpOptions>(m, "IcpOptions", "PCL's ICP options (include/usvs/registration/icp.hpp)")
      .def(py::init<>())
      .def_readwrite("point_to_plane", &IcpOptions::point_to_plane)
      .def_readwrite("max_correspondence_mm", &IcpOptions::max_correspondence_mm)
      .def_readwrite("max_iterations", &IcpOptions::max_iterations)
      .def_readwrite("transformation_epsilon", &IcpOptions::transformation_epsilon)
      .def_readwrite("fitness_epsilon", &IcpOptions::fitness_epsilon)
      .def_readwrite("batched_queries", &IcpOptions::batched_queries);
  py::class_<FitTolerance>(m, "FitTolerance", "image data: every plane within p95 <= k_p95 * pixel (at least min_p95_mm) and Dice >= min_dice")
      .def(py::init<>())
      .def_readwrite("k_p95", &FitTolerance::k_p95)
      .def_readwrite("min_p95_mm", &FitTolerance::min_p95_mm)
      .def_readwrite("min_dice", &FitTolerance::min_dice);
  py::class_<Settings>(m, "Settings", "How to register; Settings() is the recommended method (preset 'vvs-full')")
      .def(py::init<>())
      .def_property("method", [](const Settings& s) { return method_name(s.method); },
                    [](Settings& s, const std::string& v) { s.method = to_method(v); })
      .def_readwrite("servo", &Settings::servo)
      .def_readwrite("invariant_tolerance", &Settings::invariant_tolerance)
      .def_readwrite("residual_tolerance", &Settings::residual_tolerance)
      .def_readwrite("detect_symmetry", &Settings::detect_symmetry)
      .def_readwrite("icp", &Settings::icp)
      .def_readwrite("icp_contour_spacing_mm", &Settings::icp_contour_spacing_mm)
      .def_readwrite("icp_target_spacing_mm", &Settings::icp_target_spacing_mm)
      .def_readwrite("fit", &Settings::fit);
  m.def("preset", [](const std::string& name) { return preset(name); }, py::arg("name"),
        "the named method's Settings: vvs-full (= vvs), vvs-paper, vvs-simplified, single, icp, icp-plane");
  m.def("preset_names", &preset_names);

  // ---- the result ----
  py::class_<Result>(m, "Result", "One registration's outcome, for every method")
      .def_property_readonly("method", [](const Result& r) { return method_name(r.method); })
      .def_property_readonly("status", [](const Result& r) { return std::string(to_string(r.status)); })
      .def_property_readonly("converged", &Result::converged)
      .def_property_readonly("preop_T_probe", [](const Result& r) { return from_pose(r.preop_T_probe); },
                             "T_reg: the probe in the preoperative frame, 4x4")
      .def_readonly("iterations", &Result::iterations)
      .def_readonly("restarts", &Result::restarts)
      .def_readonly("feature_error", &Result::feature_error)
      .def_readonly("ms_per_iteration", &Result::ms_per_iteration)
      .def_readonly("fitness_mm2", &Result::fitness_mm2)
      .def_readonly("contour_points", &Result::contour_points)
      .def_readonly("singular_values", &Result::singular_values)
      .def_readonly("condition_number", &Result::condition_number)
      .def_readonly("unobservable", &Result::unobservable)
      .def_readonly("invariants", &Result::invariants)
      .def_property_readonly("axis", [](const Result& r) { return axis_tuple(r.axis); }, "(centre, direction) or None")
      .def_readonly("roll_put_back_deg", &Result::roll_put_back_deg)
      .def_readonly("history", &Result::history, "the iterations (VVS), poses with the roll put back: the last is preop_T_probe")
      .def_property_readonly("error_norms", [](const Result& r) {
        Eigen::VectorXd e(Eigen::Index(r.history.size()));
        for (std::size_t i = 0; i < r.history.size(); ++i) e(Eigen::Index(i)) = r.history[i].error_norm;
        return e;
      })
      .def_property_readonly("start_missed", [](const Result& r) -> std::optional<std::string> {
        if (r.start_missed < 0) return std::nullopt;
        return std::string(features::plane_name(r.start_missed));
      })
      .def_property_readonly("fit", [](const Result& r) { return fit_dict(r.fit); })
      .def_readonly("preop_sections", &Result::preop_sections)
      .def_readonly("start_sections", &Result::start_sections)
      .def_property_readonly("intraop_sections", [](const Result& r) { return r.intraop.sections; })
      .def_property_readonly("timings", [](const Result& r) {
        py::dict d;
        d["prepare_ms"] = r.timings.prepare_ms;
        d["register_ms"] = r.timings.register_ms;
        d["fit_ms"] = r.timings.fit_ms;
        return d;
      })
      .def("__repr__", [](const Result& r) {
        return std::string("Result(method='") + method_name(r.method) + "', status='" + to_string(r.status) +
               "', iterations=" + std::to_string(r.iterations) + ")";
      });

  // ---- the front door ----
  py::class_<Registration>(m, "Registration", "The preoperative side, prepared once (slicer, symmetry axis; ICP target on first use)")
      .def(py::init([](py::object preop) {
             Preop p;
             if (py::isinstance<core::TriMesh>(preop)) p.mesh = preop.cast<core::TriMesh>();
             else if (py::isinstance<Preop>(preop)) p = preop.cast<Preop>();
             else throw core::InputError("Registration needs a usvs.Preop or a usvs.Mesh");
             py::gil_scoped_release release;
             return std::make_unique<Registration>(p);
           }),
           py::arg("preop"))
      .def_property_readonly("mesh", &Registration::mesh, py::return_value_policy::copy)
      .def_property_readonly("symmetry_axis", [](const Registration& r) { return axis_tuple(r.symmetry_axis()); })
      .def_property_readonly("mesh_ms", &Registration::mesh_ms)
      .def_property_readonly("prepare_ms", &Registration::prepare_ms)
      .def("register", [](Registration& r, const Intraop& intraop, py::handle init, py::handle settings) {
        const core::Pose T0 = to_pose(init, "init");
        const Settings s = to_settings(settings);
        py::gil_scoped_release release;
        return r.run(intraop, T0, s);
      }, py::arg("intraop"), py::arg("init"), py::arg("settings") = py::none(),
           "registers from init (preop_T_probe at the start, 4x4) with settings (a Settings or a preset's name; None: Settings())")
      .def("view_at", [](Registration& r, py::handle T, bool interaction) {
        return r.view_at(to_pose(T, "preop_T_probe"), interaction);
      }, py::arg("preop_T_probe"), py::arg("interaction") = false);
  m.def("register", [](Registration& r, const Intraop& intraop, py::handle init, py::handle settings) {
    const core::Pose T0 = to_pose(init, "init");
    const Settings s = to_settings(settings);
    py::gil_scoped_release release;
    return r.run(intraop, T0, s);
  }, py::arg("registration"), py::arg("intraop"), py::arg("init"), py::arg("settings") = py::none(),
        "registration.register(intraop, init, settings)");

  // ---- evaluation ----
  py::class_<Evaluation>(m, "Evaluation", "Against a known truth: initial and final PoseError, and without the roll")
      .def_readonly("initial", &Evaluation::initial)
      .def_readonly("final", &Evaluation::final)
      .def_readonly("final_modulo_roll", &Evaluation::final_modulo_roll)
      .def_readonly("roll_deg", &Evaluation::roll_deg);
  m.def("evaluate", [](const Result& r, py::handle init, py::handle truth) {
    return evaluate(r, to_pose(init, "init"), to_pose(truth, "truth"));
  }, py::arg("result"), py::arg("init"), py::arg("truth"));
  m.def("centroid_check", [](Registration& reg, const Intraop& intraop, py::handle preop_T_probe, double length_mm, double step_mm)
            -> std::optional<py::dict> {
    const auto c = centroid_check(reg, intraop, to_pose(preop_T_probe, "preop_T_probe"), length_mm, step_mm);
    if (!c) return std::nullopt;
    py::dict d;
    d["along_z"] = c->along_z;
    d["max_d_mm"] = c->max_d_mm;
    return d;
  }, py::arg("registration"), py::arg("intraop"), py::arg("preop_T_probe"), py::arg("length_mm") = 20.0, py::arg("step_mm") = 1.0,
        "the paper's check without a truth: {'along_z': [(z_mm, d_mm)], 'max_d_mm'}, or None without an intraoperative volume or mesh");

  // ---- case files ----
  m.def("register_case", [](const std::string& path, const std::string& method) {
    std::string text;
    {
      py::gil_scoped_release release;
      text = register_case_json(path, method);
    }
    return json_loads(text);
  }, py::arg("path"), py::arg("method") = "vvs",
        "the document `usvs register PATH --method METHOD --json` prints, as a dict (docs/cli.md)");
}

}  // namespace usvs::python
