// Volumes written by ITK itself with an oblique direction, non-unit spacing and an origin, in
// every format usvs reads through ITK (MetaImage .mha and .mhd + .raw, NRRD attached, detached
// and gzip, NIfTI .nii and .nii.gz with their sform and qform, a DICOM CT series), then read by
// usvs (io::load_volume) and by ITK's own readers: sizes, spacing, origin, direction, every
// voxel and the world position of voxels (docs/conventions.md: origin + direction *
// (spacing .* index), ITK's TransformIndexToPhysicalPoint) must agree, with each other and with
// the geometry written. The only test unit that uses ITK's image readers and writers.
//
// The project's Eigen first (see src/io/volume_itk.cpp).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <gtest/gtest.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkImageSeriesWriter.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <sstream>

#include <unistd.h>

#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/registration/case_file.hpp"

using namespace usvs;
namespace fs = std::filesystem;

namespace {

using Image = itk::Image<std::int16_t, 3>;

// io::load_volume(path) is an InputError naming the path and saying `says`.
void expect_error(const fs::path& path, const std::string& says) {
  try {
    (void)io::load_volume(path.string());
    ADD_FAILURE() << "no error for " << path;
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(says), std::string::npos) << what;
  }
}

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("usvs_test_volume_itk_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
class Scratch : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch(), ec);
  }
};
[[maybe_unused]] const auto* const scratch_env = ::testing::AddGlobalTestEnvironment(new Scratch);

std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}
void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}
// The geometry written: an oblique rotation (no axis along a coordinate axis), unequal spacings,
// an origin off zero. A proper rotation, as a DICOM series must have (its third axis is the
// slice normal, the cross product of the first two).
struct Geometry {
  Eigen::Vector3i size{7, 5, 4};
  Eigen::Vector3d spacing{0.7, 1.3, 2.1};
  Eigen::Vector3d origin{-12.5, 33.25, 7.125};
  Eigen::Matrix3d direction =
      (Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 2, 3).normalized()) * Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  /// The same axes with the third reversed: a left-handed frame (NIfTI's qfac = -1).
  [[nodiscard]] Geometry left_handed() const {
    Geometry g = *this;
    g.direction.col(2) *= -1;
    return g;
  }
  [[nodiscard]] Eigen::Vector3d world(const Eigen::Vector3d& ijk) const { return origin + direction * spacing.cwiseProduct(ijk); }
};

// CT-like values (HU), distinct voxel to voxel.
std::int16_t value(int i, int j, int k) { return std::int16_t(-1000 + 3 * i + 37 * j + 401 * k); }

Image::Pointer make_image(const Geometry& g, const std::function<std::int16_t(int, int, int)>& voxel = value) {
  auto image = Image::New();
  Image::SizeType size;
  Image::SpacingType spacing;
  Image::PointType origin;
  Image::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    size[a] = itk::SizeValueType(g.size(int(a)));
    spacing[a] = g.spacing(int(a));
    origin[a] = g.origin(int(a));
    for (unsigned r = 0; r < 3; ++r) direction(r, a) = g.direction(int(r), int(a));
  }
  image->SetRegions(Image::RegionType(size));
  image->Allocate();
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) image->SetPixel({{i, j, k}}, voxel(i, j, k));
  return image;
}

void write_itk(const Image* image, const std::string& path, itk::ImageIOBase* io, bool compress) {
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetImageIO(io);
  writer->SetFileName(path);
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  writer->Update();
}

Image::Pointer read_itk(const std::string& path, itk::ImageIOBase* io) {
  auto reader = itk::ImageFileReader<Image>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path);
  reader->Update();
  return reader->GetOutput();
}

