#pragma once
/// The visual servoing loop: drive a virtual probe on a mesh until its features match the
/// desired ones (paper section II-III), with an honest account of how it ended.
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/slicing/plane_slicer.hpp"

namespace usvs::servo {

enum class MatrixKind { full, simplified };
enum class FeatureChoice { paper, extended };

enum class Status {
  converged,       ///< features matched and the invariants the law did not use agree too
  feature_alias,   ///< features matched but the unused invariants disagree: a wrong pose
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
[[nodiscard]] Desired desired_from_pose(slicing::PlaneSlicer& slicer, features::ProbeKind kind, const core::Pose& goal);

struct ServoOptions {
  features::ProbeKind probe = features::ProbeKind::multi;
  MatrixKind matrix = MatrixKind::full;
  FeatureChoice features = FeatureChoice::paper;
  double gain = 1.0;          ///< lambda; one iteration is a step of dt = 1
  int max_iterations = 500;
  double tolerance = 1e-9;    ///< converged when |s - s*| (mm and rad mixed, as in s) is below
  double max_step_mm = 0;     ///< step limit; 0: a tenth of the mesh's bounding-box diagonal
  double max_step_deg = 15;
  int stagnation_window = 60; ///< stagnated when the best error did not halve over this many iterations
  /// Invariant check at a feature match: relative tolerance on the section areas, absolute on
  /// phi1 and on the unused centroid coordinates (mm, relative to sqrt(area)).
  double invariant_tolerance = 1e-4;
  bool keep_history = true;
};

struct Iteration {
  int k = 0;
  Eigen::VectorXd s, error;
  double error_norm = 0;
  core::Pose pose;
};

/// One quantity the control law did not use, compared at the end.
struct InvariantCheck {
  std::string name;  ///< e.g. "area1", "phi1_2", "yg1"
  double value = 0, desired = 0, deviation = 0;  ///< deviation in the units of the tolerance
};

struct ServoResult {
  Status status = Status::max_iterations;
  int iterations = 0;
  double feature_error = 0;  ///< |s - s*| at the end (the paper's features)
  core::Pose pose;           ///< the final pose
  std::vector<Iteration> history;
  std::vector<InvariantCheck> invariants;  ///< sorted by deviation, largest first
  Eigen::VectorXd singular_values;         ///< of the full matrix at the final pose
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
