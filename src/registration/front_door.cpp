// The registration front door (registration.hpp): presets, the intraoperative acquisition,
// Registration::run for every method with one status policy, and the evaluation.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "usvs/core/errors.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::registration {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

core::Pose turn_about(const Axis& axis, double theta_deg) {
  core::Pose S = core::Pose::Identity();
  S.linear() = Eigen::AngleAxisd(theta_deg * M_PI / 180, axis.direction.normalized()).toRotationMatrix();
  S.translation() = axis.centre - S.linear() * axis.centre;
  return S;
}

// ---------------------------------------------------------------------------------------------
// Settings and presets.

servo::ServoOptions Settings::recommended_servo() {
  servo::ServoOptions o;
  o.features = servo::FeatureChoice::extended;
  o.matrix = servo::MatrixKind::full;
  o.restarts = 64;
  o.search_samples = 1000;
  o.search_mm = 25;
  o.search_deg = 90;
  return o;
}

IcpOptions Settings::recommended_icp() {
  IcpOptions o;
  o.max_iterations = 500;
  o.max_correspondence_mm = 0;  // the mesh's diagonal
  return o;
}

std::vector<std::string> preset_names() { return {"vvs-full", "vvs-paper", "vvs-simplified", "single", "icp", "icp-plane"}; }

Settings preset(std::string_view name) {
  Settings s;
  if (name == "vvs-full" || name == "vvs") return s;
  if (name == "vvs-paper") {
    s.servo.features = servo::FeatureChoice::paper;
    s.servo.restarts = 0;
    return s;
  }
  if (name == "vvs-simplified") {
    s.servo.features = servo::FeatureChoice::paper;
    s.servo.matrix = servo::MatrixKind::simplified;
    return s;
  }
  if (name == "single") {
    s.servo.probe = features::ProbeKind::single;
    s.servo.features = servo::FeatureChoice::paper;
    s.servo.restarts = 0;
    return s;
  }
  if (name == "icp" || name == "icp-plane") {
    s.method = name == "icp" ? Method::icp : Method::icp_plane;
    s.icp.point_to_plane = name == "icp-plane";
    return s;
  }
  std::string names;
  for (const auto& n : preset_names()) names += (names.empty() ? "" : ", ") + n;
  throw core::InputError("unknown method '" + std::string(name) + "' (vvs, " + names + ")");
}

Settings settings_for(std::string_view method, const SettingsChanges& c) {
  Settings s = preset(method);
  bool negative = c.restarts.value_or(0) < 0 || c.search_samples.value_or(0) < 0;
  for (const std::optional<double>& x : {c.search_mm, c.search_deg, c.restart_mm, c.restart_deg}) negative = negative || (x && !(*x >= 0));
  if (negative) throw core::InputError("--restarts, --search, --search-mm, --search-deg, --restart-mm and --restart-deg must be >= 0");
  if (s.method != Method::vvs) {
    if (c.max_iterations) s.icp.max_iterations = *c.max_iterations;
    if (s.icp.max_iterations < 1) throw core::InputError("--max-iter must be >= 1 for ICP");
    return s;
  }
  servo::ServoOptions& o = s.servo;
  if (c.matrix) {
    if (*c.matrix != "full" && *c.matrix != "simplified") throw core::InputError("--matrix must be full or simplified");
    o.matrix = *c.matrix == "full" ? servo::MatrixKind::full : servo::MatrixKind::simplified;
    if (!c.features) o.features = *c.matrix == "full" ? servo::FeatureChoice::extended : servo::FeatureChoice::paper;
  }
  if (c.features) {
    if (*c.features != "paper" && *c.features != "extended") throw core::InputError("--features must be paper or extended");
    o.features = *c.features == "paper" ? servo::FeatureChoice::paper : servo::FeatureChoice::extended;
  }
  if (o.features == servo::FeatureChoice::extended && o.matrix == servo::MatrixKind::simplified)
    throw core::InputError("--features extended needs --matrix full (the simplified matrix has no rows for the areas)");
  if (c.restarts) o.restarts = *c.restarts;
  if (c.search_samples) o.search_samples = *c.search_samples;
  if (c.search_mm) o.search_mm = *c.search_mm;
  if (c.search_deg) o.search_deg = *c.search_deg;
  if (c.restart_mm) o.restart_mm = *c.restart_mm;
  if (c.restart_deg) o.restart_deg = *c.restart_deg;
  if (c.gain) o.gain = *c.gain;
  if (c.max_iterations) o.max_iterations = *c.max_iterations;
  if (!(o.gain > 0) || o.max_iterations < 0) throw core::InputError("--gain must be > 0 and --max-iter >= 0");
  s.invariant_tolerance = c.invariant_tolerance;
  s.residual_tolerance = c.residual_tolerance;
  return s;
}

