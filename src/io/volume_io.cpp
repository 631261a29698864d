// Volume files: MetaImage and NIfTI through VTK (the only VTK unit of io), NRRD and INRIMAGE
// in their own units (volume_formats.hpp). Conventions in volume_io.hpp.
#include "usvs/io/volume_io.hpp"

#include <Eigen/LU>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkLogger.h>
#include <vtkMatrix4x4.h>
#include <vtkMetaImageReader.h>
#include <vtkMetaImageWriter.h>
#include <vtkNIFTIImageHeader.h>
#include <vtkNIFTIImageReader.h>
#include <vtkNIFTIImageWriter.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkOutputWindow.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

#include <unistd.h>

#include "volume_formats.hpp"

namespace usvs::io {

using detail::ends_with;
using detail::lower;

namespace {

namespace fs = std::filesystem;

enum class Format { metaimage, nrrd, nifti, inr, unknown };

Format format_of(const std::string& path) {
  const std::string p = lower(path);
  if (ends_with(p, ".mha") || ends_with(p, ".mhd")) return Format::metaimage;
  if (ends_with(p, ".nrrd") || ends_with(p, ".nhdr")) return Format::nrrd;
  if (ends_with(p, ".nii") || ends_with(p, ".nii.gz")) return Format::nifti;
  if (ends_with(p, ".inr") || ends_with(p, ".inr.gz")) return Format::inr;
  return Format::unknown;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw core::InputError("volume '" + path + "': " + what);
}

// ---------------------------------------------------------------------------------------------
// VTK reports faults through vtkOutputWindow and vtkLogger (both print), and its MetaImage
// library writes to std::cerr and std::cout. While a reader or writer runs, all of it goes into
// a string instead, from which the first error becomes the InputError message. These are
// process-wide settings, so one VTK read or write runs at a time.

class CaptureWindow : public vtkOutputWindow {
 public:
  static CaptureWindow* New();
  vtkTypeMacro(CaptureWindow, vtkOutputWindow)
  // Warnings, debug output and the rest: dropped.
  void DisplayText(const char*) override {}
  void DisplayWarningText(const char*) override {}
  void DisplayGenericWarningText(const char*) override {}
  void DisplayDebugText(const char*) override {}
  void DisplayErrorText(const char* text) override {
    ++errors_;
    errors_text_ += text ? text : "";
  }
  [[nodiscard]] int errors() const { return errors_; }
  [[nodiscard]] const std::string& text() const { return errors_text_; }

 private:
  std::string errors_text_;
  int errors_ = 0;
};
vtkStandardNewMacro(CaptureWindow);

std::mutex vtk_mutex;

class QuietVtk {
 public:
  QuietVtk() : lock_(vtk_mutex) {
    previous_window_ = vtkOutputWindow::GetInstance();
    vtkOutputWindow::SetInstance(window_);
    previous_verbosity_ = vtkLogger::GetCurrentVerbosityCutoff();
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
    cerr_ = std::cerr.rdbuf(sink_.rdbuf());
    cout_ = std::cout.rdbuf(sink_.rdbuf());
  }
  ~QuietVtk() {
    std::cerr.rdbuf(cerr_);
    std::cout.rdbuf(cout_);
    vtkLogger::SetStderrVerbosity(previous_verbosity_);
    vtkOutputWindow::SetInstance(previous_window_);
  }
  QuietVtk(const QuietVtk&) = delete;
  QuietVtk& operator=(const QuietVtk&) = delete;

  [[nodiscard]] bool failed() const { return window_->errors() > 0; }
  // "ERROR: In file, line n\nvtkClass (0x...): message\n\n" -> "message"
  [[nodiscard]] std::string first_error() const {
    std::istringstream in(window_->text());
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("ERROR: In ", 0) == 0 || line.empty()) continue;
      const auto colon = line.find("): ");
      return colon == std::string::npos ? line : line.substr(colon + 3);
    }
    const std::string chatter = sink_.str();
    return chatter.empty() ? "unreadable" : chatter.substr(0, chatter.find('\n'));
  }

