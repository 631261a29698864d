#pragma once
/// Exact sections of a closed triangle mesh by planes at any pose.
#include <cstdint>
#include <memory>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"

namespace usvs::slicing {

/// Built once per mesh (face adjacency and a bounding-volume hierarchy over the faces), then
/// cuts it with any plane. The hierarchy finds every face the plane crosses, so no loop is
/// missed; each loop is then walked along face adjacency, so neighbouring segments share
/// their endpoints exactly. Loops come in the plane's 2-D coordinates, outer loops
/// counter-clockwise and holes clockwise (from the outward face normals), each segment with
/// its face normal in the plane frame. A vertex exactly on the plane counts as above it.
///
/// Copies share the (immutable) hierarchy and have their own scratch space, so one copy
/// per thread slices concurrently.
class PlaneSlicer {
 public:
  /// The mesh must be closed, manifold and consistently oriented (io::check_mesh); throws
  /// std::invalid_argument otherwise.
  explicit PlaneSlicer(const core::TriMesh& mesh);
  PlaneSlicer(const PlaneSlicer& other);
  PlaneSlicer& operator=(const PlaneSlicer& other);
  PlaneSlicer(PlaneSlicer&&) noexcept;
  PlaneSlicer& operator=(PlaneSlicer&&) noexcept;
  ~PlaneSlicer();

  /// Cuts with the plane z = 0 of the frame O_T_plane (plane coordinates -> object). The
  /// result replaces `out` (its storage is reused); empty when the plane misses the mesh.
  ///
  /// With a `slot` (>= 0; e.g. the probe plane's index): when the plane moved little since the
  /// slot's last slice (less than the margin, a thousandth of the bounding-box diagonal), the
  /// faces within the margin of it are remembered, and the following slices in
  /// that slot whose plane lies within the margin of the remembered one everywhere over the
  /// mesh's bounding sphere test only those faces instead of descending the hierarchy: every
  /// face such a plane crosses is among them, so the section is the same. This is the servo
  /// case near convergence, or with a small gain, where the planes move little per iteration.
  void slice(const core::Pose& O_T_plane, core::Section& out, int slot = -1);
  [[nodiscard]] core::Section slice(const core::Pose& O_T_plane);

  [[nodiscard]] std::size_t num_faces() const;
  [[nodiscard]] double bbox_diagonal() const;

 private:
  struct Data;
  std::shared_ptr<const Data> data_;
  std::vector<std::uint32_t> stamp_;  // per face: last slice that visited it
  std::uint32_t generation_ = 0;
  struct Near {  // a slot's planes (unit normal ez, offset ez_o): the faces near `ref`, the last one
    Eigen::Vector3d ref_ez = Eigen::Vector3d::Zero(), last_ez = Eigen::Vector3d::Zero();
    double ref_o = 0, last_o = 0;
    bool valid = false;
    std::vector<int> faces;
  };
  std::vector<Near> near_;
};

}  // namespace usvs::slicing
