#pragma once
/// The ICP baseline: contour points seen by the probe, registered to the preoperative mesh with
/// PCL 1.13's ICP (point-to-point or point-to-plane). PCL stays behind the pimpl, in
/// src/registration/icp.cpp. The result maps probe coordinates into the mesh frame, like a
/// probe pose (conventions.md): x_O = T x_P.
#include <Eigen/Core>
#include <cstddef>
#include <memory>
#include <vector>

#include "usvs/core/mesh.hpp"
#include "usvs/core/pose.hpp"

namespace usvs::registration {

struct IcpOptions {
  /// false: pcl::IterativeClosestPoint (TransformationEstimationSVD). true:
  /// pcl::IterativeClosestPointWithNormals (TransformationEstimationPointToPlaneLLS, which uses
  /// the target's normals only; the source points get zero normals). Transforms in double,
  /// points in float (PCL's clouds).
  bool point_to_plane = false;
  /// Pairs farther apart than this are dropped in every iteration (PCL
  /// setMaxCorrespondenceDistance).
  double max_correspondence_mm = 10;
  int max_iterations = 100;
  /// PCL setTransformationEpsilon: stop when one iteration's increment has squared translation
  /// <= this (mm^2) and cos(rotation angle) >= 1 - this.
  double transformation_epsilon = 1e-10;
  /// PCL setEuclideanFitnessEpsilon: stop when the mean squared pair distance changes by less
  /// than this fraction of its previous value (PCL also stops on an absolute change < 1e-12 mm^2).
  double fitness_epsilon = 1e-12;
  /// false: PCL's own ICP class, one kd-tree query per source point (each opens an OpenMP
  /// region inside FLANN). true: the same loop, with the same estimators, distance rejection
  /// and stopping rules, but all nearest neighbours of an iteration in one FLANN call.
  bool batched_queries = false;
};

/// Why the iterations stopped.
enum class IcpStop {
  transform,                ///< the increment fell below transformation_epsilon
  mse,                      ///< the mean squared pair distance stopped changing
  max_iterations,           ///< max_iterations reached first (not converged)
  too_few_correspondences,  ///< fewer than 3 pairs within max_correspondence_mm (not converged)
  numerical_failure,        ///< a degenerate system gave a non-finite transform (not converged)
};
[[nodiscard]] const char* stop_name(IcpStop stop);  ///< "transform", "mse", ...

struct IcpResult {
  core::Pose T = core::Pose::Identity();  ///< probe -> mesh frame; `init` if no iteration ran
  bool converged = false;                 ///< stop is transform or mse
  IcpStop stop = IcpStop::max_iterations;
  int iterations = 0;
  /// Mean squared distance (mm^2) from every source point, mapped by T, to its nearest target
  /// point, with no distance cut-off (PCL getFitnessScore()); NaN on numerical_failure.
  double fitness = 0;
  int correspondences = 0;  ///< pairs kept in the last iteration
  /// The registration itself (source cloud set-up and the ICP iterations); not the fitness.
  double time_ms = 0;
};

/// Per-mesh preparation, done once: points sampled on the mesh with their face normals, and
/// the kd-trees over them (PCL's, and an identical one for batched queries), shared by every
/// registration against this mesh. The samples are stored relative to the mesh's bounding-box
/// centre, to keep float coordinates small.
class IcpTarget {
 public:
  /// Samples the surface uniformly by area, about one point per spacing_mm^2 (each face gets
  /// floor(area / spacing^2 + u) points, u uniform in [0, 1), from a fixed seed, so the samples
  /// are the same on every run). Throws std::invalid_argument for a mesh without area, a
  /// face index out of range, or a spacing that is not positive or would give more than 2e7
  /// points.
  IcpTarget(const core::TriMesh& mesh, double spacing_mm);
  IcpTarget(IcpTarget&&) noexcept;
  IcpTarget& operator=(IcpTarget&&) noexcept;
  IcpTarget(const IcpTarget&) = delete;
  IcpTarget& operator=(const IcpTarget&) = delete;
  ~IcpTarget();

  [[nodiscard]] double prepare_ms() const;  ///< sampling + kd-tree build
  [[nodiscard]] std::size_t size() const;   ///< number of sampled target points

  /// Registers contour points given in the (intraoperative) probe frame, starting from the
  /// probe pose `init` in the mesh frame. Throws std::invalid_argument for fewer than 3 points,
  /// a non-finite point or pose, or options out of range (max_iterations < 1,
  /// max_correspondence_mm <= 0, negative epsilons). Does not modify the target.
  [[nodiscard]] IcpResult register_points(const std::vector<Eigen::Vector3d>& source_in_probe,
                                          const core::Pose& init, const IcpOptions& options) const;

 private:
  struct Impl;
  std::unique_ptr<const Impl> impl_;
};

}  // namespace usvs::registration