 private:
  std::lock_guard<std::mutex> lock_;
  vtkNew<CaptureWindow> window_;
  vtkSmartPointer<vtkOutputWindow> previous_window_;
  vtkLogger::Verbosity previous_verbosity_;
  std::ostringstream sink_;
  std::streambuf* cerr_ = nullptr;
  std::streambuf* cout_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// vtkImageData <-> core::Volume (values only; the geometry is handled per format).

template <typename T>
void copy_to_float(const T* p, std::size_t n, std::vector<float>& out) {
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = float(p[i]);
}

void take_values(vtkImageData* image, core::Volume& v, const std::string& path) {
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] <= 0 || dims[1] <= 0 || dims[2] <= 0) fail(path, "empty (zero dimensions)");
  vtkDataArray* a = image->GetPointData() ? image->GetPointData()->GetScalars() : nullptr;
  if (a == nullptr) fail(path, "no voxel data");
  if (a->GetNumberOfComponents() != 1)
    fail(path, "vector volumes (" + std::to_string(a->GetNumberOfComponents()) + " components a voxel) are not supported");
  const std::size_t n = std::size_t(dims[0]) * std::size_t(dims[1]) * std::size_t(dims[2]);
  if (std::size_t(a->GetNumberOfTuples()) != n) fail(path, "data size does not match the dimensions");
  v.size = Eigen::Vector3i(dims[0], dims[1], dims[2]);
  switch (a->GetDataType()) {
    vtkTemplateMacro(copy_to_float(static_cast<const VTK_TT*>(a->GetVoidPointer(0)), n, v.data));
    default:
      fail(path, std::string("unsupported voxel type ") + a->GetDataTypeAsString());
  }
}

// The voxel values in the narrowest exact type; geometry set by the caller.
vtkSmartPointer<vtkImageData> to_vtk(const core::Volume& v) {
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(v.size.x(), v.size.y(), v.size.z());
  const auto storage = detail::narrowest(v.data);
  image->AllocateScalars(storage == detail::Storage::u8 ? VTK_UNSIGNED_CHAR : storage == detail::Storage::i16 ? VTK_SHORT : VTK_FLOAT, 1);
  void* p = image->GetScalarPointer();
  const std::size_t n = v.data.size();
  if (storage == detail::Storage::u8)
    for (std::size_t i = 0; i < n; ++i) static_cast<std::uint8_t*>(p)[i] = std::uint8_t(v.data[i]);
  else if (storage == detail::Storage::i16)
    for (std::size_t i = 0; i < n; ++i) static_cast<std::int16_t*>(p)[i] = std::int16_t(v.data[i]);
  else
    std::memcpy(p, v.data.data(), n * sizeof(float));
  return image;
}

// ---------------------------------------------------------------------------------------------
// MetaImage. vtkMetaImageReader (VTK 9.1) reads the voxels, DimSize, ElementSpacing (as
// absolute values) and Offset, but ignores TransformMatrix, and vtkMetaImageWriter always
// writes an identity TransformMatrix and single-precision spacing. So the header's geometry
// is read here, and the written header is patched with the volume's exact geometry.

struct MetaHeader {
  std::map<std::string, std::string> fields;  // keys as written
  std::size_t header_bytes = 0;               // up to and including the ElementDataFile line
  [[nodiscard]] std::vector<double> numbers(std::initializer_list<const char*> keys) const {
    for (const char* k : keys) {
      const auto it = fields.find(k);
      if (it == fields.end()) continue;
      std::istringstream in(it->second);
      std::vector<double> out;
      double x;
      while (in >> x) out.push_back(x);
      return out;
    }
    return {};
  }
};

MetaHeader read_meta_header(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "cannot open the file");
  MetaHeader h;
  std::string line;
  while (std::getline(f, line)) {
    h.header_bytes += line.size() + 1;
    if (h.header_bytes > (1u << 20)) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string s) {
      const auto a = s.find_first_not_of(" \t");
      const auto b = s.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    const std::string key = trim(line.substr(0, eq));
    h.fields[key] = trim(line.substr(eq + 1));
    if (key == "ElementDataFile") return h;
  }
  fail(path, "not a MetaImage file (no ElementDataFile in the header)");
}

