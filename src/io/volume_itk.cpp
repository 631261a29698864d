// MetaImage, NRRD, NIfTI and DICOM series through ITK: the only ITK unit of usvs. Conventions in
// include/usvs/io/volume_io.hpp; what is refused, and where, in docs/bad-inputs.md.
//
// Every read goes: minimal payload scan (volume_payload.cpp) -> ITK's ReadImageInformation ->
// sizes, type and geometry checked from ITK's ImageIO -> payload checked against the sizes ->
// ITK allocates and reads. Nothing is allocated for the voxels before the sizes are known to be
// backed by the file.
//
// The project's Eigen first: ITK's headers carry their own copy (3.3, namespace Eigen too), which
// then finds its include guards set and uses the project's, so that every unit of usvs sees one
// Eigen.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "volume_formats.hpp"

#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <cstring>
#include <filesystem>
#include <sstream>

namespace usvs::io::detail {

namespace {

namespace fs = std::filesystem;
using Image = itk::Image<float, 3>;

const char* name_of(Format f) {
  switch (f) {
    case Format::metaimage: return "MetaImage";
    case Format::nrrd: return "NRRD";
    case Format::nifti: return "NIfTI";
    case Format::dicom: return "DICOM";
    default: return "volume";
  }
}

// ITK's warnings off (they print), stderr muted (niftilib, metaio and GDCM print there).
class Quiet {
 public:
  Quiet() { itk::Object::GlobalWarningDisplayOff(); }

 private:
  MuteStderr mute_;
};

// "ITK ERROR: NrrdImageIO(0x...): Read: ...\n[nrrd] ...\n[nrrd] cause" -> its last line, the cause.
std::string cause(const itk::ExceptionObject& e) {
  std::istringstream in(e.GetDescription());
  std::string line, last;
  while (std::getline(in, line)) {
    const auto a = line.find_first_not_of(" \t\r");
    if (a != std::string::npos) last = line.substr(a);
  }
  const auto tag = last.find("): ");
  if (last.rfind("ITK ERROR", 0) == 0 && tag != std::string::npos) last = last.substr(tag + 3);
  while (!last.empty() && (last.back() == '\r' || last.back() == ' ')) last.pop_back();
  return last.empty() ? "unreadable" : last;
}

itk::ImageIOBase::Pointer io_for(Format f) {
  switch (f) {
    case Format::metaimage: return itk::MetaImageIO::New().GetPointer();
    case Format::nrrd: return itk::NrrdImageIO::New().GetPointer();
    case Format::nifti: return itk::NiftiImageIO::New().GetPointer();
    case Format::dicom: return itk::GDCMImageIO::New().GetPointer();
    default: return nullptr;
  }
}

// The sizes, type and geometry ITK read from a header, checked before anything is allocated.
struct Header {
  std::uint64_t voxels = 1;
  Eigen::Vector3i size = Eigen::Vector3i::Ones();
  int bytes_per_voxel = 0;
};

Header check_header(const std::string& path, Format f, itk::ImageIOBase& io) {
  const std::string what = std::string(name_of(f)) + ": ";
  const unsigned nd = io.GetNumberOfDimensions();
  if (nd < 2 || nd > 4) fail(path, what + std::to_string(nd) + " dimensions (2D and 3D volumes only)");
  if (nd == 4 && io.GetDimensions(3) != 1) fail(path, what + "4D volumes are not supported");
  if (io.GetNumberOfComponents() != 1)
    fail(path, what + "vector volumes (" + std::to_string(io.GetNumberOfComponents()) + " components a voxel) are not supported");
  using C = itk::IOComponentEnum;
  switch (io.GetComponentType()) {
    case C::UCHAR: case C::CHAR: case C::USHORT: case C::SHORT: case C::UINT: case C::INT: case C::ULONG:
    case C::LONG: case C::ULONGLONG: case C::LONGLONG: case C::FLOAT: case C::DOUBLE: break;
    default: fail(path, what + "unsupported voxel type");
  }
  Header h;
  h.bytes_per_voxel = int(io.GetComponentSize());
  for (unsigned a = 0; a < std::min(nd, 3u); ++a) {
    const auto d = std::uint64_t(io.GetDimensions(a));
    if (d == 0 || d > kMaxVoxels) fail(path, what + "size " + std::to_string(a) + " is " + std::to_string(std::int64_t(d)) + " (must be 1 to 2^31)");
    h.size(int(a)) = int(d);
    h.voxels *= d;
    if (h.voxels > kMaxVoxels) fail(path, what + "more than 2^31 voxels declared");
  }
  Eigen::Matrix3d direction = Eigen::Matrix3d::Identity();
  for (unsigned a = 0; a < std::min(nd, 3u); ++a) {
    const double s = io.GetSpacing(a), o = io.GetOrigin(a);
    if (!(s > 0) || !std::isfinite(s)) fail(path, what + "voxel spacing " + std::to_string(s) + " along axis " + std::to_string(a) + " (must be positive and finite)");
    if (!std::isfinite(o)) fail(path, what + "origin is not finite");
    const auto col = io.GetDirection(a);
    for (unsigned r = 0; r < std::min(nd, 3u) && r < col.size(); ++r) direction(int(r), int(a)) = col[r];
  }
  // ITK inverts the directions by an SVD when it builds the image; netlib's SVD never ends on
  // entries near the double range (a damaged TransformMatrix). check_volume's rule, first.
  if (!orthonormal(direction))
    fail(path, what + "the axis directions are not orthonormal or not finite (singular or sheared directions are not supported)");
  return h;
}

core::Volume to_volume(const Image& image) {
  core::Volume v;
  const auto size = image.GetLargestPossibleRegion().GetSize();
  for (int a = 0; a < 3; ++a) {
    v.size(a) = int(size[unsigned(a)]);
    v.spacing(a) = image.GetSpacing()[unsigned(a)];
    v.origin(a) = image.GetOrigin()[unsigned(a)];
    for (int r = 0; r < 3; ++r) v.direction(r, a) = image.GetDirection()(unsigned(r), unsigned(a));
  }
  const float* p = image.GetBufferPointer();
  v.data.assign(p, p + image.GetLargestPossibleRegion().GetNumberOfPixels());
  return v;
}

core::Volume load_file(const std::string& path, Format f) {
  const Payload payload = scan_payload(path, f);
  const std::string what = std::string(name_of(f)) + ": ";
  const Quiet quiet;
  itk::ImageIOBase::Pointer io = io_for(f);
  io->SetFileName(path);
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(path, what + cause(e));
  }
  const Header h = check_header(path, f, *io);
  check_payload(path, payload, h.voxels, f == Format::nifti ? payload.nifti_bytes_per_voxel : h.bytes_per_voxel);
  auto reader = itk::ImageFileReader<Image>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, what + cause(e));
  } catch (const std::bad_alloc&) {
    fail(path, what + "out of memory for " + std::to_string(h.voxels) + " voxels");
  }
  return to_volume(*reader->GetOutput());
}

