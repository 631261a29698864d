#include "usvs/tracking/tracking.hpp"

#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <sstream>

#include "usvs/core/errors.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/servo/control_law.hpp"

namespace usvs::tracking {

const char* to_string(Controller c) {
  switch (c) {
    case Controller::proportional: return "proportional";
    case Controller::kalman: return "kalman";
    case Controller::repetitive: return "repetitive";
  }
  return "?";
}

Controller parse_controller(const std::string& name) {
  for (Controller c : all_controllers())
    if (name == to_string(c)) return c;
  throw core::InputError("--controller must be proportional, kalman, repetitive or all, not '" + name + "'");
}

std::vector<Controller> all_controllers() { return {Controller::proportional, Controller::kalman, Controller::repetitive}; }

double stable_gain_limit(int d) { return 2 * std::sin(M_PI / (2 * (2 * d + 1))); }

void check_options(const TrackOptions& o) {
  using core::InputError;
  if (!(o.rate_hz >= 0.1 && o.rate_hz <= 1000)) throw InputError("--rate must be within [0.1, 1000] Hz");
  if (o.latency_frames < 0 || o.latency_frames > 100) throw InputError("--latency must be within [0, 100] frames");
  if (!(o.duration_s > 0 && o.duration_s <= 36000)) throw InputError("--duration must be within (0, 36000] s");
  if (o.duration_s * o.rate_hz > 1e6) throw InputError("--duration times --rate must be at most 1 000 000 images");
  if (!(o.gain > 0) || !std::isfinite(o.gain)) throw InputError("--gain must be > 0");
  const double g_max = stable_gain_limit(o.latency_frames);
  if (!(o.gain / o.rate_hz < g_max)) {
    std::ostringstream m;
    m << "--gain " << o.gain << " is beyond the stability limit of the loop with " << o.latency_frames
      << " frame(s) of latency at " << o.rate_hz << " Hz (lambda < " << g_max * o.rate_hz << " /s)";
    throw InputError(m.str());
  }
  if (o.warmup_s && !(*o.warmup_s >= 0 && *o.warmup_s < o.duration_s)) throw InputError("--warmup must be within [0, duration)");
  if (o.period_s && !(*o.period_s > 0 && *o.period_s <= 3600)) throw InputError("--period must be within (0, 3600] s");
  if (!(o.damping >= 0 && o.damping < 1)) throw InputError("damping must be within [0, 1)");
  if (!(o.kalman_bandwidth_hz > 0 && o.kalman_bandwidth_hz <= o.rate_hz)) throw InputError("the Kalman bandwidth must be within (0, rate]");
  if (!(o.learning_gain > 0 && o.learning_gain <= 1)) throw InputError("the learning gain must be within (0, 1]");
}

core::PoseError pose_error_modulo_turn(const core::Pose& T_est, const core::Pose& T_true, const servo::RevolutionAxis& axis) {
  // E(theta) = T_est^-1 S(theta) T_true; trace(R_est^T R(theta) R_true) = trace(R(theta) B) with
  // B = R_true R_est^T is  c (tr B - a'Ba) + s tr([a]x B) + a'Ba, largest at theta below.
  const Eigen::Vector3d a = axis.direction.normalized();
  const Eigen::Matrix3d B = T_true.linear() * T_est.linear().transpose();
  const double theta = std::atan2((core::hat(a) * B).trace(), B.trace() - a.dot(B * a));
  core::Pose S = core::Pose::Identity();
  S.linear() = Eigen::AngleAxisd(theta, a).toRotationMatrix();
  S.translation() = axis.centre - S.linear() * axis.centre;
  return core::pose_error(T_est, S * T_true);
}

namespace {

// What reaches the controller: one image's feature error and interaction matrix.
struct Image {
  int k = 0;
  bool lost = true;
  Eigen::VectorXd e;  // s - s* (extended features, angles folded)
  Eigen::MatrixXd L;  // interaction_full
};

// Shared by the laws: the loop's constants and every twist applied so far.
struct Context {
  double h = 0.04, lambda = 5, damping = 1e-6;
  Eigen::MatrixXd roll_projector;  // I, or I - r r^T without the roll of a body of revolution
  features::FeatureSet set;
  std::vector<core::Vector6d> v;   // v[i]: the twist applied over [t_i, t_i+1)
  // v = -pinv(L) y with servo's damped pseudo-inverse (control_law), the roll left out.
  [[nodiscard]] core::Vector6d solve(const Eigen::MatrixXd& L, const Eigen::VectorXd& y) const {
    return servo::control_law(L * roll_projector, y, 1.0, damping);
  }
  // sum of v_i h for i in [from, to)
  [[nodiscard]] core::Vector6d displacement(int from, int to) const {
    core::Vector6d d = core::Vector6d::Zero();
    for (int i = from; i < to; ++i) d += v[i] * h;
    return d;
  }
};

class Law {
 public:
  explicit Law(const Context& c) : c_(c) {}
  virtual ~Law() = default;
  virtual void receive(const Image& im) = 0;  // image j - latency, at step j
  virtual core::Vector6d command(int j) = 0;  // the twist for [t_j, t_j+1)
 protected:
  const Context& c_;
};

// eq. 1 on the latest image that saw the object.
class Proportional final : public Law {
 public:
  using Law::Law;
  void receive(const Image& im) override {
    if (!im.lost) last_ = im;
  }
  core::Vector6d command(int) override {
    if (last_.lost) return core::Vector6d::Zero();
    return c_.solve(last_.L, c_.lambda * last_.e);
  }
 private:
  Image last_;
};

// The object's own motion in feature space, measured between two images that saw the object:
// the feature change minus what the probe's motion explains (ds/dt = L_s v + ds/dt|object),
// with L_s the mean of its values at both ends (trapezoid rule).
class DisturbanceMeter {
 public:
  // Returns false for the first image (nothing to compare with); else delta and the span [k0, k).
  bool measure(const Context& c, const Image& im, Eigen::VectorXd& delta, int& k0) {
    if (im.lost) return false;
    const bool have = have_;
    if (have) {
      delta = features::feature_error(c.set, im.e, e_) - 0.5 * (L_ + im.L) * c.displacement(k_, im.k);
      k0 = k_;
    }
    have_ = true;
    e_ = im.e;
    L_ = im.L;
    k_ = im.k;
    return have;
  }
 private:
  bool have_ = false;
  Eigen::VectorXd e_;
  Eigen::MatrixXd L_;
  int k_ = 0;
};

// Per feature, a constant-acceleration Kalman filter of the object's cumulative motion p in
// feature space (state p, dp/dt, d2p/dt2; white jerk; p measured by summing the disturbance
// increments). All features share F, Q and R up to scale, hence one covariance and one gain.
class MotionFilter {
 public:
  MotionFilter(double h, double bandwidth_hz) : h_(h) {
    const double w = 2 * M_PI * bandwidth_hz;
    q_ = std::pow(w, 6) * h;  // jerk density over a unit measurement variance: cut-off near w
  }
  // Returns the measured increment (delta over [k0, im.k)) when there was a previous view.
  bool update(const Context& c, const Image& im, Eigen::VectorXd& delta, int& k0) {
    if (im.lost) return false;
    const bool have = meter_.measure(c, im, delta, k0);
    if (!have) {  // the first view: p = 0, its rates unknown
      x_ = Eigen::MatrixXd::Zero(3, im.e.size());
      P_ = Eigen::Matrix3d::Zero();
      P_(0, 0) = 1;
      P_(1, 1) = P_(2, 2) = 1e4;
      z_ = Eigen::VectorXd::Zero(im.e.size());
    } else {
      z_ += delta;
      const double dt = (im.k - k_) * h_;
      Eigen::Matrix3d F, Q;
      F << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
      const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
      Q << d5 / 20, d4 / 8, d3 / 6, d4 / 8, d3 / 3, d2 / 2, d3 / 6, d2 / 2, dt;
      x_ = F * x_;
      P_ = F * P_ * F.transpose() + q_ * Q;
      const Eigen::Vector3d K = P_.col(0) / (P_(0, 0) + 1.0);  // R = 1
      x_ += K * (z_.transpose() - x_.row(0));
      P_ = (Eigen::Matrix3d::Identity() - K * Eigen::RowVector3d(1, 0, 0)) * P_;
    }
    k_ = im.k;
    ready_ = true;
    return have;
  }
  [[nodiscard]] bool ready() const { return ready_; }
  // p predicted tau after the last image, minus p there.
  [[nodiscard]] Eigen::VectorXd ahead(double tau) const {
    return (x_.row(1) * tau + x_.row(2) * (tau * tau / 2)).transpose();
  }
  // The mean object velocity in feature space predicted over [t_j, t_j+1).
  [[nodiscard]] Eigen::VectorXd velocity(int j) const {
    const double tau = (j - k_) * h_;
    return (ahead(tau + h_) - ahead(tau)) / h_;
  }
 private:
  DisturbanceMeter meter_;
  double h_, q_ = 0;
  int k_ = 0;
  bool ready_ = false;
  Eigen::MatrixXd x_;
  Eigen::Matrix3d P_;
  Eigen::VectorXd z_;
};

// Feedback on the error predicted to the present (a Smith predictor: the image's error plus
// what the probe's twists and the object's predicted motion changed since), plus the
// predicted object motion fed forward.
class Kalman final : public Law {
 public:
  Kalman(const Context& c, double bandwidth_hz) : Law(c), filter_(c.h, bandwidth_hz) {}
  void receive(const Image& im) override {
    Eigen::VectorXd delta;
    int k0 = 0;
    filter_.update(c_, im, delta, k0);
    if (!im.lost) last_ = im;
  }
  core::Vector6d command(int j) override {
    if (last_.lost) return core::Vector6d::Zero();
    const double tau = (j - last_.k) * c_.h;
    const Eigen::VectorXd e_now = last_.e + last_.L * c_.displacement(last_.k, j) + filter_.ahead(tau);
    return c_.solve(last_.L, c_.lambda * e_now + filter_.velocity(j));
  }
 private:
  MotionFilter filter_;
  Image last_;
};

// The Kalman controller plus a repetitive term: a memory of one period of what the filter's
// prediction missed, r_i = w_i - f_i (w_i the object's feature velocity measured over
// interval i = [t_i, t_i+1), f_i the filter's prediction used at step i), learned as
// l_i = Q[l](t_i - T) + k (r_i - Q[l](t_i - T)) and fed forward one period later, at the
// same phase. Q is the zero-phase low-pass (1 2 1)/4 over neighbouring intervals (the
// stability filter); the period T is the motion's, or estimated from the measured motion.
class Repetitive final : public Law {
 public:
  Repetitive(const Context& c, double bandwidth_hz, std::optional<double> period_s, double learning_gain, int latency)
      : Law(c), filter_(c.h, bandwidth_hz), k_(learning_gain), latency_(latency) {
    if (period_s) T_ = *period_s;
  }
  void receive(const Image& im) override {
    Eigen::VectorXd delta;
    int k0 = 0;
    if (filter_.update(c_, im, delta, k0)) {
      const Eigen::VectorXd w = delta / ((im.k - k0) * c_.h);
      if (int(learned_.size()) < im.k) learned_.resize(im.k);
      for (int i = k0; i < im.k; ++i) {
        measured_.push_back(w);
        const Eigen::VectorXd r = w - (i < int(kf_.size()) && kf_[i].size() ? kf_[i] : Eigen::VectorXd::Zero(w.size()));
        Eigen::VectorXd prev;
        learned_[i] = T_ > 0 && read((i + 0.5) * c_.h - T_, prev) ? Eigen::VectorXd(prev + k_ * (r - prev)) : Eigen::VectorXd(k_ * r);
      }
      if (T_ <= 0) estimate_period();
    }
    if (!im.lost) last_ = im;
  }
  core::Vector6d command(int j) override {
    if (int(used_.size()) <= j) used_.resize(j + 1), kf_.resize(j + 1);
    if (last_.lost) return core::Vector6d::Zero();
    kf_[j] = filter_.velocity(j);
    Eigen::VectorXd l;
    used_[j] = T_ > 0 && read((j + 0.5) * c_.h - T_, l) ? Eigen::VectorXd(kf_[j] + l) : kf_[j];
    // The error now: the image's, plus the probe's twists and the object motion predicted since.
    Eigen::VectorXd e_now = last_.e + last_.L * c_.displacement(last_.k, j);
    for (int i = last_.k; i < j; ++i)
      if (used_[i].size() > 0) e_now += used_[i] * c_.h;
    return c_.solve(last_.L, c_.lambda * e_now + used_[j]);
  }
  [[nodiscard]] double period() const { return T_; }

