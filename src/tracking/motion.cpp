#include "usvs/tracking/motion.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "usvs/core/errors.hpp"

namespace usvs::tracking {

namespace {
using core::InputError;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, sep)) out.push_back(item);
  if (!s.empty() && s.back() == sep) out.emplace_back();
  return out;
}

double number(const std::string& tok, const std::string& what) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(tok, &used);
  } catch (const std::exception&) {
    throw InputError(what + ": '" + tok + "' is not a number");
  }
  while (used < tok.size() && std::isspace(static_cast<unsigned char>(tok[used]))) ++used;
  if (used != tok.size()) throw InputError(what + ": '" + tok + "' is not a number");
  if (!std::isfinite(x)) throw InputError(what + ": '" + tok + "' is not finite");
  return x;
}

void check_range(double x, double lo, double hi, const std::string& name, const std::string& what) {
  if (!(x >= lo && x <= hi)) {
    std::ostringstream m;
    m << what << ": " << name << " = " << x << " is outside [" << lo << ", " << hi << "]";
    throw InputError(m.str());
  }
}

Eigen::Vector3d unit_axis(const std::vector<double>& v, std::size_t first, const std::string& what) {
  const Eigen::Vector3d a(v[first], v[first + 1], v[first + 2]);
  if (!(a.norm() > 1e-9)) throw InputError(what + ": the axis (" + std::to_string(a.x()) + ", " + std::to_string(a.y()) + ", " +
                                           std::to_string(a.z()) + ") is zero");
  return a.normalized();
}

// Limits of the specs: far beyond any physiological motion, small enough that nothing overflows.
constexpr double max_amp_mm = 1000, max_speed_mm_s = 1000, min_period_s = 0.01, max_period_s = 3600;

void read_file(const std::string& path, std::vector<double>& times, std::vector<core::Pose>& poses) {
  std::ifstream f(path);
  if (!f) throw InputError("motion file '" + path + "': cannot be read");
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (lineno > 10'000'000) throw InputError("motion file '" + path + "': more than 10 000 000 lines");
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    std::istringstream in(line);
    std::vector<std::string> toks;
    for (std::string t; in >> t;) toks.push_back(t);
    if (toks.empty() || toks[0][0] == '#') continue;
    // A header line (t,tx,ty,...) before the first sample.
    if (times.empty() && poses.empty() && !(std::isdigit(static_cast<unsigned char>(toks[0][0])) || toks[0][0] == '-' ||
                                            toks[0][0] == '+' || toks[0][0] == '.'))
      continue;
    const std::string where = "motion file '" + path + "' line " + std::to_string(lineno);
    if (toks.size() != 7) throw InputError(where + ": expected 7 columns t,tx,ty,tz,rx,ry,rz, got " + std::to_string(toks.size()));
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = number(toks[i], where);
    if (!times.empty() && !(v[0] > times.back())) throw InputError(where + ": times must increase");
    for (int i = 1; i < 4; ++i) check_range(v[i], -max_amp_mm, max_amp_mm, "translation (mm)", where);
    for (int i = 4; i < 7; ++i) check_range(v[i], -360, 360, "rotation (deg)", where);
    times.push_back(v[0]);
    core::Vector6d p;
    p << v[1], v[2], v[3], v[4], v[5], v[6];
    poses.push_back(core::pose_from_vector(p));
  }
  if (times.size() < 2) throw InputError("motion file '" + path + "': fewer than two samples");
  if (times.front() != 0) throw InputError("motion file '" + path + "': the first sample must be at t = 0");
  const core::PoseError e0 = core::pose_error(poses.front(), core::Pose::Identity());
  if (e0.t_mm > 1e-9 || e0.r_deg > 1e-9) throw InputError("motion file '" + path + "': the pose at t = 0 must be the identity");
}
}  // namespace