const char* to_string(Status s) {
  switch (s) {
    case Status::converged: return "converged";
    case Status::unobservable: return "unobservable";
    case Status::poor_fit: return "poor_fit";
    case Status::feature_alias: return "feature_alias";
    case Status::max_iterations: return "max_iterations";
    case Status::stagnated: return "stagnated";
    case Status::lost_section: return "lost_section";
    case Status::singular_matrix: return "singular_matrix";
    case Status::not_converged: return "not_converged";
  }
  return "?";
}

Tolerances default_tolerances(bool exact_data, bool body_of_revolution) {
  // Exact sections match to round-off, but the invariants of a faceted body of revolution
  // change a little as it turns (README, statuses). Two segmentations of images differ by a
  // few percent in area and never match exactly.
  if (exact_data) return {body_of_revolution ? 1e-4 : 1e-6, 1e-5};
  return {0.1, 0.05};
}

// ---------------------------------------------------------------------------------------------
// The intraoperative side.

namespace {
// The sections of the intraoperative data at a probe pose (volume or mesh).
// The value beyond the intraoperative volume: as given, or its darkest (brightest for below).
double background_of(const Intraop& q) {
  if (!q.volume || !std::isnan(q.background) || q.volume->data.empty()) return q.background;
  const auto [lo, hi] = std::minmax_element(q.volume->data.begin(), q.volume->data.end());
  return q.segment.below ? *hi : *lo;
}

// The image seen through a field of view: every pixel outside W takes the value at W's point
// nearest in the fan's polar coordinates (clamped coordinates for a rectangle), a continuous
// extension, so that the segmented object crosses the border instead of closing along it; the
// clipping then cuts it exactly at the border, which is not an object edge (docs/field-of-view.md).
imaging::PlaneImage inside_fov(const imaging::PlaneImage& img, const features::FieldOfView& w) {
  if (w.none()) return img;
  imaging::PlaneImage out = img;
  auto sample = [&](const Eigen::Vector2d& x) {  // bilinear at plane coordinates x
    const double u = std::clamp(x.x() / img.spacing.x() + img.origin.x(), 0.0, double(img.width - 1));
    const double v = std::clamp(x.y() / img.spacing.y() + img.origin.y(), 0.0, double(img.height - 1));
    const int u0 = std::min(int(u), img.width - 2 < 0 ? 0 : img.width - 2), v0 = std::min(int(v), img.height - 2 < 0 ? 0 : img.height - 2);
    const int u1 = std::min(u0 + 1, img.width - 1), v1 = std::min(v0 + 1, img.height - 1);
    const double fu = u - u0, fv = v - v0;
    return (1 - fu) * (1 - fv) * img.at(u0, v0) + fu * (1 - fv) * img.at(u1, v0) + (1 - fu) * fv * img.at(u0, v1) + fu * fv * img.at(u1, v1);
  };
  for (int v = 0; v < img.height; ++v)
    for (int u = 0; u < img.width; ++u) {
      const Eigen::Vector2d x(img.spacing.x() * (u - img.origin.x()), img.spacing.y() * (v - img.origin.y()));
      if (w.contains(x)) continue;
      Eigen::Vector2d n;
      if (w.shape == features::FieldOfView::Shape::rect) {
        n = Eigen::Vector2d(std::clamp(x.x(), w.xmin, w.xmax), std::clamp(x.y(), w.ymin, w.ymax));
      } else {
        const Eigen::Vector2d a(w.apex_x, w.apex_y), q = x - a;
        const double th = std::clamp(std::atan2(q.x(), q.y()), -w.half_angle, w.half_angle);
        const double r = std::clamp(q.norm(), w.r_min, w.r_max);
        n = a + r * Eigen::Vector2d(std::sin(th), std::cos(th));
      }
      out.pixels[std::size_t(v) * img.width + u] = float(sample(n));
    }
  return out;
}

std::vector<core::Section> sections_at(const Intraop& q, const core::Pose& P, slicing::PlaneSlicer* mesh, double background,
                                       std::array<imaging::Dropped, 3>* dropped) {
  std::vector<core::Section> out(3);
  for (int i = 0; i < 3; ++i) {
    const core::Pose O_T_i = P * features::probe_T_plane(i);
    if (mesh) {
      mesh->slice(O_T_i, out[i]);
    } else {
      imaging::SliceGeometry g = q.geometry;
      g.limit_along_x = i == 1;  // US1's x and US2's y are the probe's elevation z
      if (i == 0) g.elevation_limit_mm = 0;
      const features::FieldOfView& w = q.fov[i];
      if (!w.none()) {  // the image covers the field of view
        double h = 0;
        for (const auto& piece : features::border_of(w))
          for (int k = 0; k <= 16; ++k) h = std::max(h, piece.at(k / 16.0).cwiseAbs().maxCoeff());
        g.half_width_mm = std::max(g.half_width_mm, h + 2 * g.pixel_mm);
      }
      out[i] = imaging::segment(inside_fov(imaging::slice_volume(*q.volume, O_T_i, g, background), w), q.segment, nullptr,
                                dropped ? &(*dropped)[i] : nullptr);
    }
  }
  return out;
}
}  // namespace