 private:
  // Q[l] at interval-centre time t, linear between intervals; false when not learned yet.
  bool read(double t, Eigen::VectorXd& out) const {
    if (t < 0.5 * c_.h) return false;
    const double u = t / c_.h - 0.5;
    const int i = int(std::floor(u));
    const double f = u - i;
    Eigen::VectorXd a, b;
    if (!filtered(i, a)) return false;
    if (f > 0 && filtered(i + 1, b)) out = (1 - f) * a + f * b;
    else out = a;
    return true;
  }
  bool filtered(int i, Eigen::VectorXd& out) const {
    if (!known(i)) return false;
    out = 2 * learned_[i];
    double w = 2;
    for (int n : {i - 1, i + 1})
      if (known(n)) out += learned_[n], w += 1;
    out /= w;
    return true;
  }
  bool known(int i) const { return i >= 0 && i < int(learned_.size()) && learned_[i].size() > 0; }

  // Once a second: the lag of the largest normalised autocorrelation (above 0.9, the first
  // peak) of the measured object velocity, over lags from latency + 3 frames to a third of
  // what was measured. A motion without variation (a ramp) never gets a period.
  void estimate_period() {
    const int n = int(measured_.size()), rate = std::max(1, int(std::lround(1 / c_.h)));
    if (n < 3 * (latency_ + 4) || n % rate != 0) return;
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(measured_.front().size());
    for (const auto& w : measured_) mean += w;
    mean /= n;
    double var = 0;
    for (const auto& w : measured_) var += (w - mean).squaredNorm();
    if (!(var > 1e-12 * n)) return;
    double best = 0.9, prev = 1;
    int lag = 0;
    for (int tau = latency_ + 3; tau <= n / 3; ++tau) {
      double s = 0, a = 0, b = 0;
      for (int i = 0; i + tau < n; ++i) {
        const Eigen::VectorXd x = measured_[i] - mean, y = measured_[i + tau] - mean;
        s += x.dot(y), a += x.squaredNorm(), b += y.squaredNorm();
      }
      const double r = s / std::sqrt(a * b);
      if (lag > 0 && r < prev) break;  // past the first peak above the threshold
      if (r > best) best = r, lag = tau;
      prev = r;
    }
    if (lag > 0) T_ = lag * c_.h;
  }

