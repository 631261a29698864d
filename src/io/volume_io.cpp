// Volume files: the format from the path, then ITK (volume_itk.cpp) or CGAL's ImageIO for
// INRIMAGE (volume_inr.cpp). Conventions in volume_io.hpp.
#include "usvs/io/volume_io.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <sys/statvfs.h>

#include "usvs/core/output_file.hpp"
#include "volume_formats.hpp"

namespace usvs::io {

using detail::ends_with;
using detail::fail;
using detail::Format;
using detail::lower;

namespace {

namespace fs = std::filesystem;

Format format_of(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Format::dicom;
  const std::string p = lower(path);
  if (ends_with(p, ".mha") || ends_with(p, ".mhd")) return Format::metaimage;
  if (ends_with(p, ".nrrd") || ends_with(p, ".nhdr")) return Format::nrrd;
  if (ends_with(p, ".nii") || ends_with(p, ".nii.gz")) return Format::nifti;
  if (ends_with(p, ".inr") || ends_with(p, ".inr.gz")) return Format::inr;
  return Format::unknown;
}

// ITK's MetaImage and NIfTI writers do not report a failed write (on a full disk they leave a
// short file and no error): what was written is read back and compared before it is moved into
// place (save_volume stores every value exactly: narrowest()).
void check_written(const std::string& path, const std::string& written, const core::Volume& v) {
  bool same = false;
  try {
    const core::Volume back = load_volume(written);
    same = back.size == v.size && back.data == v.data;
  } catch (const core::InputError&) {
  }
  if (same) return;
  const fs::path parent = fs::path(written).parent_path();
  struct statvfs st {};
  const bool full = ::statvfs(parent.empty() ? "." : parent.c_str(), &st) == 0 && st.f_bavail == 0;
  throw core::InputError("cannot write '" + path + "': " + (full ? std::strerror(ENOSPC) : "the file written does not read back whole"));
}

}  // namespace

core::Volume load_volume(const std::string& path) {
  const Format format = format_of(path);
  if (format == Format::unknown)
    fail(path, "unsupported extension (MetaImage .mha/.mhd, NRRD .nrrd/.nhdr, NIfTI .nii/.nii.gz, INRIMAGE .inr/.inr.gz, or a DICOM series folder)");
  std::error_code ec;
  if (format != Format::dicom) {
    if (!fs::exists(path, ec)) fail(path, "no such file");
    if (!fs::is_regular_file(path, ec)) fail(path, "not a regular file");
    if (fs::file_size(path, ec) == 0) fail(path, "empty file");
  }
  core::Volume v = format == Format::inr ? detail::load_inr(path) : detail::load_itk(path, format);
  detail::check_volume(v, path);
  return v;
}

void save_volume(const std::string& path, const core::Volume& volume) {
  const std::string p = lower(path);
  if (!(ends_with(p, ".mha") || ends_with(p, ".mhd") || ends_with(p, ".nrrd") || ends_with(p, ".nii") || ends_with(p, ".nii.gz")))
    fail(path, "cannot write this format (write .mha, .mhd, .nrrd, .nii or .nii.gz)");
  if (volume.size.minCoeff() <= 0 || volume.data.size() != std::size_t(volume.size.prod()))
    fail(path, "cannot write an empty or malformed volume");
  if (!(volume.spacing.minCoeff() > 0) || !volume.spacing.allFinite()) fail(path, "cannot write a volume with non-positive spacing");
  // One file (.mha, .nrrd, .nii, .nii.gz): through core::OutputFile, whole or not at all, removed
  // when interrupted.
  if (!ends_with(p, ".mhd")) {
    core::OutputFile out(path);
    try {
      detail::save_itk(out.temp_path(), volume);
    } catch (const core::InputError& e) {
      throw core::InputError("cannot write '" + path + "': " + e.what());
    }
    check_written(path, out.temp_path(), volume);
    out.commit();
    return;
  }
  // A .mhd and its .raw: written under their own names in a fresh folder beside the target (so
  // that the header names its .raw), then moved into place, data before header: the volume
  // appears complete or not at all.
  const fs::path target(path);
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) fail(path, "cannot write: no folder '" + parent.string() + "'");
  const core::TempFolder tmp(path);
  const fs::path written_mhd = fs::path(tmp.path()) / target.filename();
  detail::save_itk(written_mhd.string(), volume);
  check_written(path, written_mhd.string(), volume);
  std::vector<fs::path> written;
  for (const auto& e : fs::directory_iterator(tmp.path())) written.push_back(e.path());
  std::stable_partition(written.begin(), written.end(), [&](const fs::path& w) { return w.filename() != target.filename(); });
  for (const auto& w : written) {
    fs::rename(w, parent / w.filename(), ec);
    if (ec) fail(path, "cannot move the written file into place: " + ec.message());
  }
}

}  // namespace usvs::io