// VTK 9.1's MetaImage reader takes truncated data (compressed or not) without a word: the
// payload the header promises is checked here. Multi-file data (LIST, patterns) is not.
void check_meta_payload(const std::string& path, const MetaHeader& h, std::size_t need) {
  const std::string where = h.fields.at("ElementDataFile");
  std::string data_path = path;
  std::uintmax_t offset = h.header_bytes;
  if (where != "LOCAL") {
    if (where.rfind("LIST", 0) == 0 || where.find(' ') != std::string::npos) return;
    fs::path p(where);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    data_path = p.string();
    offset = 0;
    if (!fs::is_regular_file(data_path)) fail(path, "MetaImage data file '" + data_path + "' not found");
  }
  const auto it = h.fields.find("CompressedData");
  const bool compressed = it != h.fields.end() && lower(it->second) == "true";
  const std::uintmax_t size = fs::file_size(data_path);
  const std::uintmax_t available = size > offset ? size - offset : 0;
  if (!compressed) {
    const auto skip = h.numbers({"HeaderSize"});
    const std::uintmax_t extra = !skip.empty() && skip[0] > 0 ? std::uintmax_t(skip[0]) : 0;  // -1: data at the end
    if (available < need + extra)
      fail(path, "MetaImage data truncated (" + std::to_string(available) + " bytes, " + std::to_string(need + extra) + " expected)");
    return;
  }
  // Inflate it all, counting: the stream must be whole and hold `need` bytes.
  std::ifstream f(data_path, std::ios::binary);
  f.seekg(std::streamoff(offset));
  z_stream z{};
  if (inflateInit2(&z, 15 + 32) != Z_OK) fail(path, "zlib failed");
  std::vector<char> in(1 << 16), out(1 << 16);
  std::size_t total = 0;
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (z.avail_in == 0) {
      f.read(in.data(), std::streamsize(in.size()));
      z.avail_in = uInt(f.gcount());
      z.next_in = reinterpret_cast<Bytef*>(in.data());
      if (z.avail_in == 0) break;
    }
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = uInt(out.size());
    rc = inflate(&z, Z_NO_FLUSH);
    total += out.size() - z.avail_out;
  }
  inflateEnd(&z);
  if (rc != Z_STREAM_END || total < need)
    fail(path, "MetaImage compressed data corrupt or truncated (" + std::to_string(total) + " of " + std::to_string(need) + " bytes)");
}

core::Volume load_metaimage(const std::string& path) {
  const MetaHeader h = read_meta_header(path);
  const auto ndims = h.numbers({"NDims"});
  if (ndims.size() != 1 || (ndims[0] != 2 && ndims[0] != 3))
    fail(path, "only 2D and 3D MetaImage volumes are supported");
  const auto channels = h.numbers({"ElementNumberOfChannels"});
  if (!channels.empty() && channels[0] != 1) fail(path, "vector volumes (ElementNumberOfChannels > 1) are not supported");
  const int nd = int(ndims[0]);

  core::Volume v;
  {
    const QuietVtk quiet;
    vtkNew<vtkMetaImageReader> reader;
    reader->SetFileName(path.c_str());
    reader->Update();
    if (quiet.failed() || reader->GetErrorCode() != 0) fail(path, "MetaImage: " + quiet.first_error());
    take_values(reader->GetOutput(), v, path);
    check_meta_payload(path, h, v.data.size() * std::size_t(reader->GetOutput()->GetScalarSize()));
  }
  const auto dim = h.numbers({"DimSize"});
  for (int a = 0; a < nd; ++a)
    if (int(dim.size()) != nd || int(dim[a]) != v.size(a)) fail(path, "DimSize does not match the data read");

  // Geometry from the header: the matrix lists the axis directions one after the other (ITK).
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
  const auto m = h.numbers({"TransformMatrix", "Rotation", "Orientation"});
  if (m.size() == std::size_t(nd * nd))
    for (int a = 0; a < nd; ++a)
      for (int r = 0; r < nd; ++r) axes(r, a) = m[std::size_t(a * nd + r)];
  else if (!m.empty())
    fail(path, "TransformMatrix must have NDims^2 numbers");
  const auto s = h.numbers({"ElementSpacing", "ElementSize"});
  for (int a = 0; a < nd && a < int(s.size()); ++a) axes.col(a) *= s[std::size_t(a)];
  detail::split_axes(axes, v, path);
  const auto o = h.numbers({"Offset", "Position", "Origin"});
  for (int a = 0; a < nd && a < int(o.size()); ++a) v.origin(a) = o[std::size_t(a)];
  return v;
}