// usvs's volume against ITK's image of the same file, and both against the geometry written
// (tol: NIfTI keeps its geometry in single precision, DICOM in decimal strings).
void expect_same(const core::Volume& v, const Image& itk_image, const Geometry& g, double tol) {
  const auto size = itk_image.GetLargestPossibleRegion().GetSize();
  for (int a = 0; a < 3; ++a) {
    ASSERT_EQ(v.size(a), int(size[unsigned(a)])) << "axis " << a;
    ASSERT_EQ(v.size(a), g.size(a)) << "axis " << a;
    EXPECT_NEAR(v.spacing(a), itk_image.GetSpacing()[unsigned(a)], 1e-12) << "spacing " << a;
    EXPECT_NEAR(v.spacing(a), g.spacing(a), tol) << "spacing " << a;
    EXPECT_NEAR(v.origin(a), itk_image.GetOrigin()[unsigned(a)], 1e-12) << "origin " << a;
    EXPECT_NEAR(v.origin(a), g.origin(a), tol) << "origin " << a;
    for (int r = 0; r < 3; ++r) {
      // usvs snaps a direction read in single precision to the nearest rotation (check_volume).
      EXPECT_NEAR(v.direction(r, a), itk_image.GetDirection()(unsigned(r), unsigned(a)), 1e-6) << "direction " << r << "," << a;
      EXPECT_NEAR(v.direction(r, a), g.direction(r, a), tol) << "direction " << r << "," << a;
    }
  }
  for (int k = 0; k < g.size.z(); ++k)
    for (int j = 0; j < g.size.y(); ++j)
      for (int i = 0; i < g.size.x(); ++i) {
        ASSERT_EQ(v.at(i, j, k), float(itk_image.GetPixel({{i, j, k}}))) << "voxel " << i << "," << j << "," << k;
        ASSERT_EQ(v.at(i, j, k), float(value(i, j, k))) << "voxel " << i << "," << j << "," << k;
      }
  // Where voxels are: usvs's to_world, ITK's TransformIndexToPhysicalPoint, the formula.
  for (const Eigen::Vector3i& ijk : {Eigen::Vector3i(0, 0, 0), Eigen::Vector3i(6, 0, 0), Eigen::Vector3i(0, 4, 0), Eigen::Vector3i(0, 0, 3),
                                     Eigen::Vector3i(6, 4, 3), Eigen::Vector3i(2, 3, 1)}) {
    itk::Point<double, 3> p;
    itk_image.TransformIndexToPhysicalPoint(Image::IndexType{{ijk.x(), ijk.y(), ijk.z()}}, p);
    const Eigen::Vector3d mine = v.to_world(ijk.cast<double>());
    EXPECT_LT((mine - Eigen::Vector3d(p[0], p[1], p[2])).norm(), 1e-6) << "voxel " << ijk.transpose();
    EXPECT_LT((mine - g.world(ijk.cast<double>())).norm(), 10 * tol) << "voxel " << ijk.transpose();
  }
}

struct FileFormat {
  const char* name;
  const char* file;
  std::function<itk::ImageIOBase::Pointer()> io;
  bool compress;
  std::vector<const char*> header_has;  // what the header must say, so that the case is the one named
};

itk::ImageIOBase::Pointer meta() { return itk::MetaImageIO::New().GetPointer(); }
itk::ImageIOBase::Pointer nrrd() { return itk::NrrdImageIO::New().GetPointer(); }
itk::ImageIOBase::Pointer nifti() { return itk::NiftiImageIO::New().GetPointer(); }

// The NIfTI-1 header fields this test looks at (nifti1.h offsets).
struct NiftiHeader {
  std::int16_t qform_code = 0, sform_code = 0;
  float qfac = 0;  // pixdim[0]
  float quatern[3] = {}, qoffset[3] = {}, srow[12] = {};
};
NiftiHeader nifti_header(const std::string& bytes) {
  NiftiHeader h;
  std::memcpy(&h.qform_code, &bytes[252], 2);
  std::memcpy(&h.sform_code, &bytes[254], 2);
  std::memcpy(&h.qfac, &bytes[76], 4);
  std::memcpy(h.quatern, &bytes[256], 12);
  std::memcpy(h.qoffset, &bytes[268], 12);
  std::memcpy(h.srow, &bytes[280], 48);
  return h;
}

std::string decimal(double x) {
  std::ostringstream s;
  s << std::setprecision(12) << x;
  return s.str();
}