Acquired acquire(const Intraop& q) {
  const auto t0 = std::chrono::steady_clock::now();
  Acquired a;
  if (!q.sections.empty()) {
    if (q.sections.size() != 3 && q.sections.size() != 1) throw core::InputError("intraop: give 3 sections (US0, US1, US2) or 1 (US0)");
    a.sections = q.sections;
    a.exact = std::all_of(a.sections.begin(), a.sections.end(), [](const auto& s) { return s.has_normals(); });
  } else if (!q.images.empty()) {
    if (q.images.size() != 3) throw core::InputError("intraop: give three images (US0, US1, US2)");
    for (int i = 0; i < 3; ++i) {
      a.sections.push_back(imaging::segment(inside_fov(q.images[i], q.fov[i]), q.segment, nullptr, &a.dropped[i]));
      a.pixel_mm = std::max(a.pixel_mm, q.images[i].spacing.maxCoeff());
    }
  } else if (q.volume) {
    if (!q.intraop_T_probe) throw core::InputError("intraop: a volume needs the probe pose (intraop_T_probe)");
    a.sections = sections_at(q, *q.intraop_T_probe, nullptr, background_of(q), &a.dropped);
    a.pixel_mm = q.geometry.pixel_mm;
  } else if (q.mesh) {
    if (!q.intraop_T_probe) throw core::InputError("intraop: a mesh needs the probe pose (intraop_T_probe)");
    slicing::PlaneSlicer s(*q.mesh);
    a.sections = sections_at(q, *q.intraop_T_probe, &s, 0, nullptr);
    a.exact = true;
  } else {
    throw core::InputError("intraop: give sections, images, a volume or a mesh");
  }
  a.fov = q.fov;
  for (std::size_t i = 0; i < a.sections.size(); ++i)
    if (a.sections[i].empty() || (!a.fov[i].none() && !(features::moments_of(features::clip(a.sections[i], a.fov[i])).area() > 0)))
      throw core::InputError(std::string("the intraoperative ") + features::plane_name(int(i)) + " image shows no object");
  a.ms = ms_since(t0);
  return a;
}

// ---------------------------------------------------------------------------------------------
// Registration.