// Rewrites the geometry lines of a header that vtkMetaImageWriter wrote to `path` (and, for a
// .mhd, the name of its data file, which was written under a temporary name).
void patch_meta_header(const std::string& path, const core::Volume& v, const std::string& data_file_name) {
  std::string content;
  {
    std::ifstream f(path, std::ios::binary);
    content.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  const auto key_pos = content.find("ElementDataFile");
  const auto end = key_pos == std::string::npos ? key_pos : content.find('\n', key_pos);
  if (end == std::string::npos) fail(path, "the MetaImage writer produced no header");
  std::istringstream in(content.substr(0, end + 1));
  std::ostringstream out;
  out.precision(17);
  std::string line;
  int nd = 3;  // VTK writes NDims = 2 for a single slice
  while (std::getline(in, line)) {
    const std::string key = line.substr(0, line.find(' '));
    if (key == "NDims") {
      nd = std::clamp(std::atoi(line.substr(line.find('=') + 1).c_str()), 1, 3);
      out << line << '\n';
    } else if (key == "TransformMatrix") {
      out << "TransformMatrix =";
      for (int a = 0; a < nd; ++a)
        for (int r = 0; r < nd; ++r) out << ' ' << v.direction(r, a);
      out << '\n';
    } else if (key == "Offset") {
      out << "Offset =";
      for (int a = 0; a < nd; ++a) out << ' ' << v.origin(a);
      out << '\n';
    } else if (key == "ElementSpacing") {
      out << "ElementSpacing =";
      for (int a = 0; a < nd; ++a) out << ' ' << v.spacing(a);
      out << '\n';
    } else if (key == "AnatomicalOrientation") {
      continue;  // VTK writes "???"; the TransformMatrix says it all
    } else if (key == "ElementDataFile" && !data_file_name.empty()) {
      out << "ElementDataFile = " << data_file_name << '\n';
    } else {
      out << line << '\n';
    }
  }
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << out.str();
  f.write(content.data() + end + 1, std::streamsize(content.size() - end - 1));
  f.close();
  if (!f) fail(path, "cannot write the file");
}

void save_metaimage(const std::string& tmp, const std::string& final_path, const core::Volume& v,
                    std::vector<std::pair<std::string, std::string>>& renames) {
  const bool mha = ends_with(lower(final_path), ".mha");
  const auto image = to_vtk(v);
  image->SetSpacing(v.spacing.data());
  image->SetOrigin(v.origin.data());
  std::string tmp_raw, final_raw;
  {
    const QuietVtk quiet;
    vtkNew<vtkMetaImageWriter> writer;
    writer->SetInputData(image);
    writer->SetFileName(tmp.c_str());
    if (!mha) {
      tmp_raw = fs::path(tmp).replace_extension(".raw").string();
      final_raw = fs::path(final_path).replace_extension(".raw").string();
      writer->SetRAWFileName(tmp_raw.c_str());
    }
    writer->SetCompression(mha);
    writer->Write();
    if (quiet.failed() || writer->GetErrorCode() != 0) fail(final_path, "MetaImage writer: " + quiet.first_error());
  }
  patch_meta_header(tmp, v, mha ? "" : fs::path(final_raw).filename().string());
  if (!mha) renames.emplace_back(tmp_raw, final_raw);  // the data before the header that names it
  renames.emplace_back(tmp, final_path);
}

// ---------------------------------------------------------------------------------------------
// NIfTI. vtkNIFTIImageReader gives the voxels with the origin at zero and the sform/qform as
// matrices that map VTK data coordinates (index times spacing) to NIfTI world coordinates
// (RAS); with qfac = -1 it reverses the slices and adjusts the matrices to match. World =
// M (spacing .* ijk + vtk_origin); then RAS -> LPS negates x and y.

const Eigen::Matrix3d kRasToLps = Eigen::Vector3d(-1, -1, 1).asDiagonal();

// The payload length the header promises against what the file holds: VTK's reader accepts
// a truncated .nii.gz without a word.
void check_nifti_payload(const std::string& path, vtkNIFTIImageHeader* hdr, std::size_t voxels) {
  gzFile g = gzopen(path.c_str(), "rb");
  if (g == nullptr) fail(path, "cannot open the file");
  std::size_t total = 0;
  std::vector<char> buf(1 << 16);
  int got;
  while ((got = gzread(g, buf.data(), unsigned(buf.size()))) > 0) total += std::size_t(got);
  int err = Z_OK;
  gzerror(g, &err);
  gzclose(g);
  const std::size_t need = std::size_t(hdr->GetVoxOffset()) + voxels * std::size_t(hdr->GetBitPix() / 8);
  if (got < 0 || (err != Z_OK && err != Z_STREAM_END)) fail(path, "NIfTI: compressed data corrupt or truncated");
  if (total < need) fail(path, "NIfTI: data truncated (" + std::to_string(total) + " bytes, " + std::to_string(need) + " expected)");
}

core::Volume load_nifti(const std::string& path) {
  core::Volume v;
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  Eigen::Vector3d vtk_spacing, vtk_origin;
  double slope = 0, intercept = 0;
  {
    const QuietVtk quiet;
    vtkNew<vtkNIFTIImageReader> reader;
    reader->SetFileName(path.c_str());
    reader->Update();
    if (quiet.failed() || reader->GetErrorCode() != 0) fail(path, "NIfTI: " + quiet.first_error());
    vtkNIFTIImageHeader* hdr = reader->GetNIFTIHeader();
    for (int d = 4; d <= 7; ++d)
      if (hdr->GetDim(0) >= d && hdr->GetDim(d) > 1) fail(path, "NIfTI: 4D and vector volumes are not supported");
    take_values(reader->GetOutput(), v, path);
    check_nifti_payload(path, hdr, v.data.size());
    vtkMatrix4x4* m = reader->GetSFormMatrix() ? reader->GetSFormMatrix() : reader->GetQFormMatrix();
    if (m)
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) M(r, c) = m->GetElement(r, c);
    reader->GetOutput()->GetSpacing(vtk_spacing.data());
    reader->GetOutput()->GetOrigin(vtk_origin.data());
    slope = reader->GetRescaleSlope();
    intercept = reader->GetRescaleIntercept();
  }
  if (slope != 0 && std::isfinite(slope) && std::isfinite(intercept) && (slope != 1 || intercept != 0))
    for (float& x : v.data) x = float(x * slope + intercept);
  const Eigen::Matrix3d A = M.topLeftCorner<3, 3>();
  detail::split_axes(kRasToLps * A * vtk_spacing.asDiagonal(), v, path);
  v.origin = kRasToLps * (A * vtk_origin + M.block<3, 1>(0, 3));
  return v;
}

