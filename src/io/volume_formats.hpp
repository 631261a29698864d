#pragma once
// Private to usvs_io: the volume formats that volume_io.cpp dispatches to, each heavy library in
// its own translation unit: ITK (MetaImage, NRRD, NIfTI, DICOM: volume_itk.cpp), CGAL ImageIO
// (INRIMAGE: volume_inr.cpp); the payload bounds (zlib, no third-party reader) in
// volume_payload.cpp.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <Eigen/SVD>
#include <mutex>
#include <string>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

#include "usvs/core/errors.hpp"
#include "usvs/core/volume.hpp"

namespace usvs::io::detail {

enum class Format { metaimage, nrrd, nifti, inr, dicom, unknown };

/// The most voxels a volume may have (2^31): beyond it every format's header is refused before
/// anything is allocated (docs/bad-inputs.md).
inline constexpr std::uint64_t kMaxVoxels = std::uint64_t(1) << 31;
/// Voxel sizes (mm) and origins beyond these are damaged headers, not volumes.
inline constexpr double kMinSpacing = 1e-4, kMaxSpacing = 1e4, kMaxOrigin = 1e9;
/// No deflate stream expands more than 1032 times (zlib's maximum ratio): a compressed payload
/// that would have to is refused before it is inflated.
inline constexpr std::uint64_t kMaxInflateRatio = 1032;

[[noreturn]] inline void fail(const std::string& path, const std::string& what) {
  throw core::InputError("volume '" + path + "': " + what);
}

/// INRIMAGE .inr / .inr.gz through CGAL's ImageIO (volume_inr.cpp), after check_inr.
[[nodiscard]] core::Volume load_inr(const std::string& path);

/// MetaImage, NRRD, NIfTI files and DICOM series folders through ITK (volume_itk.cpp).
[[nodiscard]] core::Volume load_itk(const std::string& path, Format format);
/// Writes `path` (.mha, .mhd + .raw, .nrrd, .nii, .nii.gz) directly; the caller makes it atomic.
/// InputError "FORMAT writer: CAUSE" (without the path: the caller names the final file).
void save_itk(const std::string& path, const core::Volume& v);

/// What a header says about where its voxels are and how they are stored, found by the minimal
/// scan of volume_payload.cpp (the few fields needed to bound sizes; the geometry and the type
/// come from ITK).
struct Payload {
  enum class Encoding { raw, zlib, gzip, ascii, hex } encoding = Encoding::raw;
  std::string data_path;        ///< the file holding the voxels
  std::uint64_t offset = 0;     ///< where they start in it
  std::int64_t skip = 0;        ///< bytes to skip before the voxels (after inflating); -1: at the end
  std::int64_t declared_compressed = -1;  ///< MetaImage CompressedDataSize, -1 when absent
  // NIfTI only, from the fixed binary header.
  double nifti_slope = 0, nifti_inter = 0;
  int nifti_bytes_per_voxel = 0;  ///< bitpix / 8, the stored type (ITK may report the scaled type)
};

/// Before ITK reads anything: refuses what ITK's readers cannot be trusted with (a MetaImage
/// NDims beyond metaio's arrays, multi-file data sets, unknown encodings, a NIfTI header of the
/// wrong size) and locates the payload.
[[nodiscard]] Payload scan_payload(const std::string& path, Format format);

/// After ITK has read the header (sizes and voxel type), before it allocates: the payload must
/// hold exactly `voxels * bytes_per_voxel` bytes (raw: from the file sizes; compressed: within
/// kMaxInflateRatio of the compressed bytes, then inflated whole, streaming, so that truncation,
/// CRC / Adler-32 errors and a wrong CompressedDataSize are seen).
void check_payload(const std::string& path, const Payload& payload, std::uint64_t voxels, int bytes_per_voxel);

/// Before CGAL's ImageIO reads an INRIMAGE file: the whole header (known fields, once each,
/// numbers in range, at most 2^31 voxels) and the payload's exact length (inflated whole when
/// gzip, so that corrupt or truncated streams are seen) (volume_payload.cpp).
void check_inr(const std::string& path);

/// Before GDCM reads a file of a DICOM folder: a DICOM Part 10 file (preamble, DICM) whose data
/// elements, sequences and items all fit in the file and in what holds them (GDCM allocates
/// what an element's length declares) (volume_payload.cpp).
void check_dicom_file(const std::string& dir, const std::string& file);
/// Whether `file` has the DICM marker of a DICOM Part 10 file after its 128-byte preamble.
[[nodiscard]] bool is_dicom_part10(const std::string& file);

/// The lower-case file name, for extension tests.
[[nodiscard]] inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}
[[nodiscard]] inline bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// Volume::to_index inverts a direction by its transpose: it must be orthonormal (files written
/// in single precision are off by ~1e-7).
[[nodiscard]] inline bool orthonormal(const Eigen::Matrix3d& direction) {
  return direction.allFinite() && (direction.transpose() * direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= 1e-4;
}

/// Checks sizes, data length, geometry and values of a volume just read (throws InputError
/// naming the file) and snaps its direction to an exact rotation or reflection.
inline void check_volume(core::Volume& v, const std::string& path) {
  if (v.size.minCoeff() <= 0) fail(path, "empty (zero dimensions)");
  if (v.data.size() != std::size_t(v.size.x()) * std::size_t(v.size.y()) * std::size_t(v.size.z()))
    fail(path, "data size does not match the dimensions");
  if (!(v.spacing.minCoeff() > 0) || !v.spacing.allFinite()) fail(path, "voxel spacing must be positive and finite");
  if (v.spacing.minCoeff() < kMinSpacing || v.spacing.maxCoeff() > kMaxSpacing)
    fail(path, "voxel spacing " + std::to_string(v.spacing.minCoeff()) + " to " + std::to_string(v.spacing.maxCoeff()) +
                   " mm (must be 0.0001 to 10000 mm: a damaged header?)");
  if (!v.origin.allFinite() || !v.direction.allFinite()) fail(path, "origin or direction is not finite");
  if (v.origin.cwiseAbs().maxCoeff() > kMaxOrigin) fail(path, "origin more than 10^9 mm from zero (a damaged header?)");
  // Orthonormal, then snapped to the nearest rotation or reflection.
  if (!orthonormal(v.direction)) fail(path, "the axis directions are not orthonormal (singular or sheared directions are not supported)");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(v.direction, Eigen::ComputeFullU | Eigen::ComputeFullV);
  v.direction = svd.matrixU() * svd.matrixV().transpose();
  for (float x : v.data)
    if (!std::isfinite(x)) fail(path, "a voxel value is not finite (NaN or infinite, or beyond the float range)");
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

/// Third-party readers (ImageIO, niftilib, metaio, GDCM) print their faults on stderr; the
/// caller gets an InputError instead, so file descriptor 2 points at /dev/null while they run.
/// Process-wide, hence the lock.
class MuteStderr {
 public:
  MuteStderr() : lock_(mutex()) {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd >= 0) {
      ::dup2(null_fd, 2);
      ::close(null_fd);
    }
  }
  ~MuteStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  MuteStderr(const MuteStderr&) = delete;
  MuteStderr& operator=(const MuteStderr&) = delete;

 private:
  static std::recursive_mutex& mutex() {
    static std::recursive_mutex m;
    return m;
  }
  std::lock_guard<std::recursive_mutex> lock_;
  int saved_ = -1;
};

}  // namespace usvs::io::detail
