#pragma once
/// How well two sets of sections agree, plane by plane: the intraoperative contours against
/// the virtual probe's at the registered pose (docs/registration.md, "The fit measure").
#include <array>
#include <vector>

#include "usvs/core/contour.hpp"

namespace usvs::registration {

/// One plane. Distances are symmetric point-to-segment distances (mm): every vertex of
/// either contour set, and points every `sample_mm` along its segments, to the nearest
/// segment of the other set. Dice is 2 |A ∩ B| / (|A| + |B|) of the two regions (outer loops
/// minus holes), with exact polygon areas (Boost.Geometry's intersection).
struct PlaneFit {
  double mean_mm = 0, p95_mm = 0, max_mm = 0;
  double dice = 0;
  double area_intraop_mm2 = 0, area_preop_mm2 = 0, area_common_mm2 = 0;
};

/// The tolerance, tied to the pixel size p: every plane within p95 <= k_p95 * p (at least
/// min_p95_mm) and Dice >= min_dice. Exact data (a sliced mesh) has p = 0: p95 <= min_p95_mm.
struct FitTolerance {
  double k_p95 = 4;
  double min_p95_mm = 1.0;
  double min_dice = 0.9;
  /// And the pose uncertainty that the mismatch implies within these (registration.hpp,
  /// pose_uncertainty: a worst case, several times the errors seen; docs/registration.md).
  double max_uncertainty_mm = 2;
  double max_uncertainty_deg = 3;
};

struct Fit {
  std::array<PlaneFit, 3> planes{};
  bool measured = false;
  bool gated = false;       ///< the tolerance applied
  bool within = true;       ///< every plane within the tolerance (true when not gated)
  double p95_tolerance_mm = 0;
  double min_dice = 0;
  /// Gated fits: how far the pose may be from T_reg given the planes' mean contour distances.
  double uncertainty_mm = 0, uncertainty_deg = 0;
  double max_uncertainty_mm = 0, max_uncertainty_deg = 0;  ///< the tolerance on them
  [[nodiscard]] double worst_p95_mm() const;
  [[nodiscard]] double worst_dice() const;
};

/// The fit of one plane. Empty sections give distances of +inf and Dice 0 (one empty) or 1
/// (both empty).
[[nodiscard]] PlaneFit plane_fit(const core::Section& intraop, const core::Section& preop, double sample_mm = 0.1);

/// All planes; `pixel_mm` >= 0 gates the result with `tol` (0 for exact data), a negative
/// value does not.
[[nodiscard]] Fit fit_sections(const std::vector<core::Section>& intraop, const std::vector<core::Section>& preop,
                               double pixel_mm, const FitTolerance& tol);

}  // namespace usvs::registration
