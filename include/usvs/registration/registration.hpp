#pragma once
/// Registration by virtual visual servoing (paper section IV): a virtual probe in the
/// preoperative data is servoed until its sections match the intraoperative ones; its final
/// pose is T_reg. Plus what is needed to judge the result honestly.
#include <optional>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace usvs::registration {

/// The desired view from intraoperative sections (one per probe plane, in the planes' frames).
[[nodiscard]] servo::Desired desired_from_sections(features::ProbeKind kind, std::vector<core::Section> sections);

/// Runs the multi-plane virtual visual servoing on the preoperative mesh from `init`.
struct RegistrationResult {
  servo::ServoResult servo;
  double time_ms = 0;  ///< the servo loop alone
};
[[nodiscard]] RegistrationResult register_vvs(slicing::PlaneSlicer& preop, const servo::Desired& intraop, const core::Pose& init,
                                              const servo::ServoOptions& options);

/// Points along the sections' contours, about spacing_mm apart, in the probe frame
/// (plane i's (x, y) mapped by probe_T_plane(i)): the data ICP registers.
[[nodiscard]] std::vector<Eigen::Vector3d> contour_points_in_probe(const std::vector<core::Section>& sections, double spacing_mm);

/// A body of revolution: the axis (through `centre`, unit `axis`) of a mesh whose second
/// moments of volume have two principal values within rel_tol; nullopt otherwise.
using Axis = servo::RevolutionAxis;
[[nodiscard]] std::optional<Axis> revolution_axis(const core::TriMesh& mesh, double rel_tol = 0.02);

/// The pose error with the unobservable roll about `axis` (object frame) factored out: the
/// smallest rotation error of T_est against S(theta) T_true over turns S(theta) of the object
/// about its axis, which leave every section unchanged. `roll_deg` receives that theta.
[[nodiscard]] core::PoseError pose_error_modulo_roll(const core::Pose& T_est, const core::Pose& T_true, const Axis& axis,
                                                     double* roll_deg = nullptr);

}  // namespace usvs::registration