Motion Motion::parse(const std::string& spec) {
  Motion m;
  m.spec_ = spec;
  const std::string what = "--motion '" + spec + "'";
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos)
    throw InputError(what + ": expected breathing:..., sine:..., ramp:... or file:PATH");
  const std::string kind = spec.substr(0, colon), rest = spec.substr(colon + 1);
  if (kind == "file") {
    if (rest.empty()) throw InputError(what + ": no file given");
    m.kind_ = Kind::file;
    read_file(rest, m.times_, m.poses_);
    return m;
  }
  std::vector<double> v;
  for (const std::string& tok : split(rest, ',')) v.push_back(number(tok, what));
  auto count = [&](std::initializer_list<std::size_t> allowed, const char* form) {
    for (std::size_t n : allowed)
      if (v.size() == n) return;
    throw InputError(what + ": expected " + form + ", got " + std::to_string(v.size()) + " numbers");
  };
  if (kind == "breathing") {
    m.kind_ = Kind::breathing;
    count({3, 6, 7}, "AMP_MM,PERIOD_S,N[,AX,AY,AZ[,ROT_DEG]]");
    m.amp_ = v[0];
    m.period_ = v[1];
    check_range(m.amp_, 0, max_amp_mm, "AMP_MM", what);
    check_range(m.period_, min_period_s, max_period_s, "PERIOD_S", what);
    check_range(v[2], 1, 10, "N", what);
    if (v[2] != std::floor(v[2])) throw InputError(what + ": N must be a whole number");
    m.n_ = int(v[2]);
    if (v.size() >= 6) m.axis_ = unit_axis(v, 3, what);
    if (v.size() == 7) {
      check_range(v[6], -180, 180, "ROT_DEG", what);
      m.rot_rad_ = v[6] * M_PI / 180;
    }
  } else if (kind == "sine") {
    m.kind_ = Kind::sine;
    count({2, 5}, "AMP_MM,PERIOD_S[,AX,AY,AZ]");
    m.amp_ = v[0];
    m.period_ = v[1];
    check_range(m.amp_, 0, max_amp_mm, "AMP_MM", what);
    check_range(m.period_, min_period_s, max_period_s, "PERIOD_S", what);
    if (v.size() == 5) m.axis_ = unit_axis(v, 2, what);
  } else if (kind == "ramp") {
    m.kind_ = Kind::ramp;
    count({1, 4}, "SPEED_MM_S[,AX,AY,AZ]");
    m.speed_ = v[0];
    check_range(m.speed_, -max_speed_mm_s, max_speed_mm_s, "SPEED_MM_S", what);
    if (v.size() == 4) m.axis_ = unit_axis(v, 1, what);
  } else {
    throw InputError(what + ": unknown motion '" + kind + "' (breathing, sine, ramp, file)");
  }
  return m;
}

core::Pose Motion::at(double t) const {
  core::Pose M = core::Pose::Identity();
  switch (kind_) {
    case Kind::breathing: {
      // Lujan's model; the rotation follows the same fraction of the stroke (in phase).
      const double fraction = 1 - std::pow(std::cos(M_PI * t / period_), 2 * n_);
      M.linear() = Eigen::AngleAxisd(rot_rad_ * fraction, axis_).toRotationMatrix();
      M.translation() = amp_ * fraction * axis_;
      break;
    }
    case Kind::sine: M.translation() = amp_ * std::sin(2 * M_PI * t / period_) * axis_; break;
    case Kind::ramp: M.translation() = speed_ * t * axis_; break;
    case Kind::file: {
      if (t <= times_.front()) return poses_.front();
      if (t >= times_.back()) return poses_.back();
      const std::size_t i = std::size_t(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
      const double u = (t - times_[i]) / (times_[i + 1] - times_[i]);
      const Eigen::Quaterniond a(poses_[i].linear()), b(poses_[i + 1].linear());
      M.linear() = a.slerp(u, b).toRotationMatrix();
      M.translation() = (1 - u) * poses_[i].translation() + u * poses_[i + 1].translation();
      break;
    }
  }
  return M;
}

std::optional<double> Motion::period() const {
  if (kind_ == Kind::breathing || kind_ == Kind::sine) return period_;
  return std::nullopt;
}

double Motion::end_time() const { return kind_ == Kind::file ? times_.back() : std::numeric_limits<double>::infinity(); }

}  // namespace usvs::tracking