// "a\b\c" (a DICOM multi-valued string) -> numbers.
std::vector<double> dicom_numbers(const std::string& s) {
  std::vector<double> out;
  std::string t = s;
  std::replace(t.begin(), t.end(), '\\', ' ');
  std::istringstream in(t);
  double x;
  while (in >> x) out.push_back(x);
  return out;
}

core::Volume load_dicom(const std::string& dir) {
  // Every file's structure first: GDCM allocates what a damaged element length declares. A
  // folder without any DICOM file has no series; one with other files too is refused (GDCM
  // would parse them as DICOM).
  std::error_code ec;
  std::vector<std::string> all, part10;
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.is_regular_file(ec)) {
      all.push_back(entry.path().string());
      if (is_dicom_part10(all.back())) part10.push_back(all.back());
    }
  if (ec) fail(dir, "DICOM: cannot list the folder: " + ec.message());
  if (part10.empty()) fail(dir, "DICOM: no DICOM series in the folder (no DICOM file: no DICM marker after a 128-byte preamble)");
  for (const auto& f : all) check_dicom_file(dir, f);
  const Quiet quiet;
  auto names = itk::GDCMSeriesFileNames::New();
  std::vector<std::string> files;
  try {
    names->SetUseSeriesDetails(true);  // one orientation, one size, one modality a series
    names->SetDirectory(dir);
    const auto& uids = names->GetSeriesUIDs();
    if (uids.empty()) fail(dir, "DICOM: no DICOM series in the folder");
    if (uids.size() > 1) fail(dir, "DICOM: " + std::to_string(uids.size()) + " series in the folder (one series a folder)");
    files = names->GetFileNames(uids.front());
  } catch (const itk::ExceptionObject& e) {
    fail(dir, "DICOM: " + cause(e));
  }
  if (files.empty()) fail(dir, "DICOM: the series has no image files");

  // Sizes from the first file; each slice must be within the inflate bound of its file.
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(files.front());
  try {
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(dir, "DICOM: " + files.front() + ": " + cause(e));
  }
  Header h = check_header(dir, Format::dicom, *io);
  if (files.size() > 1 && h.size.z() != 1) fail(dir, "DICOM: a series of multi-frame files is not supported");
  std::uint64_t smallest = UINT64_MAX;
  for (const auto& f : files) smallest = std::min<std::uint64_t>(smallest, fs::file_size(f));
  if (h.voxels > kMaxInflateRatio * smallest)
    fail(dir, "DICOM: " + std::to_string(h.voxels) + " voxels a slice, more than a " + std::to_string(smallest) + "-byte file can hold");
  if (h.voxels * files.size() > kMaxVoxels) fail(dir, "DICOM: more than 2^31 voxels in the series");

  using Reader = itk::ImageSeriesReader<Image>;
  auto reader = Reader::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  try {
    reader->Update();  // rescale slope / intercept applied by GDCMImageIO
  } catch (const itk::ExceptionObject& e) {
    fail(dir, "DICOM: " + cause(e));
  } catch (const std::bad_alloc&) {
    fail(dir, "DICOM: out of memory");
  }
  core::Volume v = to_volume(*reader->GetOutput());

  // ITK takes the slice spacing from the first and last positions and the third axis from the
  // slice normal: both are checked against every slice's ImagePositionPatient, so that a missing
  // slice or a tilted gantry is refused rather than misplaced.
  if (files.size() > 1) {
    const Reader::DictionaryArrayType& dicts = *reader->GetMetaDataDictionaryArray();
    const Eigen::Vector3d normal = v.direction.col(2);
    Eigen::Vector3d first = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < dicts.size(); ++k) {
      std::string ipp;
      if (!itk::ExposeMetaData<std::string>(*dicts[k], "0020|0032", ipp) || dicom_numbers(ipp).size() != 3)
        fail(dir, "DICOM: " + files[k] + " has no ImagePositionPatient");
      const auto n = dicom_numbers(ipp);
      const Eigen::Vector3d p(n[0], n[1], n[2]);
      if (k == 0) first = p;
      const Eigen::Vector3d d = p - first;
      const double along = d.dot(normal), expected = double(k) * v.spacing.z();
      const double tol = 1e-3 + 1e-2 * v.spacing.z();
      if ((d - along * normal).norm() > tol)
        fail(dir, "DICOM: slices not stacked along their normal (gantry tilt or mixed positions): not supported");
      if (std::abs(along - expected) > tol)
        fail(dir, "DICOM: slices not evenly spaced (slice " + std::to_string(k) + " at " + std::to_string(along) + " mm, " +
                      std::to_string(expected) + " mm expected: a missing or duplicated slice?)");
    }
  }
  return v;
}

