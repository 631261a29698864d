#pragma once
/// A scalar volume in physical coordinates (mm): voxel (i, j, k) sits at
/// origin + direction * (spacing .* (i, j, k)), with i running fastest in `data`.
#include <Eigen/Core>
#include <vector>

namespace usvs::core {

struct Volume {
  Eigen::Vector3i size = Eigen::Vector3i::Zero();      ///< voxels along i, j, k
  Eigen::Vector3d spacing = Eigen::Vector3d::Ones();   ///< mm
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();    ///< mm, the centre of voxel (0, 0, 0)
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();  ///< columns: the i, j, k axes (unit)
  std::vector<float> data;

  [[nodiscard]] std::size_t index(int i, int j, int k) const {
    return std::size_t(i) + std::size_t(size.x()) * (std::size_t(j) + std::size_t(size.y()) * std::size_t(k));
  }
  [[nodiscard]] float at(int i, int j, int k) const { return data[index(i, j, k)]; }
  [[nodiscard]] float& at(int i, int j, int k) { return data[index(i, j, k)]; }
  [[nodiscard]] Eigen::Vector3d to_world(const Eigen::Vector3d& ijk) const {
    return origin + direction * spacing.cwiseProduct(ijk);
  }
  [[nodiscard]] Eigen::Vector3d to_index(const Eigen::Vector3d& world) const {
    return (direction.transpose() * (world - origin)).cwiseQuotient(spacing);
  }
  /// Trilinear interpolation at a world point; `outside` beyond the voxel centres' box.
  [[nodiscard]] double sample(const Eigen::Vector3d& world, double outside = 0.0) const;
};

}  // namespace usvs::core