  MotionFilter filter_;
  Image last_;
  double T_ = 0, k_;
  int latency_;
  std::vector<Eigen::VectorXd> learned_, kf_, used_, measured_;
};

// I - r r^T, r the unit twist of the probe's roll about the object's axis of revolution seen
// from the desired pose (the probe stays near it): the roll is kept out of the control.
Eigen::MatrixXd roll_projector(const core::Pose& O_T_P, const std::optional<servo::RevolutionAxis>& axis) {
  if (!axis) return Eigen::MatrixXd::Identity(6, 6);
  const Eigen::Vector3d c = O_T_P.inverse() * axis->centre, a = O_T_P.linear().transpose() * axis->direction.normalized();
  core::Vector6d r;
  r << c.cross(a), a;
  r.normalize();
  return Eigen::MatrixXd::Identity(6, 6) - r * r.transpose();
}

double rms(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v * v;
  return x.empty() ? 0 : std::sqrt(s / double(x.size()));
}
}  // namespace

TrackResult track(slicing::PlaneSlicer& slicer, const core::Pose& O_T_P_star, const Motion& motion, Controller controller,
                  const TrackOptions& opt) {
  check_options(opt);
  const std::optional<double> period = opt.period_s ? opt.period_s : motion.period();
  const double warmup = opt.warmup_s ? *opt.warmup_s : period ? *period : 0.5 * opt.duration_s;
  if (!(warmup < opt.duration_s))
    throw core::InputError("--duration must be longer than the first period of the motion (the errors are summarised after it)");
  if (motion.end_time() < opt.duration_s) throw core::InputError("the motion file ends before --duration");
  if (controller == Controller::repetitive) {
    if (period && *period * opt.rate_hz < opt.latency_frames + 3)
      throw core::InputError("the repetitive controller needs a period of at least latency + 3 images");
  }

  Context c;
  c.h = 1 / opt.rate_hz;
  c.lambda = opt.gain;
  c.damping = opt.damping;
  c.roll_projector = roll_projector(O_T_P_star, opt.symmetry);
  c.set = features::extended_features();
  const features::ProbeKind kind = features::ProbeKind::multi;
  features::View view;
  features::observe(slicer, kind, O_T_P_star, view);
  if (view.missing >= 0)
    throw core::InputError(std::string("plane ") + features::plane_name(view.missing) + " does not cut the object at the view pose");
  const Eigen::VectorXd s_star = features::feature_vector(view, c.set);

  std::unique_ptr<Law> law;
  switch (controller) {
    case Controller::proportional: law = std::make_unique<Proportional>(c); break;
    case Controller::kalman: law = std::make_unique<Kalman>(c, opt.kalman_bandwidth_hz); break;
    case Controller::repetitive:
      law = std::make_unique<Repetitive>(c, opt.kalman_bandwidth_hz, period, opt.learning_gain, opt.latency_frames);
      break;
  }

  TrackResult r;
  r.controller = controller;
  r.warmup_s = warmup;
  r.modulo_roll = opt.symmetry.has_value();
  const int K = int(std::floor(opt.duration_s * opt.rate_hz + 1e-9));
  std::deque<Image> pending;
  core::Pose W_T_P = O_T_P_star;  // M(0) = I
  std::vector<double> et, er, ef;
  std::vector<std::vector<double>> per_period;
  double step_ms = 0;
  c.v.reserve(K + 1);
  for (int j = 0; j <= K; ++j) {
    Sample s;
    s.t = j * c.h;
    s.W_T_O = motion.at(s.t);
    s.W_T_P = W_T_P;
    const core::Pose O_T_P = s.W_T_O.inverse() * W_T_P;
    const auto t0 = std::chrono::steady_clock::now();
    features::observe(slicer, kind, O_T_P, view);
    Image im;
    im.k = j;
    if (view.missing < 0) {
      im.e = features::feature_error(c.set, features::feature_vector(view, c.set), s_star);
      im.L = features::interaction_full(view, c.set);
      im.lost = !(im.e.allFinite() && im.L.allFinite());
    }
    pending.push_back(im);
    if (j >= opt.latency_frames) {
      law->receive(pending.front());
      pending.pop_front();
    }
    s.v = law->command(j);
    step_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    c.v.push_back(s.v);

    const core::PoseError e = opt.symmetry ? pose_error_modulo_turn(O_T_P, O_T_P_star, *opt.symmetry)
                                           : core::pose_error(O_T_P, O_T_P_star);
    s.error_t_mm = e.t_mm;
    s.error_r_deg = e.r_deg;
    s.error_components = e.components;
    s.lost = im.lost;
    s.feature_error = im.lost ? 0 : im.e.norm();
    r.lost_frames += im.lost;
    if (s.t >= warmup - 1e-9) {
      et.push_back(e.t_mm);
      er.push_back(e.r_deg);
      r.max_t_mm = std::max(r.max_t_mm, e.t_mm);
      r.max_r_deg = std::max(r.max_r_deg, e.r_deg);
      if (!im.lost) ef.push_back(s.feature_error);
    }
    if (period) {
      const int p = int(std::floor(s.t / *period + 1e-9));
      if (int(per_period.size()) <= p) per_period.resize(p + 1);
      per_period[p].push_back(e.t_mm);
    }
    if (opt.keep_series) r.series.push_back(s);
    W_T_P = W_T_P * core::exp_se3(s.v * c.h);  // T <- T exp(dt v), in the probe's own frame
  }
  r.frames = K + 1;
  r.rms_t_mm = rms(et);
  r.rms_r_deg = rms(er);
  r.feature_rms = rms(ef);
  r.ms_per_step = step_ms / r.frames;
  // Whole periods only.
  if (period)
    for (std::size_t p = 0; p < per_period.size() && double(p + 1) * *period <= K * c.h + 1e-9; ++p)
      r.period_rms_t_mm.push_back(rms(per_period[p]));
  return r;
}

}  // namespace usvs::tracking
