#pragma once
/// Registration by virtual visual servoing (paper section IV), or by ICP on the same data: a
/// virtual probe in the preoperative data is moved until what it sees matches the
/// intraoperative images; its final pose is T_reg = preop_T_probe. Plus what is needed to
/// judge the result honestly (docs/registration.md).
///
/// The front door: describe the preoperative side (`Preop`) and build a `Registration` once
/// (slicer, ICP target, symmetry axis); describe what the intraoperative probe sees
/// (`Intraop`) and call `run(intraop, init, settings)` with any method (`preset(name)`); one
/// `Result` for every method, one status policy (`Status`).
#include <array>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"
#include "usvs/core/volume.hpp"
#include "usvs/features/field_of_view.hpp"
#include "usvs/imaging/probe_images.hpp"
#include "usvs/registration/fit.hpp"
#include "usvs/registration/icp.hpp"
#include "usvs/segmentation/mesh_pieces.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace usvs::registration {

// ---------------------------------------------------------------------------------------------
// Building blocks (used by the front door; usable alone).

/// The desired view from intraoperative sections (one per probe plane, in the planes' frames).
/// With a field of view, each section is clipped by its plane's (docs/field-of-view.md).
[[nodiscard]] servo::Desired desired_from_sections(features::ProbeKind kind, std::vector<core::Section> sections,
                                                   const features::ProbeFov& fov = {});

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

/// The turn S(theta) of the object about `axis` by theta (degrees): S maps object points to
/// object points, and the probe poses S * T and T see the same sections of a body of revolution.
[[nodiscard]] core::Pose turn_about(const Axis& axis, double theta_deg);

/// How far the pose may be from T_reg given a contour mismatch: the largest change of the pose
/// that matches the features `set` when plane i's intraoperative contours move along their
/// normals by any displacement field of RMS sigma_mm[i] along the contour, to first order
/// (L^+ J d: L the interaction matrix at T_reg, J the features' derivative by each contour
/// vertex's normal displacement, central differences), the planes combined in quadrature.
/// With `symmetry` the roll about the axis is left out (it is unobservable, reported apart).
/// docs/registration.md, "The fit measure".
struct PoseUncertainty {
  double t_mm = 0, r_deg = 0;
};
[[nodiscard]] PoseUncertainty pose_uncertainty(const features::View& at_T_reg, const core::Pose& T_reg,
                                               const std::vector<core::Section>& intraop, const std::array<double, 3>& sigma_mm,
                                               const features::FeatureSet& set, const features::ProbeFov& fov = {},
                                               const std::optional<Axis>& symmetry = {});

// ---------------------------------------------------------------------------------------------
// The front door.

/// Progress messages (stage names, sizes); may be empty.
using Progress = std::function<void(const std::string&)>;

/// A volume to segment into the preoperative surface (CGAL Mesh_3, as `usvs mesh`).
struct PreopVolume {
  core::Volume volume;         ///< physical coordinates (mm): the preoperative frame
  double iso = 0;              ///< the object: trilinear value above iso (below: under it)
  bool below = false;
  double facet_size_mm = 0;    ///< 0: segmentation::default_facet_size(volume)
  /// Or, instead of iso: the voxels equal to this label (a labelled image).
  std::optional<double> label;
  /// Which of the mesh's pieces are the object (default as `usvs mesh`: docs/cli.md).
  segmentation::KeepPieces pieces{};
};

/// The preoperative side: a surface mesh in the preoperative frame (mm), or a volume to
/// segment into one.
struct Preop {
  core::TriMesh mesh;                  ///< used when `volume` is empty
  std::optional<PreopVolume> volume;
};

/// What the intraoperative probe sees, as one of (in this order of precedence):
///  - `sections`: three sections already in the planes' frames (US0, US1, US2);
///  - `images`: three grey images (US0, US1, US2) with their spacing and origin, segmented
///    with `segment`;
///  - `volume`: an intraoperative volume sampled at `intraop_T_probe` (`geometry`), segmented
///    with `segment`;
///  - `mesh`: an intraoperative mesh sliced exactly at `intraop_T_probe` (ideal data).
/// The intraoperative frame is that of `volume` or `mesh`; the result never depends on it
/// (only on what the planes see), it serves the centroid check (evaluate_without_truth).
struct Intraop {
  std::vector<core::Section> sections;
  std::vector<imaging::PlaneImage> images;
  std::optional<core::Volume> volume;
  std::optional<core::TriMesh> mesh;
  std::optional<core::Pose> intraop_T_probe;
  imaging::SliceGeometry geometry;   ///< volume: the sampled images
  imaging::SegmentOptions segment;   ///< images and volume
  /// Volume: the value beyond it; NaN: its darkest (brightest with segment.below).
  double background = std::numeric_limits<double>::quiet_NaN();
  /// What each plane images (docs/field-of-view.md): images are segmented inside it only (the
  /// image border is not an object edge), and the virtual probe sees through the same one.
  features::ProbeFov fov{};
};

