#pragma once
/// Volume files in and out: MetaImage (.mha, .mhd + raw), NRRD (.nrrd, .nhdr + data file), NIfTI
/// (.nii, .nii.gz), DICOM series (a folder) through ITK, and INRIMAGE (.inr, .inr.gz, read only)
/// through CGAL's ImageIO.
///
/// Physical coordinates (conventions.md: the object frame of a volume) come from each file's
/// header and are given in one convention, LPS (DICOM/ITK: +x towards the patient's left,
/// +y posterior, +z superior), so that the same scan stored in two formats lands in the same
/// place. ITK's readers do the conversions:
///  - MetaImage: Offset, ElementSpacing and TransformMatrix (the axis directions, one after
///    the other) as written.
///  - NRRD: "space origin" and "space directions" (or "spacings"); a RAS or LAS space is
///    turned into LPS.
///  - NIfTI: the sform or the qform as ITK chooses between them, RAS turned into LPS (x and y
///    negated); scl_slope / scl_inter applied.
///  - DICOM: the series of the folder sorted along the slice normal (itk::GDCMSeriesFileNames),
///    ImagePositionPatient / ImageOrientationPatient / PixelSpacing, rescale slope and
///    intercept applied (CT in Hounsfield units).
///  - INRIMAGE: VX/VY/VZ and TX/TY/TZ (no orientation; a file with a rotation is refused).
/// Any voxel type is converted to float. volumes/README.md says the same for users.
///
/// Nothing is printed: the readers' own messages are muted while a file is read (stderr is
/// process-wide, so reads take a lock and run one at a time) and the fault becomes the
/// InputError's text. Sizes are checked against the file (or, compressed, against the most a
/// deflate stream can hold) before anything is allocated, and compressed payloads are inflated
/// whole so that a damaged or truncated stream is seen (docs/bad-inputs.md).
#include <string>

#include "usvs/core/volume.hpp"

namespace usvs::io {

/// Reads a scalar 3D volume (a 2D image gives one slice). The format follows the extension
/// (case-insensitive); a folder is read as a DICOM series. A missing, empty, truncated,
/// corrupt or unsupported file, a vector or 4D volume, more than 2^31 voxels, a folder with no
/// or several series: InputError naming the file and the fault.
[[nodiscard]] core::Volume load_volume(const std::string& path);

/// Writes a volume: .mha (one file, zlib-compressed), .mhd (+ .raw beside it, uncompressed),
/// .nrrd (gzip encoding), .nii or .nii.gz. Values are stored in the narrowest type that holds
/// them exactly (uint8, int16, else float32), so a load gives back the same floats. The file
/// appears complete or not at all: it is written in a temporary folder beside it, then moved.
/// InputError for an unsupported extension, an empty or malformed volume, or a write failure.
void save_volume(const std::string& path, const core::Volume& volume);

}  // namespace usvs::io