void save_nifti(const std::string& tmp, const std::string& final_path, const core::Volume& v) {
  // qform needs a rotation: a left-handed volume is stored with its slices reversed.
  core::Volume w;
  const core::Volume* src = &v;
  if (v.direction.determinant() < 0) {
    w = v;
    const int nx = v.size.x(), ny = v.size.y(), nz = v.size.z();
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) w.at(i, j, k) = v.at(i, j, nz - 1 - k);
    w.origin = v.to_world(Eigen::Vector3d(0, 0, nz - 1));
    w.direction.col(2) = -v.direction.col(2);
    src = &w;
  }
  const auto image = to_vtk(*src);
  image->SetSpacing(src->spacing.data());
  image->SetOrigin(0, 0, 0);
  const Eigen::Matrix3d R = kRasToLps * src->direction;  // LPS -> RAS (the same flip)
  const Eigen::Vector3d t = kRasToLps * src->origin;
  vtkNew<vtkMatrix4x4> q;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) q->SetElement(r, c, R(r, c));
    q->SetElement(r, 3, t(r));
  }
  const QuietVtk quiet;
  vtkNew<vtkNIFTIImageWriter> writer;
  writer->SetInputData(image);
  writer->SetFileName(tmp.c_str());
  writer->SetQFormMatrix(q);
  writer->SetSFormMatrix(q);
  writer->Write();
  if (quiet.failed() || writer->GetErrorCode() != 0) fail(final_path, "NIfTI writer: " + quiet.first_error());
}