/// The intraoperative sections with what their segmentation dropped (per plane).
struct Acquired {
  std::vector<core::Section> sections;          ///< US0, US1, US2 (planes' frames)
  std::array<imaging::Dropped, 3> dropped{};    ///< pieces left out by segment.pieces
  bool exact = false;                           ///< sliced from a mesh (no segmentation)
  double pixel_mm = 0;                          ///< the images' coarsest pixel (0 for exact data)
  features::ProbeFov fov{};                     ///< each plane's field of view (sections clipped by it)
  double ms = 0;
};
/// Samples, segments or slices the intraoperative data (Intraop's order). InputError when a
/// plane shows no object or the description is incomplete.
[[nodiscard]] Acquired acquire(const Intraop& intraop);

enum class Method { vvs, icp, icp_plane };

/// How to register. `Settings{}` is the recommended method (preset "vvs-full").
struct Settings {
  Method method = Method::vvs;
  /// VVS: the servo loop's options; Settings{} holds the recommended ones (extended features,
  /// full matrix, 64 restarts from a search of 1000 poses about the start).
  servo::ServoOptions servo = recommended_servo();
  /// VVS: invariant and residual tolerances at a feature match; nullopt: by the kind of data
  /// (default_tolerances).
  std::optional<double> invariant_tolerance, residual_tolerance;
  /// VVS: look for an axis of revolution of the preoperative object, leave its roll alone
  /// and report it unobservable.
  bool detect_symmetry = true;
  /// ICP: PCL's options; max_correspondence_mm <= 0: the preoperative mesh's diagonal (clean
  /// data, every pair counts).
  IcpOptions icp = recommended_icp();
  double icp_contour_spacing_mm = 0.5;  ///< intraoperative contour points
  double icp_target_spacing_mm = 0.5;   ///< points sampled on the preoperative mesh
  /// The fit measure's tolerance on image data (FitTolerance).
  FitTolerance fit;

  [[nodiscard]] static servo::ServoOptions recommended_servo();
  [[nodiscard]] static IcpOptions recommended_icp();
};

/// The named methods, each a Settings:
///  "vvs-full" (= Settings{}), "vvs-paper" (the paper's law exactly: its six features, full
///  matrix, one start), "vvs-simplified" (the six features with eq. 10's matrix, restarts as
///  vvs-full), "single" (one plane, reference [8]'s features, one start), "icp" (PCL
///  point-to-point), "icp-plane" (PCL point-to-plane). "vvs" is "vvs-full".
/// Throws core::InputError naming the known ones for any other name.
[[nodiscard]] Settings preset(std::string_view name);
[[nodiscard]] std::vector<std::string> preset_names();

/// Changes to a preset, each applied only where given: the flags of `usvs register`
/// (docs/cli.md), whose names the error messages use.
struct SettingsChanges {
  std::optional<std::string> matrix;    ///< VVS: "full" or "simplified"; also sets the features
                                        ///< to match ("extended", "paper") unless they are given
  std::optional<std::string> features;  ///< VVS: "paper" or "extended"
  std::optional<int> max_iterations;    ///< VVS (per attempt) and ICP
  std::optional<double> gain;           ///< VVS: lambda of eq. 1
  std::optional<int> restarts, search_samples;                        ///< VVS
  std::optional<double> search_mm, search_deg, restart_mm, restart_deg;  ///< VVS
  std::optional<double> invariant_tolerance, residual_tolerance;      ///< VVS
};
/// preset(method) with `changes` applied. InputError for an unknown method or value, a
/// negative count or range, a gain <= 0, extended features with the simplified matrix, or
/// fewer than one ICP iteration.
[[nodiscard]] Settings settings_for(std::string_view method, const SettingsChanges& changes);

/// One status for every method and entry point (docs/cli.md).
enum class Status {
  converged,        ///< the pose is right as far as the data can tell: features, invariants and fit agree
  unobservable,     ///< all that the data show matches, but a motion leaves them unchanged (a body of
                    ///< revolution's roll): the pose is known up to that motion (`unobservable`)
  poor_fit,         ///< the features matched, but the contours do not (FitTolerance): a wrong pose or
                    ///< data that disagree (a piece one side lacks)
  feature_alias,    ///< the features matched but the invariants the law did not use disagree
  max_iterations,
  stagnated,
  lost_section,
  singular_matrix,
  not_converged     ///< ICP: stopped without meeting its convergence criteria
};
[[nodiscard]] const char* to_string(Status s);
/// Exit status of the command line for a result: 0 for converged, 1 for every other.
[[nodiscard]] inline bool success(Status s) { return s == Status::converged; }

/// Tolerances at a feature match by the kind of data: exact sections (an intraoperative mesh)
/// match to round-off; features from images never match exactly.
struct Tolerances {
  double invariant = 0, residual = 0;
};
[[nodiscard]] Tolerances default_tolerances(bool exact_data, bool body_of_revolution);

