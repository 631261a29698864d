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

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

}  // namespace usvs::app
