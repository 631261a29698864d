#pragma once
/// The visual servoing loop: drive a virtual probe on a mesh until its features match the
/// desired ones (paper section II-III), with an honest account of how it ended.
#include <optional>
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/slicing/plane_slicer.hpp"

namespace usvs::servo {

enum class MatrixKind { full, simplified };
/// paper: the six features of eq. 5 (or reference [8]'s for one plane), exactly the paper's law.
/// extended: first the twelve of features::extended_features() (least squares), which have
/// fewer false matches, then the paper's six from where that ended, to match them exactly.
enum class FeatureChoice { paper, extended };

enum class Status {
  converged,       ///< features matched and the invariants the law did not use agree too
  feature_alias,   ///< features matched but the unused invariants disagree: a wrong pose
  unobservable,    ///< features and invariants matched, but a motion leaves them unchanged
                   ///< (a body of revolution's roll): the pose is known only up to that motion
  max_iterations,  ///< ran out of iterations
  stagnated,       ///< the error stopped decreasing
  lost_section,    ///< a plane no longer cuts the object
  singular_matrix  ///< the interaction matrix lost rank
};
[[nodiscard]] const char* to_string(Status s);

/// What the probe should see: features and the invariants used to check a match.
struct Desired {
  features::View view;
};
/// The desired view from the mesh itself at a pose (the paper's simulation).
/// With a field of view, the goal's sections are clipped by it (docs/field-of-view.md).
[[nodiscard]] Desired desired_from_pose(slicing::PlaneSlicer& slicer, features::ProbeKind kind, const core::Pose& goal,
                                        const features::ProbeFov& fov = {});

/// The axis of a body of revolution, in the object frame: turning the object about it leaves
/// every section unchanged.
struct RevolutionAxis {
  Eigen::Vector3d centre, direction;
};

/// An orthonormal basis (6 x 5) of the probe twists orthogonal to its roll about the object's
/// axis of revolution at O_T_P: rotation a about the line through c, both in the probe frame,
/// is the twist (c x a, a).
[[nodiscard]] Eigen::MatrixXd complement_of_roll(const core::Pose& O_T_P, const RevolutionAxis& axis);

struct ServoOptions {
  features::ProbeKind probe = features::ProbeKind::multi;
  MatrixKind matrix = MatrixKind::full;
  FeatureChoice features = FeatureChoice::paper;
  double gain = 1.0;          ///< lambda; one iteration is a step of dt = 1
  int max_iterations = 500;  ///< per attempt
  double tolerance = 1e-9;    ///< converged when |s - s*| (mm and rad mixed, as in s) is below,
  double step_tolerance = 1e-10;  ///< or when a step moves less than this times the mesh size,
  /// or when the error stopped decreasing below this (features from images, which no pose
  /// matches exactly; 0 for exact data)
  double residual_tolerance = 0;
  double max_step_mm = 0;     ///< step limit; 0: a tenth of the mesh's bounding-box diagonal
  double max_step_deg = 15;
  /// Damping of the pseudo-inverse (control_law), relative to the largest singular value:
  /// small, so that poorly observable motions (condition numbers of 1e3-4e3 occur on the four
  /// spheres) still reach the goal (1e-3 and 1e-4 stalled some of them).
  double damping = 1e-6;
  /// At the end, a singular value below this times the largest (units made consistent) names an unobservable motion.
  double observability = 1e-3;
  int stagnation_window = 60; ///< stagnated when the best error did not halve over this many iterations
  /// Invariant check at a feature match (see InvariantCheck): the largest deviation allowed.
  double invariant_tolerance = 1e-6;
  /// When an attempt does not converge, retry from starts moved at random about T0: restart
  /// k of n by up to k/n of restart_mm and restart_deg on each axis. The best attempt is kept.
  int restarts = 0;
  double restart_mm = 10;
  double restart_deg = 60;
  /// Restarts from the best of this many poses drawn about T0 within search_mm and search_deg
  /// (ranked by the extended features' error) instead of the random sequence above; 0: none.
  int search_samples = 0;
  double search_mm = 25;
  double search_deg = 90;
  /// A known axis of revolution: the probe's roll about it is not driven (the twist is kept
  /// orthogonal to it), so the loop converges on the five motions the features can see; the
  /// result names the roll as unobservable, and a match is `unobservable`, never `converged`
  /// (the pose is known up to the roll).
  std::optional<RevolutionAxis> symmetry;
  bool keep_history = true;
  /// Each plane's field of view: every observation is clipped by it (docs/field-of-view.md).
  features::ProbeFov fov{};
};

/// The features a match ends on: the extended set for FeatureChoice::extended through a field
/// of view (kept to the end there), else the paper's six (servo_loop.cpp, attempt).
[[nodiscard]] features::FeatureSet final_features(const ServoOptions& opt);

/// One iteration, always with the paper's features (whatever the law used).
struct Iteration {
  int k = 0;
  int phase = 0;  ///< 0: the first feature set; 1: the paper's six after the extended set
  Eigen::VectorXd s, error;
  double error_norm = 0;
  core::Pose pose;
};

/// One quantity the control law did not use, compared at the end. For each plane: the area
/// (deviation relative to the desired area); the rotation invariants of order 2 and 3 in
/// Lipschitz form, dimensionless, compared absolutely: "polar" (mu20 + mu02) / a^2 and
/// "anisotropy" sqrt((mu20 - mu02)^2 + 4 mu11^2) / a^2 (phi1 is their ratio, ill-conditioned
/// near a circle), "skew" sqrt((mu30 + mu12)^2 + (mu21 + mu03)^2) / a^(5/2) and "skew_b"
/// sqrt((mu30 - 3mu12)^2 + (3mu21 - mu03)^2) / a^(5/2) (phi2 is their squared ratio); the
/// centroid coordinates the law did not use (deviation relative to sqrt(a)).
struct InvariantCheck {
  std::string name;  ///< e.g. "area1", "anisotropy2", "yg1"
  double value = 0, desired = 0, deviation = 0;
};

struct ServoResult {
  Status status = Status::max_iterations;
  int iterations = 0;        ///< over all attempts
  int restarts = 0;          ///< which attempt this is (0: from T0)
  double feature_error = 0;  ///< |s - s*| at the end, over the features the law used
  core::Pose pose;           ///< the final pose
  std::vector<Iteration> history;  ///< of the attempt kept
  std::vector<InvariantCheck> invariants;  ///< sorted by deviation, largest first
  Eigen::VectorXd singular_values;         ///< of the full matrix of all the features used, at the final pose (5 with a symmetry: the roll left out)
  double condition_number = 0;
  std::string unobservable;  ///< the motion with a near-zero singular value, if any
  double ms_per_iteration = 0;
  [[nodiscard]] bool success() const { return status == Status::converged; }
};

/// Runs the loop from T0 on the mesh behind `slicer`.
[[nodiscard]] ServoResult servo(slicing::PlaneSlicer& slicer, const core::Pose& T0, const Desired& desired,
                                const ServoOptions& options);

/// Describes the motion along the right singular vector of the smallest singular value,
/// e.g. "rotation about (0.00, 0.99, 0.10) in the probe frame".
[[nodiscard]] std::string describe_motion(const core::Vector6d& twist);

}  // namespace usvs::servo
