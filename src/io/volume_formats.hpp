#pragma once
// Private to usvs_io: the volume formats that volume_io.cpp dispatches to, each in its own
// translation unit so that CGAL (INRIMAGE) and VTK (MetaImage, NIfTI) stay apart.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <Eigen/SVD>
#include <string>
#include <vector>

#include "usvs/core/errors.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::io::detail {

/// INRIMAGE .inr / .inr.gz through CGAL's ImageIO (volume_inr.cpp).
[[nodiscard]] core::Volume load_inr(const std::string& path);

/// NRRD .nrrd / .nhdr (encodings raw, gzip, ascii; detached data files) (volume_nrrd.cpp).
[[nodiscard]] core::Volume load_nrrd(const std::string& path);
/// Writes `path` directly (the caller makes it atomic): attached gzip data, LPS space.
void save_nrrd(const std::string& path, const core::Volume& v);

/// The lower-case file name, for extension tests.
[[nodiscard]] inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}
[[nodiscard]] inline bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// Checks sizes, data length and geometry of a volume just read (throws InputError naming the
/// file) and snaps its direction to an exact rotation or reflection.
inline void check_volume(core::Volume& v, const std::string& path) {
  if (v.size.minCoeff() <= 0) throw core::InputError("volume '" + path + "': empty (zero dimensions)");
  if (v.data.size() != std::size_t(v.size.x()) * std::size_t(v.size.y()) * std::size_t(v.size.z()))
    throw core::InputError("volume '" + path + "': data size does not match the dimensions");
  if (!(v.spacing.minCoeff() > 0) || !v.spacing.allFinite())
    throw core::InputError("volume '" + path + "': voxel spacing must be positive and finite");
  if (!v.origin.allFinite() || !v.direction.allFinite())
    throw core::InputError("volume '" + path + "': origin or direction is not finite");
  // Volume::to_index inverts the direction by its transpose: it must be orthonormal. Files
  // written in single precision are off by ~1e-7; those are snapped to the nearest rotation.
  if ((v.direction.transpose() * v.direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4)
    throw core::InputError("volume '" + path + "': the axis directions are not orthogonal (sheared volumes are not supported)");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(v.direction, Eigen::ComputeFullU | Eigen::ComputeFullV);
  v.direction = svd.matrixU() * svd.matrixV().transpose();
}

/// The narrowest type that stores every value exactly (save_volume's rule).
enum class Storage { u8, i16, f32 };
[[nodiscard]] inline Storage narrowest(const std::vector<float>& data) {
  bool u8 = true, i16 = true;
  for (float x : data) {
    if (x != std::nearbyint(x)) return Storage::f32;
    u8 = u8 && x >= 0 && x <= 255;
    i16 = i16 && x >= -32768 && x <= 32767;
  }
  return u8 ? Storage::u8 : i16 ? Storage::i16 : Storage::f32;
}

/// Axis vectors (direction times spacing, as columns) -> spacing and unit directions.
inline void split_axes(const Eigen::Matrix3d& axes, core::Volume& v, const std::string& path) {
  for (int c = 0; c < 3; ++c) {
    const double s = axes.col(c).norm();
    if (!(s > 0) || !std::isfinite(s)) throw core::InputError("volume '" + path + "': axis " + std::to_string(c) + " has zero or invalid length");
    v.spacing(c) = s;
    v.direction.col(c) = axes.col(c) / s;
  }
}

}  // namespace usvs::io::detail
