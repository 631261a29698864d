#pragma once
/// Volume files in and out: MetaImage (.mha, .mhd + raw), NRRD (.nrrd, .nhdr), NIfTI (.nii,
/// .nii.gz) and INRIMAGE (.inr, .inr.gz, read only).
///
/// Physical coordinates (conventions.md: the object frame of a volume) come from each file's
/// header and are given in one convention, LPS (DICOM/ITK: +x towards the patient's left,
/// +y posterior, +z superior), so that the same scan stored in two formats lands in the same
/// place:
///  - MetaImage: Offset, ElementSpacing and TransformMatrix as written (ITK writes LPS).
///    VTK 9.1's vtkMetaImageReader ignores TransformMatrix (and writes the identity); this
///    module reads and writes it itself.
///  - NRRD: "space origin", "space directions" (or "spacings"); a RAS or LAS space is turned
///    into LPS, other spaces are taken as they are.
///  - NIfTI: the sform when its code is set, else the qform, else pixdim alone; NIfTI world
///    coordinates are RAS by definition and are turned into LPS (x and y negated), as ITK does.
///    scl_slope/scl_inter are applied.
///  - INRIMAGE: VX/VY/VZ and TX/TY/TZ (no orientation; a file with a rotation is refused).
/// Any voxel type is converted to float. volumes/README.md says the same for users.
///
/// Nothing is printed: VTK's, metaio's and ImageIO's own messages are captured while a file is
/// read or written (process-wide switches, so those reads and writes take a lock and run one
/// at a time; std::cout and std::cerr are redirected meanwhile) and the first error becomes
/// the InputError's text. Truncated data are detected here, not left to the readers (VTK
/// 9.1 accepts a truncated .mha, .raw or .nii.gz silently).
#include <string>

#include "usvs/core/volume.hpp"

namespace usvs::io {

/// Reads a scalar 3D volume (a 2D image gives one slice). The format follows the extension
/// (case-insensitive). A missing, empty, truncated, corrupt or unsupported file, a vector or
/// 4D volume: InputError naming the file and the fault.
[[nodiscard]] core::Volume load_volume(const std::string& path);

/// Writes a volume: .mha (one file, zlib-compressed), .mhd (+ .raw beside it, uncompressed),
/// .nrrd (gzip encoding), .nii or .nii.gz. Values are stored in the narrowest type that holds
/// them exactly (uint8, int16, else float32), so a load gives back the same floats. The file
/// appears complete or not at all: it is written under a temporary name, then renamed.
/// InputError for an unsupported extension, an empty or malformed volume, or a write failure.
void save_volume(const std::string& path, const core::Volume& volume);

}  // namespace usvs::io
