#pragma once
/// The virtual probe: its image planes (conventions.md), what it sees at a pose, and the
/// feature vector s with its interaction matrices (paper eq. 5, 9, 10; reference [8] eq. 4).
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"
#include "usvs/features/features.hpp"
#include "usvs/features/field_of_view.hpp"
#include "usvs/features/interaction.hpp"
#include "usvs/slicing/plane_slicer.hpp"

namespace usvs::features {

/// multi: US0, US1, US2, s = (xg0, yg0, xg1, alpha1, alpha2, alpha0).
/// single: US0 only, s = (xg, yg, alpha, sqrt(a), phi1, phi2).
enum class ProbeKind { multi, single };

[[nodiscard]] int num_planes(ProbeKind kind);
[[nodiscard]] const char* plane_name(int i);  ///< "US0", "US1", "US2"
/// P_T_i: plane i's frame in the probe frame (US1 = US0 turned -90 deg about y0, US2 = +90
/// deg about x0; all through the probe origin).
[[nodiscard]] core::Pose probe_T_plane(int i);

struct PlaneView {
  core::Section section;  ///< the whole section of the plane (not clipped)
  FieldOfView fov;        ///< what the plane images
  /// section ∩ fov, when fov is not none; moments, features and interaction are those of the
  /// region (of the whole section when nothing was cut off: region.clipped false).
  ClippedSection region;
  moments::Moments moments;
  PlaneFeatures features;
  PlaneInteraction interaction;  ///< rows in this plane's own frame
  /// The object covers the whole field of view: no object edge, no information (zero rows).
  [[nodiscard]] bool whole_image() const { return region.clipped && region.whole_image(); }
};

struct View {
  ProbeKind kind = ProbeKind::multi;
  std::vector<PlaneView> planes;
  int missing = -1;  ///< the first plane whose section is empty (the plane misses the object), or -1
  int whole_image = -1;  ///< the first plane whose field of view lies inside the object, or -1
};

/// Slices the mesh with the probe's planes at O_T_P and computes moments, features and
/// (when `interaction`) the interaction rows. `view` is reused between calls. With a field of
/// view, each plane's section is clipped by it first (docs/field-of-view.md); a plane whose
/// region is empty counts as missing.
void observe(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& O_T_P, View& view,
             bool interaction = true, const ProbeFov& fov = {});
/// The same from sections already in the planes' frames (e.g. contours segmented from images).
void observe_sections(ProbeKind kind, std::vector<core::Section> sections, View& view, const ProbeFov& fov = {});

/// Points along the object's edges that each plane sees, about spacing_mm apart, in the probe
/// frame (plane i's (x, y) mapped by probe_T_plane(i)): the contour inside the field of view,
/// never the image border (the whole section without a field of view). ICP's data.
[[nodiscard]] std::vector<Eigen::Vector3d> edge_points_in_probe(const View& view, double spacing_mm);

/// One feature of one plane.
enum class Feature { xg, yg, alpha, sqrt_a, phi1, phi2 };
struct FeatureRef {
  int plane;
  Feature feature;
};
using FeatureSet = std::vector<FeatureRef>;

/// The paper's features: multi s = (xg0, yg0, xg1, alpha1, alpha2, alpha0) (eq. 5);
/// single s = (xg, yg, alpha, sqrt(a), phi1, phi2) (reference [8]).
[[nodiscard]] FeatureSet paper_features(ProbeKind kind);
/// A redundant set for the multi-plane probe: the paper's six, then the centroid coordinates
/// they leave out (yg1, xg2, yg2) and sqrt(a) of each plane. Twelve features, all in mm or
/// rad, all defined for any section; used with a least-squares pseudo-inverse.
[[nodiscard]] FeatureSet extended_features();
[[nodiscard]] std::string feature_name(const FeatureRef& f);  ///< e.g. "xg0", "alpha1", "sqrt_a2"

[[nodiscard]] Eigen::VectorXd feature_vector(const View& view, const FeatureSet& set);
/// s - s_star with the angle components folded into (-pi/2, pi/2].
[[nodiscard]] Eigen::VectorXd feature_error(const FeatureSet& set, const Eigen::VectorXd& s, const Eigen::VectorXd& s_star);

/// Full matrix (eq. 9 / eq. 4): each feature's row in its own plane times that plane's twist
/// transform, out-of-plane columns from the mesh normals. One row per feature, six columns.
[[nodiscard]] Eigen::MatrixXd interaction_full(const View& view, const FeatureSet& set);
/// Simplified matrix (eq. 10 idea): each plane's own out-of-plane entries set to zero before
/// the twist transform. Singular for features invariant to in-plane motion (sqrt(a), phi).
[[nodiscard]] Eigen::MatrixXd interaction_simplified(const View& view, const FeatureSet& set);

}  // namespace usvs::features