// Writes `image` as a DICOM CT series into `dir` as a scanner does: one int16 file a slice with
// ImagePositionPatient, ImageOrientationPatient, PixelSpacing, SliceThickness, rescale
// intercept -1024 (GDCMImageIO + ImageSeriesWriter; the slices' geometry goes in their
// dictionaries, as ITK's 3D -> 2D series writer needs). Returns the files. `series` names the
// series; `shift` moves slice k's position by k * shift (a tilted gantry).
std::vector<std::string> write_dicom_series(const Image& image, const fs::path& dir,
                                            const std::string& series = "1.2.826.0.1.3680043.2.1125.8.1.1",
                                            const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
  fs::create_directories(dir);
  auto gdcm_io = itk::GDCMImageIO::New();
  gdcm_io->KeepOriginalUIDOn();
  const std::string study = "1.2.826.0.1.3680043.2.1125.8.1";
  const auto size = image.GetLargestPossibleRegion().GetSize();
  const auto& D = image.GetDirection();
  std::vector<itk::MetaDataDictionary> dicts(size[2]);
  std::vector<itk::MetaDataDictionary*> dict_ptrs;
  std::vector<std::string> files;
  for (unsigned k = 0; k < size[2]; ++k) {
    itk::MetaDataDictionary& d = dicts[k];
    itk::Point<double, 3> ipp;
    image.TransformIndexToPhysicalPoint(Image::IndexType{{0, 0, long(k)}}, ipp);
    for (unsigned a = 0; a < 3; ++a) ipp[a] += double(k) * shift(int(a));
    auto put = [&](const char* tag, const std::string& v) { itk::EncapsulateMetaData<std::string>(d, tag, v); };
    put("0008|0060", "CT");
    put("0008|0016", "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
    put("0008|0018", series + "." + std::to_string(k + 1));
    put("0020|000d", study);
    put("0020|000e", series);
    put("0020|0052", study + ".2");
    put("0020|0013", std::to_string(k + 1));
    put("0028|0004", "MONOCHROME2");
    put("0020|0032", decimal(ipp[0]) + "\\" + decimal(ipp[1]) + "\\" + decimal(ipp[2]));
    put("0020|0037", decimal(D(0, 0)) + "\\" + decimal(D(1, 0)) + "\\" + decimal(D(2, 0)) + "\\" + decimal(D(0, 1)) + "\\" +
                         decimal(D(1, 1)) + "\\" + decimal(D(2, 1)));
    // PixelSpacing: the spacing between rows (along j), then between columns (along i).
    put("0028|0030", decimal(image.GetSpacing()[1]) + "\\" + decimal(image.GetSpacing()[0]));
    put("0018|0050", decimal(image.GetSpacing()[2]));
    put("0028|1052", "-1024");
    put("0028|1053", "1");
    dict_ptrs.push_back(&d);
    files.push_back((dir / ("slice" + std::to_string(k) + ".dcm")).string());
  }
  auto writer = itk::ImageSeriesWriter<Image, itk::Image<std::int16_t, 2>>::New();
  writer->SetInput(&image);
  writer->SetImageIO(gdcm_io);
  writer->SetFileNames(files);
  writer->SetMetaDataDictionaryArray(&dict_ptrs);
  writer->Update();
  return files;
}

}  // namespace

