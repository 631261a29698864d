#pragma once
/// Tracking a moving object: the probe keeps the view it had at t = 0 while the object moves
/// (docs/tracking.md). Images arrive every 1/rate s and reach the controller `latency` frames
/// later; the controller's twist is applied until the next image (T <- T exp(dt v), probe frame).
#include <optional>
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"
#include "usvs/servo/servo_loop.hpp"
#include "usvs/slicing/plane_slicer.hpp"
#include "usvs/tracking/motion.hpp"

namespace usvs::tracking {

/// proportional: eq. 1 on the latest image, v = -lambda pinv(L_s) (s - s*).
/// kalman: feedback on the error predicted to the present, plus the object's own motion in
/// feature space estimated by a Kalman filter (constant acceleration per feature), fed forward.
/// repetitive: the kalman controller plus a repetitive term that learns, over one period of
/// the motion, what the filter's prediction missed (with a zero-phase low-pass stability filter).
enum class Controller { proportional, kalman, repetitive };
[[nodiscard]] const char* to_string(Controller c);
/// "proportional", "kalman" or "repetitive"; throws core::InputError otherwise.
[[nodiscard]] Controller parse_controller(const std::string& name);
[[nodiscard]] std::vector<Controller> all_controllers();

struct TrackOptions {
  double rate_hz = 25;      ///< images per second
  int latency_frames = 1;   ///< an image reaches the controller this many periods after it was taken
  double duration_s = 20;   ///< images at t = k / rate for k = 0 .. floor(duration * rate)
  double gain = 5;          ///< lambda (1/s) of the feedback term of every controller
  /// The errors are summarised from this time on; default: the motion's period (or `period_s`),
  /// or half the duration for a motion without one.
  std::optional<double> warmup_s;
  /// The repetitive controller's period; default: the motion's, or else estimated online from
  /// the measured motion (until then it acts as the kalman controller).
  std::optional<double> period_s;
  /// Damping of the pseudo-inverse, as servo's (servo::ServoOptions::damping).
  double damping = 1e-6;
  /// Kalman filter: bandwidth of the constant-acceleration filter (Hz), i.e. the ratio of the
  /// jerk noise to the measurement noise (docs/tracking.md).
  double kalman_bandwidth_hz = 4;
  /// Repetitive controller: learning gain per period (0 < k <= 1).
  double learning_gain = 1;
  /// A body of revolution: the roll about its axis is kept out of the control (as servo does)
  /// and the pose errors are measured modulo that roll.
  std::optional<servo::RevolutionAxis> symmetry;
  bool keep_series = true;
};

/// Throws core::InputError when an option is out of range (rate, latency, duration, gain
/// beyond the stability limit of the delayed loop, a period shorter than the latency allows).
void check_options(const TrackOptions& options);

/// The largest per-frame gain g = lambda / rate for which the delayed proportional loop
/// e_{k+1} = e_k - g e_{k-d} is stable: 2 sin(pi / (2 (2d + 1))) (docs/tracking.md).
[[nodiscard]] double stable_gain_limit(int latency_frames);

/// One image instant.
struct Sample {
  double t = 0;
  core::Pose W_T_O, W_T_P;       ///< object and probe in the world
  double error_t_mm = 0, error_r_deg = 0;  ///< the probe's pose relative to the object against the desired one
  core::Vector6d error_components = core::Vector6d::Zero();  ///< translation mm, theta*u deg (conventions.md)
  double feature_error = 0;      ///< |s - s*| (extended features; mm and rad mixed), 0 when lost
  bool lost = false;             ///< a plane did not cut the object
  core::Vector6d v = core::Vector6d::Zero();  ///< the twist applied from this instant to the next
};

struct TrackResult {
  Controller controller = Controller::proportional;
  int frames = 0;            ///< images taken
  int lost_frames = 0;       ///< images in which a plane did not cut the object (all of the run)
  double warmup_s = 0;       ///< the summaries below are over t >= warmup_s
  double rms_t_mm = 0, rms_r_deg = 0, max_t_mm = 0, max_r_deg = 0;
  double feature_rms = 0;    ///< RMS of |s - s*| over the images that saw the object
  double ms_per_step = 0;    ///< observing one image (sections, features, interaction) and computing the twist
  bool modulo_roll = false;  ///< pose errors with the roll about the symmetry axis factored out
  /// RMS translation error of each whole period of the motion (the repetitive controller learns).
  std::vector<double> period_rms_t_mm;
  std::vector<Sample> series;
};

/// Runs one controller. O_T_P_star: the probe's pose relative to the object that it must keep
/// (the desired features are those seen there); the probe starts there and M(0) = I.
/// Throws core::InputError when the options are out of range, a plane misses the object at
/// O_T_P_star, or the motion ends before the run.
[[nodiscard]] TrackResult track(slicing::PlaneSlicer& slicer, const core::Pose& O_T_P_star, const Motion& motion,
                                Controller controller, const TrackOptions& options);

/// The pose error of T_est against T_true with the turn about `axis` (object frame) that brings
/// them closest in rotation factored out, in closed form.
[[nodiscard]] core::PoseError pose_error_modulo_turn(const core::Pose& T_est, const core::Pose& T_true,
                                                     const servo::RevolutionAxis& axis);

}  // namespace usvs::tracking
