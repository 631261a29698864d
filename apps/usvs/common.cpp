#include "common.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <iostream>

#include "usvs/core/errors.hpp"

namespace usvs::app {

json to_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (int i = 0; i < M.rows(); ++i) {
    json r = json::array();
    for (int j = 0; j < M.cols(); ++j) r.push_back(M(i, j));
    rows.push_back(r);
  }
  return rows;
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

features::ProbeKind parse_probe(const std::string& s) {
  if (s == "multi") return features::ProbeKind::multi;
  if (s == "single") return features::ProbeKind::single;
  throw core::InputError("--probe must be multi or single, not '" + s + "'");
}

void print_json(const json& j) { std::cout << j.dump(2) << std::endl; }

std::vector<std::string> split_list(const std::string& s, const std::vector<std::string>& allowed, const std::string& option) {
  std::vector<std::string> out;
  for (std::size_t p = 0, q; p <= s.size(); p = q + 1) {
    q = s.find(',', p);
    if (q == std::string::npos) q = s.size();
    const std::string x = s.substr(p, q - p);
    if (std::find(allowed.begin(), allowed.end(), x) == allowed.end()) {
      std::string names;
      for (const auto& a : allowed) names += (names.empty() ? "" : ", ") + a;
      throw core::InputError(option + ": unknown value '" + x + "' (" + names + ")");
    }
    out.push_back(x);
  }
  return out;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void add_restart_options(CLI::App* sub, RestartArgs& r, bool ranges) {
  sub->add_option("--restarts", r.restarts, "retries from other starts when an attempt fails (default 64; 0 with --probe single)");
  sub->add_option("--search", r.search, "restart from the best of this many poses about the start (0: random restarts)")->capture_default_str();
  if (ranges) {
    sub->add_option("--search-mm", r.search_mm, "the search's range of translation (mm)")->capture_default_str();
    sub->add_option("--search-deg", r.search_deg, "the search's range of rotation (deg)")->capture_default_str();
  }
  sub->add_option("--restart-mm", r.restart_mm, "random restarts (--search 0): largest shift per axis (mm)")->capture_default_str();
  sub->add_option("--restart-deg", r.restart_deg, "random restarts (--search 0): largest turn per axis (deg)")->capture_default_str();
}

void check_restarts(const RestartArgs& r) {
  if (r.restarts.value_or(0) < 0 || r.search < 0 || !(r.search_mm >= 0) || !(r.search_deg >= 0) || !(r.restart_mm >= 0) ||
      !(r.restart_deg >= 0))
    throw core::InputError("--restarts, --search, --search-mm, --search-deg, --restart-mm and --restart-deg must be >= 0");
}

void apply_restarts(const RestartArgs& r, servo::ServoOptions& opt) {
  check_restarts(r);
  opt.restarts = r.restarts.value_or(opt.probe == features::ProbeKind::multi ? 64 : 0);
  opt.search_samples = r.search;
  opt.search_mm = r.search_mm;
  opt.search_deg = r.search_deg;
  opt.restart_mm = r.restart_mm;
  opt.restart_deg = r.restart_deg;
}

void add_fov_options(CLI::App* sub, FovArgs& f) {
  sub->add_option("--fov", f.all, "field of view of every plane: none, rect:XMIN,XMAX,YMIN,YMAX or "
                                  "fan:APEX_X,APEX_Y,HALF_ANGLE_DEG,R_MIN,R_MAX (mm, deg; plane coordinates)")
      ->capture_default_str();
  for (int i = 0; i < 3; ++i)
    sub->add_option("--fov-us" + std::to_string(i), f.plane[i], std::string("field of view of ") + features::plane_name(i) + " (overrides --fov)");
}

features::ProbeFov parse_fov_args(const FovArgs& f) {
  features::ProbeFov fov;
  const features::FieldOfView all = features::parse_fov(f.all, "--fov");
  for (int i = 0; i < 3; ++i)
    fov[i] = f.plane[i].empty() ? all : features::parse_fov(f.plane[i], "--fov-us" + std::to_string(i));
  return fov;
}

json fov_json(const features::ProbeFov& fov) {
  json j = json::object();
  for (int i = 0; i < 3; ++i) j[features::plane_name(i)] = fov[i].spec();
  return j;
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

}  // namespace usvs::app