TEST(VolumeItk, FilesWrittenByItkReadAsItkReadsThem) {
  const std::vector<FileFormat> formats = {
      {"MetaImage, one file, compressed", "oblique.mha", meta, true, {"TransformMatrix = ", "CompressedData = True"}},
      {"MetaImage, header + raw", "oblique.mhd", meta, false, {"TransformMatrix = ", "ElementDataFile = "}},
      {"NRRD, attached raw", "oblique.nrrd", nrrd, false, {"space directions: ", "encoding: raw"}},
      {"NRRD, attached gzip", "oblique_gz.nrrd", nrrd, true, {"space directions: ", "encoding: gzip"}},
      {"NRRD, detached raw", "oblique.nhdr", nrrd, false, {"space directions: ", "data file: ", "encoding: raw"}},
      {"NRRD, detached gzip", "oblique_gz.nhdr", nrrd, true, {"space directions: ", "data file: ", "encoding: gzip"}},
      {"NIfTI", "oblique.nii", nifti, false, {}},
      {"NIfTI, gzip", "oblique.nii.gz", nifti, false, {}},
  };
  for (const bool left : {false, true})
    for (const auto& f : formats) {
      SCOPED_TRACE(std::string(f.name) + (left ? ", left-handed axes" : ", rotated axes"));
      const Geometry g = left ? Geometry{}.left_handed() : Geometry{};
      const Image::Pointer image = make_image(g);
      const std::string path = (scratch() / ((left ? "left_" : "") + std::string(f.file))).string();
      write_itk(image, path, f.io(), f.compress);
      const std::string header = read_bytes(path);
      for (const char* s : f.header_has) EXPECT_NE(header.find(s), std::string::npos) << "no '" << s << "' in " << path;
      const bool is_nifti = std::string(f.file).find(".nii") != std::string::npos;
      if (std::string(f.file).find(".nhdr") != std::string::npos) {
        // The data file exists beside the header, and the header has no voxels.
        const auto at = header.find("data file: ");
        std::string data = header.substr(at + 11, header.find('\n', at) - at - 11);
        EXPECT_TRUE(fs::is_regular_file(scratch() / data)) << data;
        EXPECT_LT(header.size(), 1000u);
      }
      if (std::string(f.file).find(".mhd") != std::string::npos) {
        EXPECT_TRUE(fs::is_regular_file(fs::path(path).replace_extension(".raw"))) << "no .raw beside " << path;
      }
      const Image::Pointer theirs = read_itk(path, f.io());
      const core::Volume mine = io::load_volume(path);
      expect_same(mine, *theirs, g, is_nifti ? 2e-5 : 1e-12);
    }
}

// NIfTI: ITK writes the same rigid map into the sform and the qform (both codes set); a file
// with only one of them (the other's code 0) reads the same, and so does one whose qform's
// quaternion is wrong while its sform is right (the sform is the one read when its code is
// set). A qform whose offset disagrees with that of an sform of the same code, or an sform
// whose column lengths are not pixdim's (ITK takes the voxel sizes from pixdim), is a damaged
// header: refused. The header's own numbers are
// checked too: the sform maps the index to RAS, the negated x and y of LPS.
TEST(VolumeItk, NiftiSformAndQformReadAsItkReadsThem) {
  for (const bool left : {false, true}) {
    SCOPED_TRACE(left ? "left-handed axes (qfac -1)" : "rotated axes");
    const Geometry g = left ? Geometry{}.left_handed() : Geometry{};
    const std::string tag = left ? "left_" : "";
    const std::string path = (scratch() / (tag + "q_and_s.nii")).string();
    write_itk(make_image(g), path, nifti(), false);
    const std::string bytes = read_bytes(path);
    const NiftiHeader h = nifti_header(bytes);
    EXPECT_GT(h.qform_code, 0);
    EXPECT_GT(h.sform_code, 0);
    EXPECT_EQ(h.qfac, left ? -1.f : 1.f);
    const Eigen::Matrix3d lps_to_ras = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    const Eigen::Matrix3d A = lps_to_ras * g.direction * g.spacing.asDiagonal();
    const Eigen::Vector3d b = lps_to_ras * g.origin;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(h.srow[4 * r + c], A(r, c), 1e-5) << "srow " << r << "," << c;
      EXPECT_NEAR(h.srow[4 * r + 3], b(r), 1e-5) << "srow " << r << ",3";
      EXPECT_NEAR(h.qoffset[r], b(r), 1e-5) << "qoffset " << r;
    }
    auto variant = [&](const std::string& name, const std::function<void(std::string&)>& edit) {
      std::string b2 = bytes;
      edit(b2);
      const std::string p = (scratch() / name).string();
      write_bytes(p, b2);
      return p;
    };
    auto put16 = [](std::string& s, std::size_t at, std::int16_t x) { std::memcpy(&s[at], &x, 2); };
    const float zero_quaternion[3] = {0, 0, 0};  // quatern_b,c,d = 0: the identity
    const std::vector<std::string> files = {
        path,
        variant(tag + "qform_only.nii", [&](std::string& s) { put16(s, 254, 0); }),
        variant(tag + "sform_only.nii", [&](std::string& s) { put16(s, 252, 0); }),
        variant(tag + "quaternion_wrong.nii", [&](std::string& s) { std::memcpy(&s[256], zero_quaternion, 12); }),
    };
    for (const auto& f : files) {
      SCOPED_TRACE(f);
      expect_same(io::load_volume(f), *read_itk(f, nifti()), g, 2e-5);
    }
    const std::string offset_wrong = variant(tag + "qoffset_wrong.nii", [&](std::string& s) {
      const float y = h.qoffset[1] + 1.f;  // qoffset_y
      std::memcpy(&s[272], &y, 4);
    });
    expect_error(offset_wrong, "the qform and the sform name the same space (code 1) but put the first voxel at another y");
    const std::string pixdim_wrong = variant(tag + "pixdim_wrong.nii", [&](std::string& s) {
      const float size = float(g.spacing.y()) * 1.01f;  // pixdim[2]
      std::memcpy(&s[84], &size, 4);
    });
    expect_error(pixdim_wrong, "sform column 1 has length");
  }
}