struct Registration::Impl {
  std::shared_ptr<const core::TriMesh> mesh;
  slicing::PlaneSlicer slicer;
  std::optional<Axis> axis;
  double mesh_ms = 0, prepare_ms = 0;
  std::unique_ptr<IcpTarget> icp;
  double icp_spacing = 0;
  segmentation::PiecesReport pieces;
  Impl(std::shared_ptr<const core::TriMesh> m, slicing::PlaneSlicer s, double mesh_ms_, double prepare_ms_)
      : mesh(std::move(m)), slicer(std::move(s)), axis(revolution_axis(*mesh)), mesh_ms(mesh_ms_), prepare_ms(prepare_ms_) {}
  Impl(const Impl& o)
      : mesh(o.mesh), slicer(o.slicer), axis(o.axis), mesh_ms(o.mesh_ms), prepare_ms(o.prepare_ms), pieces(o.pieces) {}
};

namespace {
std::shared_ptr<const core::TriMesh> preop_mesh(const Preop& p, const Progress& progress, double& ms,
                                                segmentation::PiecesReport& pieces) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!p.volume) return std::make_shared<const core::TriMesh>(p.mesh);
  const PreopVolume& v = *p.volume;
  segmentation::MeshOptions o;
  if (v.label) o.label = v.label;
  else o.iso = v.iso;
  o.below = v.below;
  o.facet_size_mm = v.facet_size_mm > 0 ? v.facet_size_mm : segmentation::default_facet_size(v.volume);
  auto m = std::make_shared<const core::TriMesh>(
      segmentation::keep_pieces(segmentation::volume_to_mesh(v.volume, o, progress), v.pieces, &pieces));
  if (progress && pieces.dropped > 0) {
    char line[160];
    std::snprintf(line, sizeof line, "preop: %zu pieces, kept %zu (%s), dropped %zu: %.1f mm3 of %.1f", pieces.pieces, pieces.kept,
                  v.pieces.to_string().c_str(), pieces.dropped, pieces.dropped_mm3, pieces.kept_mm3 + pieces.dropped_mm3);
    progress(line);
  }
  ms = ms_since(t0);
  return m;
}
}  // namespace

