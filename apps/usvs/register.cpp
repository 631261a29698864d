// usvs register CASE.json: registration by multi-plane virtual visual servoing (paper IV), or
// PCL's ICP on the same data (--method icp|icp-plane). The case format is in docs/cli.md.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "common.hpp"
#include "report.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/imaging/probe_images.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/registration/icp.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::app {

namespace fs = std::filesystem;

namespace {
struct RegisterArgs {
  std::string case_file, method = "vvs", matrix = "full", features, out;
  int max_iter = 500;
  RestartArgs restart;
  double gain = 1.0, invariant_tolerance = -1, residual_tolerance = -1;  // < 0: by the kind of intraop data
  bool json = false;
};

// The case file, checked key by key so that every fault names the file and the key.
struct Case {
  std::string path;
  json j;
  [[noreturn]] void fail(const std::string& what) const { throw core::InputError("case '" + path + "': " + what); }
  const json& need(const json& o, const std::string& key, const std::string& where) const {
    if (!o.is_object() || !o.contains(key)) fail("missing key '" + where + key + "'");
    return o.at(key);
  }
  std::string file(const json& o, const std::string& key, const std::string& where) const {
    const json& v = need(o, key, where);
    if (!v.is_string()) fail("'" + where + key + "' must be a file name (string)");
    const fs::path p = fs::path(path).parent_path() / v.get<std::string>();  // relative to the case file
    return p.lexically_normal().string();
  }
  double number(const json& o, const std::string& key, const std::string& where, std::optional<double> fallback = {}) const {
    if (!o.contains(key)) {
      if (fallback) return *fallback;
      fail("missing key '" + where + key + "'");
    }
    const json& v = o.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail("'" + where + key + "' must be a finite number");
    return v.get<double>();
  }
  core::Pose pose(const json& v, const std::string& name) const {
    try {
      if (v.is_string()) return core::parse_pose(v.get<std::string>());
      std::vector<double> x;
      auto take = [&](const json& a) {
        for (const auto& e : a) {
          if (e.is_array()) {
            for (const auto& f : e) {
              if (!f.is_number()) fail("'" + name + "' must hold numbers only");
              x.push_back(f.get<double>());
            }
          } else if (e.is_number()) {
            x.push_back(e.get<double>());
          } else {
            fail("'" + name + "' must hold numbers only");
          }
        }
      };
      if (!v.is_array()) fail("'" + name + "' must be 6 numbers (tx,ty,tz mm, rx,ry,rz deg) or a 4x4 matrix");
      take(v);
      if (x.size() != 6 && x.size() != 16) fail("'" + name + "' must be 6 numbers or 16 (4x4), not " + std::to_string(x.size()));
      for (double d : x)
        if (!std::isfinite(d)) fail("'" + name + "' has a number that is not finite");
      if (x.size() == 6) return core::pose_from_vector(core::Vector6d(x.data()));
      Eigen::Matrix4d M;
      for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = x[i];
      return core::pose_from_matrix(M);
    } catch (const core::InputError& e) {
      const std::string msg = e.what();
      if (msg.rfind("case '", 0) == 0) throw;
      fail("'" + name + "': " + msg);
    }
  }
};

Case read_case(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::InputError("case '" + path + "': cannot open");
  Case c{path, {}};
  try {
    c.j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw core::InputError("case '" + path + "': not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!c.j.is_object()) c.fail("must be a JSON object");
  return c;
}

// The preoperative mesh: a mesh file, or a volume segmented at its iso value (CGAL Mesh_3).
core::TriMesh preop_mesh(const Case& c, json& info) {
  const json& p = c.need(c.j, "preop", "");
  if (p.contains("mesh")) return io::load_mesh(c.file(p, "mesh", "preop."));
  if (!p.contains("volume")) c.fail("'preop' needs 'mesh' or 'volume'");
  const std::string file = c.file(p, "volume", "preop.");
  const double iso = c.number(p, "iso", "preop."), facet_given = c.number(p, "facet_size", "preop.", 0.0);
  if (facet_given < 0) c.fail("'preop.facet_size' must be > 0");
  const bool below = p.value("below", false);
  // One segmentation per volume and settings, however many cases share it (usvs table).
  static std::map<std::string, std::pair<core::TriMesh, double>> cache;
  const std::string key = file + "|" + std::to_string(iso) + "|" + std::to_string(facet_given) + "|" + std::to_string(below);
  if (!cache.count(key)) {
    const core::Volume v = io::load_volume(file);
    const double facet = facet_given > 0 ? facet_given : segmentation::default_facet_size(v);
    const auto t0 = std::chrono::steady_clock::now();
    core::TriMesh m = segmentation::volume_to_mesh(v, iso, below, facet, [](const std::string& s) {
      std::fprintf(stderr, "register: preop %s\n", s.c_str());
    });
    cache[key] = {std::move(m), ms_since(t0)};
  }
  info["preop_mesh_ms"] = cache[key].second;
  info["preop_faces"] = cache[key].first.faces.size();
  return cache[key].first;
}

// What the intraoperative probe sees: sections per plane (plane frames), and the data to
// repeat the view at other poses (for the check along z) when there is some.
struct Intraop {
  std::vector<core::Section> sections;
  std::optional<core::Pose> probe_pose;  // in the intraop frame
  std::optional<slicing::PlaneSlicer> mesh;
  std::optional<core::Volume> volume;
  imaging::SliceGeometry geometry;
  imaging::SegmentOptions segment;
  double background = 0;  // the value beyond the volume: its darkest (or, for --below, brightest)
  std::vector<core::Section> sections_at(const core::Pose& P) {
    std::vector<core::Section> out(3);
    for (int i = 0; i < 3; ++i) {
      const core::Pose O_T_i = P * features::probe_T_plane(i);
      if (mesh) {
        mesh->slice(O_T_i, out[i]);
      } else {
        imaging::SliceGeometry g = geometry;
        g.limit_along_x = i == 1;  // US1's x and US2's y are the probe's elevation z
        if (i == 0) g.elevation_limit_mm = 0;
        out[i] = imaging::segment(imaging::slice_volume(*volume, O_T_i, g, background), segment);
      }
    }
    return out;
  }
};

Intraop intraop_view(const Case& c) {
  const json& q = c.need(c.j, "intraop", "");
  Intraop x;
  auto segment_options = [&](const json& o) {
    imaging::SegmentOptions s;
    if (!o.contains("iso") || (o.at("iso").is_string() && o.at("iso") == "otsu")) s.iso = std::nan("");
    else s.iso = c.number(o, "iso", "intraop.");
    s.below = o.value("below", false);
    s.smoothing_mm = c.number(o, "smoothing_mm", "intraop.", s.smoothing_mm);
    return s;
  };
  if (q.contains("mesh")) {
    x.mesh.emplace(io::load_mesh(c.file(q, "mesh", "intraop.")));
    x.probe_pose = c.pose(c.need(q, "probe_pose", "intraop."), "intraop.probe_pose");
    x.sections = x.sections_at(*x.probe_pose);
  } else if (q.contains("volume")) {
    x.volume = io::load_volume(c.file(q, "volume", "intraop."));
    const auto [lo, hi] = std::minmax_element(x.volume->data.begin(), x.volume->data.end());
    x.probe_pose = c.pose(c.need(q, "probe_pose", "intraop."), "intraop.probe_pose");
    x.segment = segment_options(q);
    x.background = x.segment.below ? *hi : *lo;
    x.geometry.pixel_mm = c.number(q, "pixel_mm", "intraop.", 0.3);
    x.geometry.half_width_mm = c.number(q, "half_width_mm", "intraop.", 35);
    x.geometry.elevation_limit_mm = c.number(q, "sweep_mm", "intraop.", 0.0) / 2;
    if (!(x.geometry.pixel_mm > 0) || !(x.geometry.half_width_mm > x.geometry.pixel_mm)) c.fail("'intraop.pixel_mm' and 'half_width_mm' must be > 0");
    x.sections = x.sections_at(*x.probe_pose);
  } else if (q.contains("images")) {
    const json& imgs = q.at("images");
    if (!imgs.is_array() || imgs.size() != 3) c.fail("'intraop.images' must list three images (US0, US1, US2)");
    x.segment = segment_options(q);
    x.sections.resize(3);
    for (const auto& im : imgs) {
      const std::string plane = c.need(im, "plane", "intraop.images[].").get<std::string>();
      const int i = plane == "US0" ? 0 : plane == "US1" ? 1 : plane == "US2" ? 2 : -1;
      if (i < 0) c.fail("image plane must be US0, US1 or US2, not '" + plane + "'");
      auto pair = [&](const char* key, std::optional<Eigen::Vector2d> fallback) {
        if (!im.contains(key)) {
          if (fallback) return *fallback;
          c.fail(std::string("missing key 'intraop.images[].") + key + "'");
        }
        const json& a = im.at(key);
        if (!a.is_array() || a.size() != 2 || !a[0].is_number() || !a[1].is_number()) c.fail(std::string("'") + key + "' must be two numbers");
        return Eigen::Vector2d(a[0].get<double>(), a[1].get<double>());
      };
      const imaging::PlaneImage img = imaging::load_image(c.file(im, "file", "intraop.images[]."), pair("spacing", {}), pair("origin", {}));
      x.sections[i] = imaging::segment(img, x.segment);
    }
  } else {
    c.fail("'intraop' needs 'mesh', 'volume' or 'images'");
  }
  for (int i = 0; i < 3; ++i)
    if (x.sections[i].empty()) c.fail(std::string("the intraoperative ") + features::plane_name(i) + " image shows no object");
  return x;
}

json register_case(const RegisterArgs& a) {
  if (a.method != "vvs" && a.method != "icp" && a.method != "icp-plane") throw core::InputError("--method must be vvs, icp or icp-plane");
  if (a.matrix != "full" && a.matrix != "simplified") throw core::InputError("--matrix must be full or simplified");
  const std::string feats = a.features.empty() ? (a.matrix == "full" ? "extended" : "paper") : a.features;
  if (feats != "paper" && feats != "extended") throw core::InputError("--features must be paper or extended");
  if (feats == "extended" && a.matrix == "simplified")
    throw core::InputError("--features extended needs --matrix full (the simplified matrix has no rows for the areas)");
  check_restarts(a.restart);
  const Case c = read_case(a.case_file);
  std::optional<core::Pose> truth;
  if (c.j.contains("truth")) truth = c.pose(c.j.at("truth"), "truth");
  // "init_error" E (as Table I gives it) instead of "init": the start with E = init^-1 truth.
  if (!c.j.contains("init") && c.j.contains("init_error") && !truth) c.fail("'init_error' needs 'truth'");
  const core::Pose init = c.j.contains("init") || !c.j.contains("init_error")
                              ? c.pose(c.need(c.j, "init", ""), "init")
                              : core::Pose(*truth * c.pose(c.j.at("init_error"), "init_error").inverse());

  json info = json::object();
  const core::TriMesh mesh = preop_mesh(c, info);
  Intraop intra = intraop_view(c);
  const servo::Desired desired = registration::desired_from_sections(features::ProbeKind::multi, intra.sections);

  json j = {{"case", a.case_file}, {"method", a.method}};
  core::Pose T_reg;
  bool ok = false;
  if (a.method == "vvs") {
    auto t0 = std::chrono::steady_clock::now();
    slicing::PlaneSlicer slicer(mesh);
    j["prepare_ms"] = ms_since(t0);
    features::View v0;
    features::observe(slicer, features::ProbeKind::multi, init, v0, false);
    if (v0.missing >= 0) c.fail(std::string("at the initial pose the virtual probe's ") + features::plane_name(v0.missing) + " misses the preoperative object");
    servo::ServoOptions opt;
    opt.matrix = a.matrix == "full" ? servo::MatrixKind::full : servo::MatrixKind::simplified;
    opt.features = feats == "paper" ? servo::FeatureChoice::paper : servo::FeatureChoice::extended;
    apply_restarts(a.restart, opt);
    opt.gain = a.gain;
    opt.max_iterations = a.max_iter;
    // Features from images never match exactly and two segmentations differ by a few percent;
    // a mesh sliced exactly matches to round-off (float vertex coordinates).
    const bool images = !intra.mesh;
    opt.invariant_tolerance = a.invariant_tolerance >= 0 ? a.invariant_tolerance : images ? 0.1 : 1e-3;
    opt.residual_tolerance = a.residual_tolerance >= 0 ? a.residual_tolerance : images ? 0.05 : 1e-5;
    // A body of revolution cannot show its roll: leave it alone and say so.
    opt.symmetry = registration::revolution_axis(mesh);
    if (opt.symmetry) {
      j["roll_unobservable"] = true;
      std::fprintf(stderr, "register: warning: the preoperative object is a body of revolution (axis %.3f %.3f %.3f): its roll about that axis cannot be registered; see pose_error_modulo_roll\n",
                   opt.symmetry->direction.x(), opt.symmetry->direction.y(), opt.symmetry->direction.z());
    }
    std::fprintf(stderr, "register: %zu preop faces; servoing (%s matrix, %s features)\n", mesh.faces.size(), a.matrix.c_str(), feats.c_str());
    const registration::RegistrationResult r = registration::register_vvs(slicer, desired, init, opt);
    T_reg = r.servo.pose;
    if (opt.symmetry) {
      // The roll is not observable: of the poses that differ from the result by a turn about
      // the axis, report the one nearest the initial pose (the user's roll is kept).
      double roll = 0;
      (void)registration::pose_error_modulo_roll(init, T_reg, *opt.symmetry, &roll);
      core::Pose S = core::Pose::Identity();
      S.linear() = Eigen::AngleAxisd(roll * M_PI / 180, opt.symmetry->direction).toRotationMatrix();
      S.translation() = opt.symmetry->centre - S.linear() * opt.symmetry->centre;
      T_reg = S * T_reg;
    }
    ok = r.servo.success();
    j["status"] = servo::to_string(r.servo.status);
    j["iterations"] = r.servo.iterations;
    j["restarts"] = r.servo.restarts;
    j["feature_error"] = r.servo.feature_error;
    j["ms_per_iteration"] = r.servo.ms_per_iteration;
    j["time_ms"] = r.time_ms;
    j["singular_values_full"] = vec_json(r.servo.singular_values);
    if (!r.servo.unobservable.empty()) {
      j["warning"] = "unobservable motion: " + r.servo.unobservable;
      std::fprintf(stderr, "register: warning: unobservable motion: %s\n", r.servo.unobservable.c_str());
    }
    if (!r.servo.invariants.empty())
      j["worst_invariant"] = {{"name", r.servo.invariants.front().name}, {"value", r.servo.invariants.front().value},
                              {"desired", r.servo.invariants.front().desired}, {"deviation", r.servo.invariants.front().deviation}};
    if (!a.out.empty()) {
      features::View end;
      features::observe(slicer, features::ProbeKind::multi, T_reg, end, false);
      write_servo_report(a.out, r.servo, v0, end, desired.view, truth ? &*truth : nullptr);
    }
  } else {
    registration::IcpOptions o;
    o.point_to_plane = a.method == "icp-plane";
    o.max_iterations = a.max_iter;
    const Eigen::Vector3d ext = mesh.bbox_max() - mesh.bbox_min();
    o.max_correspondence_mm = ext.norm();  // clean data, no outliers: every pair counts (README)
    const registration::IcpTarget target(mesh, 0.5);
    j["prepare_ms"] = target.prepare_ms();
    const auto points = registration::contour_points_in_probe(intra.sections, 0.5);
    std::fprintf(stderr, "register: ICP (%s), %zu contour points against %zu mesh points\n", a.method.c_str(), points.size(), target.size());
    const registration::IcpResult r = target.register_points(points, init, o);
    T_reg = r.T;
    ok = r.converged;
    j["status"] = r.converged ? "converged" : "not_converged";
    j["iterations"] = r.iterations;
    j["fitness_mm2"] = r.fitness;
    j["time_ms"] = r.time_ms;
    j["contour_points"] = points.size();
  }
  j["converged"] = ok;
  j["T_reg"] = pose_json(T_reg);
  j["final_pose"] = pose_json(T_reg);
  for (auto& [k, v] : info.items()) j[k] = v;

  if (truth) {
    j["initial_pose_error"] = pose_error_json(core::pose_error(init, *truth));
    j["pose_error"] = pose_error_json(core::pose_error(T_reg, *truth));
    if (const auto axis = registration::revolution_axis(mesh)) {
      double roll = 0;
      json e = pose_error_json(registration::pose_error_modulo_roll(T_reg, *truth, *axis, &roll));
      e["roll_deg"] = roll;
      e["axis"] = vec_json(axis->direction);
      j["pose_error_modulo_roll"] = e;  // a body of revolution: its roll is not observable
    }
  } else if (intra.probe_pose && (intra.mesh || intra.volume)) {
    // The paper's check without a truth: move both probes along z and compare US0 centroids.
    slicing::PlaneSlicer slicer(mesh);
    json d = json::array();
    double worst = 0;
    for (double z = 0; z <= 20.0 + 1e-9; z += 1.0) {
      const core::Pose dz = core::pose_from_vector((core::Vector6d() << 0, 0, z, 0, 0, 0).finished());
      const auto sec = intra.sections_at(*intra.probe_pose * dz);
      features::View vi, vp;
      features::observe_sections(features::ProbeKind::multi, sec, vi);
      features::observe(slicer, features::ProbeKind::multi, T_reg * dz, vp, false);
      if (vi.missing >= 0 || vp.missing >= 0) break;  // one of them left the object
      const double dist = std::hypot(vi.planes[0].features.xg - vp.planes[0].features.xg, vi.planes[0].features.yg - vp.planes[0].features.yg);
      worst = std::max(worst, dist);
      d.push_back({{"z_mm", z}, {"d_mm", dist}});
    }
    j["centroid_check"] = {{"along_z", d}, {"max_d_mm", worst}};
  }
  return j;
}

void run(const RegisterArgs& a) {
  json j = register_case(a);
  j["peak_rss_mb"] = peak_rss_mb();
  exit_status = j["converged"].get<bool>() ? 0 : 1;
  if (a.json) {
    print_json(j);
    return;
  }
  std::printf("%s: %s after %d iterations, %.2f ms (prepare %.2f ms)\n", j["method"].get<std::string>().c_str(), j["status"].get<std::string>().c_str(),
              j["iterations"].get<int>(), j["time_ms"].get<double>(), j["prepare_ms"].get<double>());
  std::printf("T_reg: %s\n", j["T_reg"].dump().c_str());
  if (j.contains("pose_error")) {
    std::printf("pose error: %.3f mm, %.3f deg (initial %.3f mm, %.3f deg)\n", j["pose_error"]["t_mm"].get<double>(),
                j["pose_error"]["r_deg"].get<double>(), j["initial_pose_error"]["t_mm"].get<double>(),
                j["initial_pose_error"]["r_deg"].get<double>());
    if (j.contains("pose_error_modulo_roll"))
      std::printf("pose error without the roll about the object's axis (unobservable): %.3f mm, %.3f deg\n",
                  j["pose_error_modulo_roll"]["t_mm"].get<double>(), j["pose_error_modulo_roll"]["r_deg"].get<double>());
  }
  if (j.contains("centroid_check")) std::printf("centroid distance along a 20 mm move in z: at most %.3f mm\n", j["centroid_check"]["max_d_mm"].get<double>());
}
}  // namespace

namespace {
struct TableArgs {
  std::vector<std::string> cases;
  std::string methods = "vvs-full,vvs-simplified,icp,icp-plane", title;
  bool json = false, markdown = false;
};

void run_table(const TableArgs& t) {
  const std::vector<std::string> methods = split_list(t.methods, {"vvs-full", "vvs-simplified", "icp", "icp-plane"}, "--methods");
  json all = json::object();
  for (const auto& m : methods) {
    RegisterArgs a;
    a.method = m.rfind("vvs", 0) == 0 ? "vvs" : m;
    a.matrix = m == "vvs-simplified" ? "simplified" : "full";
    for (std::size_t i = 0; i < t.cases.size(); ++i) {
      a.case_file = t.cases[i];
      std::fprintf(stderr, "table: %s, case %zu/%zu (%s)\n", m.c_str(), i + 1, t.cases.size(), a.case_file.c_str());
      json r = register_case(a);
      if (!r.contains("pose_error")) throw core::InputError("case '" + a.case_file + "' has no 'truth': a table needs it");
      all[m].push_back(r);
    }
  }
  if (t.json) {
    print_json(all);
    return;
  }
  // The paper's form: initial and final error components per pose, then mean and sd.
  const char* rows[6] = {"tx (mm)", "ty (mm)", "tz (mm)", "Rx (deg)", "Ry (deg)", "Rz (deg)"};
  const bool md = t.markdown;
  const std::string sep = md ? " | " : "  ";
  if (!t.title.empty()) std::printf(md ? "### %s\n\n" : "%s\n", t.title.c_str());
  for (const auto& m : methods) {
    const json& rs = all[m];
    std::printf(md ? "\n**%s**\n\n| error" : "\n%s\n%-9s", m.c_str(), md ? "" : "");
    for (std::size_t i = 0; i < rs.size(); ++i) std::printf("%s%s%zu init%sfinal", sep.c_str(), md ? "pose " : "p", i + 1, sep.c_str());
    std::printf(md ? " |\n|---" : "\n");
    if (md) {
      for (std::size_t i = 0; i < 2 * rs.size(); ++i) std::printf("|---:");
      std::printf("|\n");
    }
    for (int r = 0; r < 6; ++r) {
      std::printf(md ? "| %s" : "%-9s", rows[r]);
      for (const auto& x : rs)
        std::printf("%s%.2f%s%.2f", sep.c_str(), x["initial_pose_error"]["components"][r].get<double>(), sep.c_str(),
                    x["pose_error"]["components"][r].get<double>());
      std::printf(md ? " |\n" : "\n");
    }
    if (rs[0].contains("pose_error_modulo_roll"))  // a body of revolution: what can be registered
      for (const char* f : {"t_mm", "r_deg"}) {
        std::printf(md ? "| %s" : "%-9s", std::string(f) == "t_mm" ? "|t| w/o roll" : "angle w/o roll");
        for (const auto& x : rs) std::printf("%s%s%.2f", sep.c_str(), sep.c_str(), x["pose_error_modulo_roll"][f].get<double>());
        std::printf(md ? " |\n" : "\n");
      }
    auto stats = [&](const char* key, const char* field) {
      double s = 0, s2 = 0;
      for (const auto& x : rs) {
        const double v = x[key][field].get<double>();
        s += v;
        s2 += v * v;
      }
      const double n = double(rs.size()), mean = s / n;
      return std::pair{mean, std::sqrt(std::max(0.0, s2 / n - mean * mean))};
    };
    const auto [mt, st] = stats("pose_error", "t_mm");
    const auto [mr, sr] = stats("pose_error", "r_deg");
    int ok = 0;
    double ms = 0;
    for (const auto& x : rs) {
      ok += x["converged"].get<bool>();
      ms += x["time_ms"].get<double>() / double(rs.size());
    }
    std::printf(md ? "\n" : "");
    std::printf("%s: final error %.3f mm (sd %.3f), %.3f deg (sd %.3f); %d/%zu converged; mean time %.1f ms\n", m.c_str(), mt, st,
                mr, sr, ok, rs.size(), ms);
    if (rs[0].contains("pose_error_modulo_roll")) {
      const auto [mt2, st2] = stats("pose_error_modulo_roll", "t_mm");
      const auto [mr2, sr2] = stats("pose_error_modulo_roll", "r_deg");
      std::printf(md ? "\n" : "");
      std::printf("%s, with the unobservable roll about the object's axis factored out: %.3f mm (sd %.3f), %.3f deg (sd %.3f)\n",
                  m.c_str(), mt2, st2, mr2, sr2);
    }
  }
}
}  // namespace

void add_table(CLI::App& app) {
  auto t = std::make_shared<TableArgs>();
  CLI::App* sub = app.add_subcommand("table", "Run registration cases with several methods and print the paper's Table I");
  sub->add_option("cases", t->cases, "case files with a truth")->required();
  sub->add_option("--methods", t->methods, "comma-separated: vvs-full, vvs-simplified, icp, icp-plane")->capture_default_str();
  sub->add_option("--title", t->title, "a title line");
  sub->add_flag("--markdown", t->markdown, "print Markdown tables");
  sub->add_flag("--json", t->json, "print every result as JSON");
  sub->callback([t] { run_table(*t); });
}

void add_register(CLI::App& app) {
  auto a = std::make_shared<RegisterArgs>();
  CLI::App* sub = app.add_subcommand("register", "Register intraoperative images to preoperative data (case file, docs/cli.md)");
  sub->add_option("case", a->case_file, "case file (JSON)")->required();
  sub->add_option("--method", a->method, "vvs (multi-plane virtual visual servoing), icp or icp-plane (PCL)")->capture_default_str();
  sub->add_option("--matrix", a->matrix, "full or simplified (vvs)")->capture_default_str();
  sub->add_option("--features", a->features, "extended (default with --matrix full) or paper (vvs; see usvs servo --help)");
  add_restart_options(sub, a->restart);
  sub->add_option("--gain", a->gain, "lambda of eq. 1 (vvs)")->capture_default_str();
  sub->add_option("--max-iter", a->max_iter, "iteration limit")->capture_default_str();
  sub->add_option("--invariant-tolerance", a->invariant_tolerance,
                  "largest deviation of the unused invariants accepted at a feature match (default 0.1 for images, 1e-3 "
                  "for an intraoperative mesh)");
  sub->add_option("--residual-tolerance", a->residual_tolerance,
                  "|s - s*| accepted as a match once it stops decreasing (default 0.05 for images, 1e-5 for a mesh)");
  sub->add_option("--out", a->out, "folder for iterations.csv, plane pictures and convergence.png (vvs)");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