// A DICOM CT series as a scanner writes it: one int16 file a slice, ImagePositionPatient,
// ImageOrientationPatient (oblique), PixelSpacing, SliceThickness, rescale intercept -1024,
// written by ITK (GDCMImageIO + ImageSeriesWriter), read back by ITK's series reader and by
// usvs from the folder.
TEST(VolumeItk, DicomSeriesWrittenByItkReadsAsItkReadsIt) {
  const Geometry g;
  const Image::Pointer image = make_image(g);
  const fs::path dir = scratch() / "ct_series";

  const std::vector<std::string> files = write_dicom_series(*image, dir);

  // The files hold what a CT scanner's do: stored values offset by the intercept.
  {
    auto one = itk::GDCMImageIO::New();
    one->SetFileName(files[1]);
    one->ReadImageInformation();
    EXPECT_EQ(one->GetRescaleIntercept(), -1024);
    EXPECT_EQ(one->GetRescaleSlope(), 1);
    std::string modality;
    EXPECT_TRUE(itk::ExposeMetaData<std::string>(one->GetMetaDataDictionary(), "0008|0060", modality));
    EXPECT_EQ(modality.substr(0, 2), "CT");
  }

  // ITK's series reader, independently of usvs: files sorted by position along the normal.
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetDirectory(dir.string());
  ASSERT_EQ(names->GetSeriesUIDs().size(), 1u);
  auto reader = itk::ImageSeriesReader<Image>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(names->GetFileNames(names->GetSeriesUIDs().front()));
  reader->Update();

  const core::Volume mine = io::load_volume(dir.string());
  expect_same(mine, *reader->GetOutput(), g, 1e-6);
}