// "dir/name.nii.gz" -> "dir/name.tmp-<pid>-<n>.nii.gz": the same extension, so that the
// writers choose the same format and compression.
std::string temporary_name(const std::string& path) {
  static std::atomic<int> counter{0};
  const std::string low = lower(path);
  std::size_t ext_len = fs::path(path).extension().string().size();
  if (ends_with(low, ".nii.gz") || ends_with(low, ".inr.gz")) ext_len = 7;
  const std::string stem = path.substr(0, path.size() - ext_len), ext = path.substr(path.size() - ext_len);
  return stem + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ext;
}

}  // namespace

core::Volume load_volume(const std::string& path) {
  const Format format = format_of(path);
  if (format == Format::unknown)
    fail(path, "unsupported extension (MetaImage .mha/.mhd, NRRD .nrrd/.nhdr, NIfTI .nii/.nii.gz, INRIMAGE .inr/.inr.gz)");
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) fail(path, "no such file");
  if (fs::file_size(path, ec) == 0) fail(path, "empty file");
  core::Volume v;
  switch (format) {
    case Format::metaimage: v = load_metaimage(path); break;
    case Format::nrrd: return detail::load_nrrd(path);
    case Format::nifti: v = load_nifti(path); break;
    case Format::inr: return detail::load_inr(path);
    case Format::unknown: break;
  }
  detail::check_volume(v, path);
  return v;
}

void save_volume(const std::string& path, const core::Volume& volume) {
  const Format format = format_of(path);
  if (format == Format::unknown || format == Format::inr || ends_with(lower(path), ".nhdr"))
    fail(path, "cannot write this format (write .mha, .mhd, .nrrd, .nii or .nii.gz)");
  if (volume.size.minCoeff() <= 0 || volume.data.size() != std::size_t(volume.size.prod()))
    fail(path, "cannot write an empty or malformed volume");
  if (!(volume.spacing.minCoeff() > 0)) fail(path, "cannot write a volume with non-positive spacing");
  const std::string tmp = temporary_name(path);
  std::vector<std::pair<std::string, std::string>> renames;  // temporary -> final, in order
  auto cleanup = [&] {
    std::error_code ec;
    fs::remove(tmp, ec);
    for (const auto& r : renames) fs::remove(r.first, ec);
  };
  try {
    switch (format) {
      case Format::metaimage: save_metaimage(tmp, path, volume, renames); break;
      case Format::nrrd: detail::save_nrrd(tmp, volume); renames.emplace_back(tmp, path); break;
      case Format::nifti: save_nifti(tmp, path, volume); renames.emplace_back(tmp, path); break;
      default: break;
    }
    for (const auto& [from, to] : renames) {
      std::error_code ec;
      fs::rename(from, to, ec);
      if (ec) fail(path, "cannot rename the temporary file: " + ec.message());
    }
  } catch (...) {
    cleanup();
    throw;
  }
}

}  // namespace usvs::io
