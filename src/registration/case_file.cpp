// Case files (docs/cli.md, "A case file"): JSON in, plain descriptions out; and the document
// `usvs register CASE --json` prints. nlohmann-json stays in this unit.
#include "usvs/registration/case_file.hpp"

#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>

#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"

namespace usvs::registration {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
// The case file, checked key by key so that every fault names the file and the key.
struct Reader {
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
  bool flag(const json& o, const std::string& key, const std::string& where) const {
    if (!o.contains(key)) return false;
    if (!o.at(key).is_boolean()) fail("'" + where + key + "' must be true or false");
    return o.at(key).get<bool>();
  }
  core::Pose pose(const json& v, const std::string& name) const {
    try {
      if (v.is_string()) {
        // A pose in text, or the name of a text file holding one (relative to the case file).
        const std::string text = v.get<std::string>();
        const fs::path p = fs::path(path).parent_path() / text;
        std::error_code ec;
        if (!text.empty() && fs::exists(p, ec)) {
          if (!fs::is_regular_file(p, ec)) fail("'" + name + "' names '" + p.string() + "', which is not a regular file");
          if (fs::file_size(p, ec) > 4096) fail("'" + name + "' names '" + p.string() + "', too large for a pose (over 4 kB)");
          return core::parse_pose(p.string());
        }
        return core::parse_pose(text);
      }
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
      for (double d : x) {
        if (!std::isfinite(d)) fail("'" + name + "' has a number that is not finite");
        // As core::parse_pose: translations and angles beyond 1e6 (mm, degrees) are not poses.
        if (std::abs(d) > 1e6) fail("'" + name + "' has a number out of range (|x| > 1e6)");
      }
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
  // "pieces": "all", "largest" or a fraction of the largest piece in [0, 1].
  double pieces(const json& o, const std::string& where, double fallback) const {
    if (!o.contains("pieces")) return fallback;
    const json& v = o.at("pieces");
    if (v.is_string() && v == "all") return 0;
    if (v.is_string() && v == "largest") return 1;
    if (v.is_number() && v.get<double>() >= 0 && v.get<double>() <= 1) return v.get<double>();
    fail("'" + where + "pieces' must be \"all\", \"largest\" or a fraction of the largest piece in [0, 1]");
  }

  imaging::SegmentOptions segment_options(const json& o) const {
    imaging::SegmentOptions s;
    if (!o.contains("iso") || (o.at("iso").is_string() && o.at("iso") == "otsu")) s.iso = std::nan("");
    else s.iso = number(o, "iso", "intraop.");
    s.below = flag(o, "below", "intraop.");
    s.smoothing_mm = number(o, "smoothing_mm", "intraop.", s.smoothing_mm);
    if (!(s.smoothing_mm >= 0) || s.smoothing_mm > 100) fail("'intraop.smoothing_mm' must be in [0, 100]");
    s.min_area_fraction = pieces(o, "intraop.", s.min_area_fraction);
    return s;
  }

  void preop(Case& c) const {
    const json& p = need(j, "preop", "");
    if (p.contains("mesh")) {
      const std::string f = file(p, "mesh", "preop.");
      c.preop.mesh = io::load_mesh(f);
      c.preop_key = "mesh|" + f;
      return;
    }
    if (!p.contains("volume")) fail("'preop' needs 'mesh' or 'volume'");
    const std::string f = file(p, "volume", "preop.");
    PreopVolume v;
    if (p.contains("label") == p.contains("iso")) fail("'preop' needs 'iso' or 'label' (one of them) with 'volume'");
    if (p.contains("label")) v.label = number(p, "label", "preop.");
    else v.iso = number(p, "iso", "preop.");
    v.facet_size_mm = number(p, "facet_size", "preop.", 0.0);
    if (v.facet_size_mm < 0) fail("'preop.facet_size' must be > 0");
    v.below = flag(p, "below", "preop.");
    if (v.below && v.label) fail("'preop.below' goes with 'iso', not 'label'");
    if (p.contains("pieces")) {
      const json& k = p.at("pieces");
      if (k.is_string()) {
        try {
          v.pieces = segmentation::parse_keep_pieces(k.get<std::string>());
        } catch (const core::InputError&) {
          fail("'preop.pieces' must be \"all\", \"largest\" or a fraction of the largest piece in (0, 1]");
        }
      } else {
        const double x = pieces(p, "preop.", 0);
        v.pieces = x == 0 ? segmentation::KeepPieces::all() : segmentation::KeepPieces::above(x);
      }
    }
    v.volume = io::load_volume(f);
    char key[256];
    std::snprintf(key, sizeof key, "|%.17g|%.17g|%d|%.17g|%s", v.label ? *v.label : v.iso, v.facet_size_mm, int(v.below) + 2 * int(bool(v.label)),
                  v.pieces.fraction, v.pieces.to_string().c_str());
    c.preop_key = "volume|" + f + key;
    c.preop.volume = std::move(v);
  }

  void intraop(Case& c) const {
    const json& q = need(j, "intraop", "");
    Intraop& x = c.intraop;
    if (q.contains("mesh")) {
      x.mesh = io::load_mesh(file(q, "mesh", "intraop."));
      x.intraop_T_probe = pose(need(q, "probe_pose", "intraop."), "intraop.probe_pose");
    } else if (q.contains("volume")) {
      x.volume = io::load_volume(file(q, "volume", "intraop."));
      x.intraop_T_probe = pose(need(q, "probe_pose", "intraop."), "intraop.probe_pose");
      x.segment = segment_options(q);
      x.geometry.pixel_mm = number(q, "pixel_mm", "intraop.", 0.3);
      x.geometry.half_width_mm = number(q, "half_width_mm", "intraop.", 35);
      x.geometry.elevation_limit_mm = number(q, "sweep_mm", "intraop.", 0.0) / 2;
      if (!(x.geometry.pixel_mm > 0) || !(x.geometry.half_width_mm > x.geometry.pixel_mm))
        fail("'intraop.pixel_mm' and 'half_width_mm' must be > 0, half_width_mm above pixel_mm");
      if (x.geometry.half_width_mm / x.geometry.pixel_mm > 10000)
        fail("'intraop.half_width_mm' / 'pixel_mm' must be at most 10000 (images of at most 20001 pixels a side)");
      if (x.geometry.elevation_limit_mm < 0) fail("'intraop.sweep_mm' must be >= 0");
    } else if (q.contains("images")) {
      const json& imgs = q.at("images");
      if (!imgs.is_array() || imgs.size() != 3) fail("'intraop.images' must list three images (US0, US1, US2)");
      x.segment = segment_options(q);
      x.images.resize(3);
      std::array<bool, 3> given{};
      for (const auto& im : imgs) {
        const json& pl = need(im, "plane", "intraop.images[].");
        if (!pl.is_string()) fail("'intraop.images[].plane' must be US0, US1 or US2");
        const std::string plane = pl.get<std::string>();
        const int i = plane == "US0" ? 0 : plane == "US1" ? 1 : plane == "US2" ? 2 : -1;
        if (i < 0) fail("image plane must be US0, US1 or US2, not '" + plane + "'");
        if (given[i]) fail("image plane " + plane + " is given twice");
        given[i] = true;
        auto pair = [&](const char* key) {
          const json& a = need(im, key, "intraop.images[].");
          if (!a.is_array() || a.size() != 2 || !a[0].is_number() || !a[1].is_number() || !std::isfinite(a[0].get<double>()) ||
              !std::isfinite(a[1].get<double>()))
            fail(std::string("'intraop.images[].") + key + "' must be two finite numbers");
          return Eigen::Vector2d(a[0].get<double>(), a[1].get<double>());
        };
        const Eigen::Vector2d spacing = pair("spacing"), origin = pair("origin");
        if (!(spacing.minCoeff() >= 1e-3) || spacing.maxCoeff() > 100) fail("'intraop.images[].spacing' must be in [0.001, 100] mm");
        x.images[i] = imaging::load_image(file(im, "file", "intraop.images[]."), spacing, origin);
      }
    } else {
      fail("'intraop' needs 'mesh', 'volume' or 'images'");
    }
    // "fov": {"US0": SPEC, "US1": SPEC, "US2": SPEC} (top level or in intraop; a missing plane: none).
    const json* f = j.contains("fov") ? &j.at("fov") : q.contains("fov") ? &q.at("fov") : nullptr;
    if (f) {
      if (!f->is_object()) fail("'fov' must be an object {\"US0\": SPEC, \"US1\": SPEC, \"US2\": SPEC}");
      for (const auto& [key, value] : f->items()) {
        const int i = key == "US0" ? 0 : key == "US1" ? 1 : key == "US2" ? 2 : -1;
        if (i < 0) fail("'fov' planes are US0, US1 and US2, not '" + key + "'");
        if (!value.is_string()) fail("'fov." + key + "' must be a spec string (none, rect:... or fan:...)");
        try {
          x.fov[i] = features::parse_fov(value.get<std::string>(), "fov." + key);
        } catch (const core::InputError& e) {
          fail(e.what());
        }
      }
    }
  }
};

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

json vec_json(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}
json pose_json(const core::Pose& T) { return vec_json(core::pose_to_vector(T)); }
json pose_error_json(const core::PoseError& e) {
  return {{"t_mm", e.t_mm}, {"r_deg", e.r_deg}, {"components", vec_json(e.components)}};
}
json matrix_json(const core::Pose& T) {
  json rows = json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({T.matrix()(i, 0), T.matrix()(i, 1), T.matrix()(i, 2), T.matrix()(i, 3)});
  return rows;
}
// JSON has no infinity: a distance to a section that is not there is null.
json finite_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
}  // namespace

Case read_case(const std::string& path) {
  Reader r{path, {}};
  try {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) r.fail("cannot open (no such file, or not a regular file)");
    if (fs::file_size(path, ec) > (std::uintmax_t(16) << 20)) r.fail("too large for a case file (over 16 MB)");
    std::ifstream in(path);
    if (!in) r.fail("cannot open");
    try {
      r.j = json::parse(in);
    } catch (const json::exception& e) {
      r.fail("not valid JSON (" + std::string(e.what()) + ")");
    }
    if (!r.j.is_object()) r.fail("must be a JSON object");
    Case c;
    c.path = path;
    if (r.j.contains("truth")) c.truth = r.pose(r.j.at("truth"), "truth");
    // "init_error" E (as Table I gives it) instead of "init": the start with E = init^-1 truth.
    if (!r.j.contains("init") && r.j.contains("init_error") && !c.truth) r.fail("'init_error' needs 'truth'");
    c.init = r.j.contains("init") || !r.j.contains("init_error") ? r.pose(r.need(r.j, "init", ""), "init")
                                                                  : core::Pose(*c.truth * r.pose(r.j.at("init_error"), "init_error").inverse());
    r.preop(c);
    r.intraop(c);
    return c;
  } catch (const json::exception& e) {  // a value of the wrong type that a check let through
    r.fail(e.what());
  } catch (const core::InputError& e) {
    const std::string msg = e.what();
    if (msg.rfind("case '", 0) == 0) throw;
    r.fail(msg);  // a file the case names: its reader's message, after the case's name
  }
}

namespace {
json document(const CaseRun& run, std::string_view method, double preop_mesh_ms) {
  const Result& r = run.result;
  const Case& c = run.c;
  json j = {{"case", c.path}, {"method", std::string(method)}};
  j["status"] = to_string(r.status);
  j["converged"] = r.converged();
  j["iterations"] = r.iterations;
  j["prepare_ms"] = r.timings.prepare_ms;
  j["time_ms"] = r.timings.register_ms;
  j["fit_ms"] = r.timings.fit_ms;
  j["T_reg"] = pose_json(r.preop_T_probe);
  j["final_pose"] = pose_json(r.preop_T_probe);
  j["preop_T_probe_matrix"] = matrix_json(r.preop_T_probe);
  if (r.method == Method::vvs) {
    j["restarts"] = r.restarts;
    j["feature_error"] = r.feature_error;
    j["ms_per_iteration"] = r.ms_per_iteration;
    j["singular_values_full"] = vec_json(r.singular_values);
    if (!r.invariants.empty())
      j["worst_invariant"] = {{"name", r.invariants.front().name}, {"value", r.invariants.front().value},
                              {"desired", r.invariants.front().desired}, {"deviation", r.invariants.front().deviation}};
  } else {
    j["fitness_mm2"] = finite_or_null(r.fitness_mm2);
    j["contour_points"] = r.contour_points;
  }
  if (r.axis) {
    j["roll_unobservable"] = true;
    j["axis"] = {{"centre", vec_json(r.axis->centre)}, {"direction", vec_json(r.axis->direction)}};
    if (r.method == Method::vvs) j["roll_put_back_deg"] = r.roll_put_back_deg;
  }
  if (!r.unobservable.empty()) j["warning"] = "unobservable motion: " + r.unobservable;
  if (r.start_missed >= 0) {
    j["start_missed"] = features::plane_name(r.start_missed);
    j["note"] = std::string("at the initial pose the virtual probe's ") + features::plane_name(r.start_missed) +
                " missed the preoperative object: " +
                (r.method == Method::vvs ? "the search about the initial pose ran instead of a first attempt from it"
                                         : "ICP ran from it (it needs no section at the start)");
  }
  if (run.c.preop.volume) {
    j["preop_mesh_ms"] = preop_mesh_ms;
    j["preop_faces"] = run.preop->mesh().faces.size();
    const segmentation::PiecesReport& pr = run.preop->preop_pieces();
    j["preop_pieces"] = {{"found", pr.pieces}, {"kept", pr.kept}, {"dropped", pr.dropped}, {"cavities", pr.cavities},
                         {"kept_mm3", pr.kept_mm3}, {"dropped_mm3", pr.dropped_mm3},
                         {"rule", run.c.preop.volume->pieces.to_string()}};
  }
  // The fit, per plane.
  json planes = json::array();
  for (std::size_t i = 0; i < r.preop_sections.size(); ++i) {
    const PlaneFit& f = r.fit.planes[i];
    planes.push_back({{"plane", features::plane_name(int(i))}, {"mean_mm", finite_or_null(f.mean_mm)},
                      {"p95_mm", finite_or_null(f.p95_mm)}, {"max_mm", finite_or_null(f.max_mm)}, {"dice", f.dice},
                      {"area_intraop_mm2", f.area_intraop_mm2}, {"area_preop_mm2", f.area_preop_mm2}});
  }
  j["fit"] = {{"planes", planes}, {"gated", r.fit.gated}, {"within_tolerance", r.fit.within}};
  if (r.fit.gated) {
    j["fit"]["p95_tolerance_mm"] = r.fit.p95_tolerance_mm;
    j["fit"]["min_dice"] = r.fit.min_dice;
    j["fit"]["uncertainty_mm"] = r.fit.uncertainty_mm;
    j["fit"]["uncertainty_deg"] = r.fit.uncertainty_deg;
    j["fit"]["max_uncertainty_mm"] = r.fit.max_uncertainty_mm;
    j["fit"]["max_uncertainty_deg"] = r.fit.max_uncertainty_deg;
    j["fit"]["pixel_mm"] = r.intraop.pixel_mm;
  }
  // What the intraoperative segmentation left out.
  if (!r.intraop.exact) {
    json d = json::array();
    for (int i = 0; i < 3; ++i) {
      const auto& x = r.intraop.dropped[i];
      d.push_back({{"plane", features::plane_name(i)}, {"pieces", x.pieces}, {"area_mm2", x.area_mm2}, {"holes", x.holes},
                   {"hole_area_mm2", x.hole_area_mm2}});
    }
    j["intraop_dropped"] = d;
  }
  if (run.evaluation) {
    const Evaluation& e = *run.evaluation;
    j["initial_pose_error"] = pose_error_json(e.initial);
    j["pose_error"] = pose_error_json(e.final);
    if (e.final_modulo_roll) {
      json m = pose_error_json(*e.final_modulo_roll);
      m["roll_deg"] = e.roll_deg;
      m["axis"] = vec_json(r.axis->direction);
      j["pose_error_modulo_roll"] = m;  // a body of revolution: its roll is not observable
    }
  }
  return j;
}

std::mutex cache_mutex;
std::map<std::string, std::shared_ptr<Registration>>& cache() {
  static std::map<std::string, std::shared_ptr<Registration>> c;
  return c;
}
}  // namespace

CaseRun run_case(const std::string& path, std::string_view method, const Settings& settings, const Progress& progress) {
  CaseRun run;
  run.c = read_case(path);
  {
    // One segmentation per volume and settings, however many cases share it (usvs table).
    std::lock_guard<std::mutex> lock(cache_mutex);
    auto& slot = cache()[run.c.preop_key];
    if (!slot) {
      try {
        slot = std::make_shared<Registration>(run.c.preop, [&](const std::string& s) {
          if (progress) progress("preop " + s);
        });
      } catch (...) {
        cache().erase(run.c.preop_key);
        throw;
      }
    }
    run.preop = slot;
  }
  Registration& reg = *run.preop;
  const Acquired acquired = [&] {
    try {
      return acquire(run.c.intraop);
    } catch (const core::InputError& e) {  // the fault of what the case names: the case says so
      throw core::InputError("case '" + path + "': " + e.what());
    }
  }();
  if (progress) {
    for (int i = 0; i < 3 && !acquired.exact; ++i) {
      const auto& d = acquired.dropped[i];
      if (d.pieces > 0 || d.holes > 0) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "intraop %s: dropped %d piece(s) of %.3g mm2 and %d hole(s) of %.3g mm2 in all (pieces rule)",
                      features::plane_name(i), d.pieces, d.area_mm2, d.holes, d.hole_area_mm2);
        progress(buf);
      }
    }
    if (reg.symmetry_axis() && settings.detect_symmetry) {
      const Eigen::Vector3d& a = reg.symmetry_axis()->direction;
      char buf[320];
      std::snprintf(buf, sizeof buf, "warning: the preoperative object is a body of revolution (axis %.3f %.3f %.3f): its roll "
                                     "about that axis cannot be registered (status unobservable); see pose_error_modulo_roll",
                    a.x(), a.y(), a.z());
      progress(buf);
    }
    char buf[256];
    std::snprintf(buf, sizeof buf, "%zu preop faces; %s", reg.mesh().faces.size(), std::string(method).c_str());
    progress(buf);
  }
  run.result = reg.run(acquired, run.c.init, settings);
  if (progress && run.result.start_missed >= 0)
    progress(std::string("note: at the initial pose the virtual probe's ") + features::plane_name(run.result.start_missed) +
             " misses the preoperative object: " +
             (settings.method == Method::vvs ? "searching about the initial pose" : "ICP runs from it"));
  if (run.c.truth) run.evaluation = evaluate(run.result, run.c.init, *run.c.truth);
  json j = document(run, method, reg.mesh_ms());
  if (!run.c.truth)
    if (const auto check = centroid_check(reg, run.c.intraop, run.result.preop_T_probe)) {
      json d = json::array();
      for (const auto& [z, dist] : check->along_z) d.push_back({{"z_mm", z}, {"d_mm", dist}});
      j["centroid_check"] = {{"along_z", d}, {"max_d_mm", check->max_d_mm}};
    }
  j["peak_rss_mb"] = peak_rss_mb();
  run.document = j.dump(2);
  return run;
}

CaseRun run_case(const std::string& path, std::string_view method, const Progress& progress) {
  return run_case(path, method, preset(method), progress);
}

std::string register_case_json(const std::string& path, std::string_view method) { return run_case(path, method).document; }

}  // namespace usvs::registration