// A DICOM series folder wherever a volume is taken (docs/cli.md): a case file's preoperative
// volume, and `usvs mesh --volume DIR`. A CT of a ball of radius 9 mm centred at c, on an
// oblique grid: the mesh is the sphere about c in the physical frame (vertices at
// distance r from c, area 4 pi r^2, centroid c), which only a reader that places the voxels by the series' orientation gets.
TEST(VolumeItk, DicomFolderIsAVolumeForCaseFilesAndMesh) {
  Geometry g;
  g.size = Eigen::Vector3i(28, 26, 18);
  g.spacing = Eigen::Vector3d(0.9, 1.0, 1.4);
  const Eigen::Vector3d centre = g.world(Eigen::Vector3d(13.5, 12, 8.5));
  const double r = 9;
  const Image::Pointer ct = make_image(g, [&](int i, int j, int k) {
    const double d = (g.world(Eigen::Vector3d(i, j, k)) - centre).norm() - r;    // signed distance (mm)
    return std::int16_t(std::lround(std::clamp(200 - 400 * d, -200.0, 600.0)));  // 200 HU on the sphere
  });
  const fs::path dir = scratch() / "ball_series";
  (void)write_dicom_series(*ct, dir);
  const core::Volume direct = io::load_volume(dir.string());

  // A case file naming the folder: its preoperative volume is the series, as read directly.
  const std::string case_path = (scratch() / "dicom_case.json").string();
  write_bytes(case_path, R"({"preop": {"volume": "ball_series", "iso": 200},
    "intraop": {"mesh": ")" + std::string(USVS_SOURCE_DIR) +
                             R"(/meshes/egg.ply", "probe_pose": [0, 0, 0, 0, 0, 0]},
    "init": [0, 0, 0, 0, 0, 0]})");
  const registration::Case c = registration::read_case(case_path);
  ASSERT_TRUE(c.preop.volume.has_value());
  const core::Volume& v = c.preop.volume->volume;
  EXPECT_EQ(v.size, direct.size);
  EXPECT_EQ(v.data, direct.data);
  EXPECT_LT((v.direction - g.direction).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((v.origin - g.origin).norm(), 1e-9);

#ifdef USVS_BINARY
  const std::string out = (scratch() / "ball.ply").string();
  const std::string cmd = std::string(USVS_BINARY) + " mesh --volume '" + dir.string() +
                          "' --iso 200 --facet-size 1.5 --facet-distance 0.1 --out '" + out + "' 2>/dev/null >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const core::TriMesh m = io::load_mesh(out);
  // Every vertex on the sphere about c, within a fifth of the largest voxel (the iso-surface
  // of trilinear interpolation lies slightly inside a convex surface).
  double worst = 0;
  for (const auto& p : m.vertices) worst = std::max(worst, std::abs((p - centre).norm() - r));
  EXPECT_LT(worst, 0.2 * g.spacing.maxCoeff()) << "a vertex " << worst << " mm off the sphere";
  EXPECT_NEAR(m.surface_area(), 4 * M_PI * r * r, 0.02 * 4 * M_PI * r * r);
  // The centroid of the enclosed solid: tetrahedra from the origin, weighted by their signed volumes.
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double volume = 0;
  for (const auto& f : m.faces) {
    const Eigen::Vector3d &a = m.vertices[std::size_t(f[0])], &b = m.vertices[std::size_t(f[1])], &c = m.vertices[std::size_t(f[2])];
    const double dv = a.dot(b.cross(c)) / 6;
    volume += dv;
    moment += dv * (a + b + c) / 4;
  }
  const Eigen::Vector3d centroid = moment / volume;
  EXPECT_LT((centroid - centre).norm(), 0.1) << "mesh centred at " << centroid.transpose() << ", ball at " << centre.transpose();
#endif
}

// Folders that are not one evenly spaced series stacked along its normal: InputError naming the
// folder and the fault (docs/bad-inputs.md), never a misplaced volume.
TEST(VolumeItk, DicomFolderFaultsAreInputErrors) {
  const Geometry g;
  const Image::Pointer ct = make_image(g);
  const fs::path empty = scratch() / "no_series";
  fs::create_directories(empty);
  write_bytes((empty / "notes.txt").string(), "not DICOM\n");
  expect_error(empty, "no DICOM series in the folder");

  const fs::path missing = scratch() / "missing_slice";
  const auto files = write_dicom_series(*ct, missing);
  fs::remove(files[1]);
  expect_error(missing, "slices not evenly spaced");

  const fs::path tilted = scratch() / "tilted";
  (void)write_dicom_series(*ct, tilted, "1.2.826.0.1.3680043.2.1125.8.1.1", 0.4 * g.direction.col(0));
  expect_error(tilted, "not stacked along their normal");

  const fs::path two = scratch() / "two_series";
  (void)write_dicom_series(*ct, two / "a");
  (void)write_dicom_series(*ct, two / "b", "1.2.826.0.1.3680043.2.1125.8.1.2");
  for (const auto& e : fs::directory_iterator(two / "b")) fs::rename(e.path(), two / ("b_" + e.path().filename().string()));
  for (const auto& e : fs::directory_iterator(two / "a")) fs::rename(e.path(), two / ("a_" + e.path().filename().string()));
  fs::remove(two / "a");
  fs::remove(two / "b");
  expect_error(two, "2 series in the folder");
}