struct Timings {
  double prepare_ms = 0;   ///< the per-mesh preparation this method needed (slicer or ICP target)
  double register_ms = 0;  ///< the registration itself (servo loop or ICP iterations)
  double fit_ms = 0;       ///< the fit measure
};

struct Result {
  Method method = Method::vvs;
  Status status = Status::max_iterations;
  core::Pose preop_T_probe = core::Pose::Identity();  ///< T_reg: the probe in the preoperative frame
  int iterations = 0;
  int restarts = 0;                 ///< VVS: the attempt kept (0: from the start)
  double feature_error = 0;         ///< VVS: |s - s*| at the end (features the law used)
  double ms_per_iteration = 0;      ///< VVS
  double fitness_mm2 = 0;           ///< ICP: PCL's fitness (mean squared distance)
  std::size_t contour_points = 0;   ///< ICP: intraoperative points registered
  Eigen::VectorXd singular_values;  ///< VVS: of the full matrix at the end (5 with a symmetry)
  double condition_number = 0;
  std::string unobservable;         ///< the motion the features cannot see, if any
  std::vector<servo::InvariantCheck> invariants;  ///< VVS: largest deviation first
  /// VVS, a body of revolution: the axis, and the turn about it (deg) applied to the servo's
  /// poses so that T_reg keeps the initial pose's roll (the data cannot tell it).
  std::optional<Axis> axis;
  double roll_put_back_deg = 0;
  /// The iterations (VVS), their poses with that same turn applied: the last is T_reg.
  std::vector<servo::Iteration> history;
  /// The first plane that missed the object at the initial pose (then the search about the
  /// start ran instead of a first attempt from it), or -1.
  int start_missed = -1;
  Fit fit;                           ///< intraoperative against virtual sections at T_reg
  std::vector<core::Section> preop_sections;  ///< the virtual probe's sections at T_reg
  std::vector<core::Section> start_sections;  ///< and at the initial pose
  Acquired intraop;                  ///< what the registration matched
  Timings timings;
  [[nodiscard]] bool converged() const { return status == Status::converged; }
};

/// The preoperative side, prepared once: the surface, the slicer's hierarchy, the symmetry
/// axis; the ICP target on first use. A copy shares the hierarchy and has its own scratch
/// (one per thread); the ICP target is built again on first use.
class Registration {
 public:
  explicit Registration(const Preop& preop, const Progress& progress = {});
  Registration(const Registration& other);
  Registration& operator=(const Registration&) = delete;
  Registration(Registration&&) noexcept;
  ~Registration();

  [[nodiscard]] const core::TriMesh& mesh() const;
  [[nodiscard]] const std::optional<Axis>& symmetry_axis() const;
  [[nodiscard]] double mesh_ms() const;     ///< segmenting the preoperative volume (0 for a mesh)
  [[nodiscard]] double prepare_ms() const;  ///< the slicer's hierarchy
  /// A segmented volume: the pieces found and those dropped by PreopVolume::pieces.
  [[nodiscard]] const segmentation::PiecesReport& preop_pieces() const;
  [[nodiscard]] slicing::PlaneSlicer& slicer();

  /// Registers from `init` (preop_T_probe at the start): `intraop` acquired first.
  [[nodiscard]] Result run(const Intraop& intraop, const core::Pose& init, const Settings& settings = {});
  [[nodiscard]] Result run(const Acquired& intraop, const core::Pose& init, const Settings& settings = {});

  /// The virtual probe's view at a pose (features::observe on the preoperative mesh).
  [[nodiscard]] features::View view_at(const core::Pose& preop_T_probe, bool interaction = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------------------------
// Evaluation.

/// Against a known truth (the true probe pose in the preoperative frame).
struct Evaluation {
  core::PoseError initial, final;
  /// A body of revolution: the final error with the unobservable roll factored out.
  std::optional<core::PoseError> final_modulo_roll;
  double roll_deg = 0;  ///< the roll factored out
};
[[nodiscard]] Evaluation evaluate(const Result& r, const core::Pose& init, const core::Pose& truth);

/// The paper's check without a truth: both probes (the real one at intraop_T_probe, the
/// virtual one at T_reg) move together along their z by 0, 1, ... `length_mm`, and the US0
/// section centroids are compared, until either leaves its object. Needs an intraoperative
/// volume or mesh with intraop_T_probe; nullopt otherwise.
struct CentroidCheck {
  std::vector<std::pair<double, double>> along_z;  ///< (z mm, centroid distance mm)
  double max_d_mm = 0;
};
[[nodiscard]] std::optional<CentroidCheck> centroid_check(Registration& preop, const Intraop& intraop,
                                                          const core::Pose& preop_T_probe, double length_mm = 20,
                                                          double step_mm = 1);

}  // namespace usvs::registration