Registration::Registration(const Preop& preop, const Progress& progress) {
  double ms = 0;
  segmentation::PiecesReport pieces;
  auto m = preop_mesh(preop, progress, ms, pieces);
  const auto t0 = std::chrono::steady_clock::now();
  slicing::PlaneSlicer slicer(*m);
  const double prepare = ms_since(t0);
  impl_ = std::make_unique<Impl>(std::move(m), std::move(slicer), ms, prepare);
  impl_->pieces = std::move(pieces);
}
Registration::Registration(const Registration& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
Registration::Registration(Registration&&) noexcept = default;
Registration::~Registration() = default;

const core::TriMesh& Registration::mesh() const { return *impl_->mesh; }
const std::optional<Axis>& Registration::symmetry_axis() const { return impl_->axis; }
double Registration::mesh_ms() const { return impl_->mesh_ms; }
double Registration::prepare_ms() const { return impl_->prepare_ms; }
const segmentation::PiecesReport& Registration::preop_pieces() const { return impl_->pieces; }
slicing::PlaneSlicer& Registration::slicer() { return impl_->slicer; }

features::View Registration::view_at(const core::Pose& P, bool interaction) {
  features::View v;
  features::observe(impl_->slicer, features::ProbeKind::multi, P, v, interaction);
  return v;
}

Result Registration::run(const Intraop& intraop, const core::Pose& init, const Settings& settings) {
  return run(acquire(intraop), init, settings);
}

namespace {
Status from_servo(servo::Status s) {
  switch (s) {
    case servo::Status::converged: return Status::converged;
    case servo::Status::feature_alias: return Status::feature_alias;
    case servo::Status::unobservable: return Status::unobservable;
    case servo::Status::max_iterations: return Status::max_iterations;
    case servo::Status::stagnated: return Status::stagnated;
    case servo::Status::lost_section: return Status::lost_section;
    case servo::Status::singular_matrix: return Status::singular_matrix;
  }
  return Status::max_iterations;
}
}  // namespace

Result Registration::run(const Acquired& intraop, const core::Pose& init, const Settings& settings) {
  Impl& d = *impl_;
  Result r;
  r.method = settings.method;
  r.intraop = intraop;
  const features::ProbeKind probe = settings.method == Method::vvs ? settings.servo.probe : features::ProbeKind::multi;
  const int planes = features::num_planes(probe);
  if (int(intraop.sections.size()) < planes) throw core::InputError("intraop: fewer sections than the probe has planes");
  std::vector<core::Section> seen(intraop.sections.begin(), intraop.sections.begin() + planes);
  {
    features::View v0;
    features::observe(d.slicer, probe, init, v0, false, intraop.fov);
    r.start_missed = v0.missing;
    for (auto& p : v0.planes) r.start_sections.push_back(std::move(p.section));
  }
  if (settings.method == Method::vvs) {
    servo::ServoOptions opt = settings.servo;
    opt.fov = intraop.fov;  // the virtual probe sees through the same field of view
    if (settings.detect_symmetry) opt.symmetry = d.axis;
    const Tolerances tol = default_tolerances(intraop.exact, opt.symmetry.has_value());
    opt.invariant_tolerance = settings.invariant_tolerance.value_or(tol.invariant);
    opt.residual_tolerance = settings.residual_tolerance.value_or(tol.residual);
    const servo::Desired desired = desired_from_sections(probe, seen, intraop.fov);
    const auto t0 = std::chrono::steady_clock::now();
    servo::ServoResult s = servo::servo(d.slicer, init, desired, opt);
    r.timings.register_ms = ms_since(t0);
    r.timings.prepare_ms = d.prepare_ms;
    r.status = from_servo(s.status);
    r.iterations = s.iterations;
    r.restarts = s.restarts;
    r.feature_error = s.feature_error;
    r.ms_per_iteration = s.ms_per_iteration;
    r.singular_values = s.singular_values;
    r.condition_number = s.condition_number;
    r.unobservable = s.unobservable;
    r.invariants = std::move(s.invariants);
    r.preop_T_probe = s.pose;
    r.history = std::move(s.history);
    if (opt.symmetry) {
      // The roll is not observable: of the poses that differ from the result by a turn about
      // the axis, report the one nearest the initial pose (the user's roll is kept), and turn
      // the whole run by the same amount, so that every output shows the same poses.
      r.axis = opt.symmetry;
      (void)pose_error_modulo_roll(init, r.preop_T_probe, *r.axis, &r.roll_put_back_deg);
      const core::Pose S = turn_about(*r.axis, r.roll_put_back_deg);
      r.preop_T_probe = S * r.preop_T_probe;
      for (auto& it : r.history) it.pose = S * it.pose;
    }
  } else {
    const double spacing = settings.icp_target_spacing_mm;
    if (!d.icp || d.icp_spacing != spacing) {
      d.icp = std::make_unique<IcpTarget>(*d.mesh, spacing);
      d.icp_spacing = spacing;
    }
    IcpOptions o = settings.icp;
    o.point_to_plane = settings.method == Method::icp_plane;
    if (!(o.max_correspondence_mm > 0)) o.max_correspondence_mm = (d.mesh->bbox_max() - d.mesh->bbox_min()).norm();
    // Only the object's edges inside the field of view, never the image border.
    features::View vi;
    features::observe_sections(probe, seen, vi, intraop.fov);
    const auto points = features::edge_points_in_probe(vi, settings.icp_contour_spacing_mm);
    const IcpResult ir = d.icp->register_points(points, init, o);
    r.timings.prepare_ms = d.icp->prepare_ms();
    r.timings.register_ms = ir.time_ms;
    r.status = ir.converged ? Status::converged : Status::not_converged;
    r.iterations = ir.iterations;
    r.fitness_mm2 = ir.fitness;
    r.contour_points = points.size();
    r.preop_T_probe = ir.T;
    if (settings.detect_symmetry && d.axis) {
      // The same data as VVS sees, the same ambiguity: contour points of a body of
      // revolution do not fix its roll.
      r.axis = d.axis;
      r.unobservable = "rotation about the object's axis of revolution";
      if (r.status == Status::converged) r.status = Status::unobservable;
    }
  }
  // The fit: the virtual probe's sections at T_reg against the intraoperative ones.
  const auto t1 = std::chrono::steady_clock::now();
  r.preop_sections.resize(planes);
  for (int i = 0; i < planes; ++i) d.slicer.slice(r.preop_T_probe * features::probe_T_plane(i), r.preop_sections[i]);
  {
    // With a field of view both sides are compared inside it only.
    std::vector<core::Section> a = seen, b = r.preop_sections;
    for (int i = 0; i < planes; ++i)
      if (!intraop.fov[i].none()) {
        a[i] = features::region_loops(features::clip(a[i], intraop.fov[i]));
        b[i] = features::region_loops(features::clip(b[i], intraop.fov[i]));
      }
    r.fit = fit_sections(a, b, intraop.exact ? 0.0 : intraop.pixel_mm, settings.fit);
  }
  if (r.fit.gated && !intraop.exact && r.status != Status::not_converged) {
    // What the data can tell: the pose change that contour errors of the measured size allow,
    // through the features the match ended on (servo::final_features; the paper's for ICP).
    features::View at;
    features::observe_sections(probe, r.preop_sections, at, intraop.fov);
    std::array<double, 3> sigma{};
    for (int i = 0; i < planes; ++i) sigma[std::size_t(i)] = std::isfinite(r.fit.planes[std::size_t(i)].mean_mm) ? r.fit.planes[std::size_t(i)].mean_mm : 0;
    if (at.missing < 0) {
      servo::ServoOptions used = settings.servo;
      used.fov = intraop.fov;
      const PoseUncertainty u =
          pose_uncertainty(at, r.preop_T_probe, seen, sigma,
                           settings.method == Method::vvs ? servo::final_features(used) : features::paper_features(probe), intraop.fov, r.axis);
      r.fit.uncertainty_mm = u.t_mm, r.fit.uncertainty_deg = u.r_deg;
      r.fit.within = r.fit.within && u.t_mm <= r.fit.max_uncertainty_mm && u.r_deg <= r.fit.max_uncertainty_deg;
    }
  }
  r.timings.fit_ms = ms_since(t1);
  if ((r.status == Status::converged || r.status == Status::unobservable) && !r.fit.within) r.status = Status::poor_fit;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Evaluation.

Evaluation evaluate(const Result& r, const core::Pose& init, const core::Pose& truth) {
  Evaluation e;
  e.initial = core::pose_error(init, truth);
  e.final = core::pose_error(r.preop_T_probe, truth);
  if (r.axis) e.final_modulo_roll = pose_error_modulo_roll(r.preop_T_probe, truth, *r.axis, &e.roll_deg);
  return e;
}

std::optional<CentroidCheck> centroid_check(Registration& preop, const Intraop& q, const core::Pose& T_reg, double length_mm,
                                            double step_mm) {
  if (!q.intraop_T_probe || !(q.mesh || q.volume) || !q.sections.empty() || !q.images.empty()) return std::nullopt;
  std::optional<slicing::PlaneSlicer> mesh;
  if (!q.volume) mesh.emplace(*q.mesh);
  const double background = background_of(q);
  CentroidCheck c;
  for (double z = 0; z <= length_mm + 1e-9; z += step_mm) {
    const core::Pose dz = core::pose_from_vector((core::Vector6d() << 0, 0, z, 0, 0, 0).finished());
    features::View vi, vp;
    features::observe_sections(features::ProbeKind::multi, sections_at(q, *q.intraop_T_probe * dz, mesh ? &*mesh : nullptr, background, nullptr), vi);
    features::observe(preop.slicer(), features::ProbeKind::multi, T_reg * dz, vp, false);
    if (vi.missing >= 0 || vp.missing >= 0) break;  // one of them left the object
    const double dist = std::hypot(vi.planes[0].features.xg - vp.planes[0].features.xg, vi.planes[0].features.yg - vp.planes[0].features.yg);
    c.max_d_mm = std::max(c.max_d_mm, dist);
    c.along_z.emplace_back(z, dist);
  }
  return c;
}

}  // namespace usvs::registration