template <typename T>
void write_as(const std::string& path, const core::Volume& v, itk::ImageIOBase* io, bool compress) {
  using Out = itk::Image<T, 3>;
  auto image = Out::New();
  typename Out::SizeType size;
  typename Out::SpacingType spacing;
  typename Out::PointType origin;
  typename Out::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    size[a] = itk::SizeValueType(v.size(int(a)));
    spacing[a] = v.spacing(int(a));
    origin[a] = v.origin(int(a));
    for (unsigned r = 0; r < 3; ++r) direction(r, a) = v.direction(int(r), int(a));
  }
  image->SetRegions(typename Out::RegionType(size));
  image->Allocate();
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  T* p = image->GetBufferPointer();
  for (std::size_t i = 0; i < v.data.size(); ++i) p[i] = T(v.data[i]);
  auto writer = itk::ImageFileWriter<Out>::New();
  writer->SetImageIO(io);
  writer->SetFileName(path);
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  writer->Update();
}

}  // namespace

core::Volume load_itk(const std::string& path, Format format) {
  return format == Format::dicom ? load_dicom(path) : load_file(path, format);
}

void save_itk(const std::string& path, const core::Volume& v) {
  const std::string p = lower(path);
  Format f = Format::unknown;
  if (ends_with(p, ".mha") || ends_with(p, ".mhd")) f = Format::metaimage;
  else if (ends_with(p, ".nrrd")) f = Format::nrrd;
  else if (ends_with(p, ".nii") || ends_with(p, ".nii.gz")) f = Format::nifti;
  if (f == Format::unknown) fail(path, "cannot write this format (write .mha, .mhd, .nrrd, .nii or .nii.gz)");
  itk::MetaImageIO::SetDefaultDoublePrecision(17);  // geometry written exactly
  const Quiet quiet;
  const itk::ImageIOBase::Pointer io = io_for(f);
  const bool compress = ends_with(p, ".mha") || f == Format::nrrd;  // .nii.gz: by its extension
  try {
    switch (narrowest(v.data)) {
      case Storage::u8: write_as<std::uint8_t>(path, v, io, compress); break;
      case Storage::i16: write_as<std::int16_t>(path, v, io, compress); break;
      case Storage::f32: write_as<float>(path, v, io, compress); break;
    }
  } catch (const itk::ExceptionObject& e) {
    throw core::InputError(std::string(name_of(f)) + " writer: " + cause(e));
  }
}

}  // namespace usvs::io::detail
