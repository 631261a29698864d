// Volumes: file formats (values, spacing, origin, direction), trilinear sampling, Mesh_3
// segmentation of analytic balls, the synthetic egg volumes, and bad files.
#include <gtest/gtest.h>
#include <zlib.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <numeric>
#include <random>

#include <unistd.h>

#include "usvs/core/errors.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/phantoms/phantoms.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

using namespace usvs;
namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("usvs_test_volume_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
std::string file(const std::string& name) { return (scratch() / name).string(); }

// Removes the scratch folder when the tests end.
class Scratch : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch(), ec);
  }
};
[[maybe_unused]] const auto* const scratch_env = ::testing::AddGlobalTestEnvironment(new Scratch);

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), std::streamsize(bytes.size()));
}
std::string read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}
template <typename T>
std::string as_bytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

Eigen::Matrix3d rotation(double deg, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(deg * M_PI / 180, axis.normalized()).toRotationMatrix();
}

// A small volume with distinct values (value = index + 0.25, or whole numbers).
core::Volume small_volume(bool whole, const Eigen::Matrix3d& direction) {
  core::Volume v;
  v.size = Eigen::Vector3i(5, 4, 3);
  v.spacing = Eigen::Vector3d(0.5, 0.7, 0.9);
  v.origin = Eigen::Vector3d(-10.125, 20.5, 3.0 / 7.0);
  v.direction = direction;
  v.data.resize(std::size_t(v.size.prod()));
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = whole ? float(int(i) * 7 - 100) : float(i) + 0.25f;
  return v;
}

void expect_same(const core::Volume& a, const core::Volume& b, double tol = 1e-12) {
  ASSERT_EQ(a.size, b.size);
  EXPECT_LT((a.spacing - b.spacing).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((a.origin - b.origin).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((a.direction - b.direction).cwiseAbs().maxCoeff(), tol);
  ASSERT_EQ(a.data.size(), b.data.size());
  for (std::size_t i = 0; i < a.data.size(); ++i) ASSERT_EQ(a.data[i], b.data[i]) << "voxel " << i;
}

// Where voxel (i, j, k) should be, from an independent formula.
void expect_voxel_at(const core::Volume& v, const Eigen::Vector3d& ijk, const Eigen::Vector3d& world, double tol = 1e-9) {
  EXPECT_LT((v.to_world(ijk) - world).norm(), tol) << "voxel " << ijk.transpose() << " at " << v.to_world(ijk).transpose()
                                                   << ", expected " << world.transpose();
}

std::size_t pieces(const core::TriMesh& m) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& f : m.faces) parent[find(f[1])] = parent[find(f[2])] = find(f[0]);
  std::vector<bool> seen(m.vertices.size(), false);
  std::size_t n = 0;
  for (const auto& f : m.faces) {
    const int r = find(f[0]);
    if (!seen[r]) seen[r] = true, ++n;
  }
  return n;
}

// Balls with a smooth boundary: value 100 inside, 0 outside, a linear ramp of 1 mm across the
// sphere, so that the iso surface at 50 is the sphere of radius r.
core::Volume balls(const std::vector<std::pair<Eigen::Vector3d, double>>& spheres, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, double h, const Eigen::Matrix3d& direction, const Eigen::Vector3d& origin) {
  core::Volume v;
  for (int a = 0; a < 3; ++a) v.size(a) = int(std::ceil((hi(a) - lo(a)) / h)) + 1;
  v.spacing.setConstant(h);
  v.direction = direction;
  v.origin = origin + direction * lo;
  v.data.resize(std::size_t(v.size.prod()));
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const Eigen::Vector3d p = v.to_world(Eigen::Vector3d(i, j, k));
        double value = 0;
        for (const auto& [c, r] : spheres) value = std::max(value, std::clamp(50 - 100 * ((p - c).norm() - r), 0.0, 100.0));
        v.at(i, j, k) = float(value);
      }
  return v;
}

// io::load_volume(path) is an InputError naming the file (and saying `says`, when given).
void expect_input_error(const std::string& path, const std::string& why, const std::string& says = "") {
  try {
    (void)io::load_volume(path);
    ADD_FAILURE() << why << ": no error for " << path;
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << "message does not name the file: " << e.what();
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << why << ": the message does not say '" << says << "': " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << why << ": not an InputError: " << e.what();
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Round trips through our writers.

TEST(VolumeIo, RoundTripsKeepValuesAndGeometry) {
  const Eigen::Matrix3d R = rotation(30, {1, 2, 3});
  const Eigen::Matrix3d L = rotation(-50, {0, 1, 1}) * Eigen::Vector3d(1, 1, -1).asDiagonal();  // left-handed
  for (const std::string ext : {".mha", ".mhd", ".nrrd", ".nii", ".nii.gz"})
    for (const bool whole : {false, true})
      for (const auto* D : {&R, &L}) {
        SCOPED_TRACE(ext + (whole ? " int16" : " float") + (D == &L ? " left-handed" : " rotated"));
        const core::Volume v = small_volume(whole, *D);
        const std::string path = file(std::string("rt") + (whole ? "i" : "f") + (D == &L ? "l" : "r") + ext);
        io::save_volume(path, v);
        const core::Volume w = io::load_volume(path);
        // NIfTI stores geometry in single precision (a left-handed direction as qfac = -1).
        const bool nifti = ext.find(".nii") != std::string::npos;
        expect_same(v, w, nifti ? 2e-6 : 1e-12);
      }
  // Nothing but the finished files is left behind.
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_TRUE(fs::exists(file("rtfr.raw")));  // the .mhd's data file, named after it
}

TEST(VolumeIo, StoresWholeNumbersCompactly) {
  core::Volume v = small_volume(true, Eigen::Matrix3d::Identity());
  v.size = Eigen::Vector3i(40, 40, 40);
  v.data.assign(64000, 0.f);
  for (std::size_t i = 0; i < v.data.size(); ++i) v.data[i] = float(i % 200);
  io::save_volume(file("u8.nrrd"), v);
  EXPECT_NE(read_bytes(file("u8.nrrd")).find("type: unsigned char"), std::string::npos);
  io::save_volume(file("u8.mha"), v);
  EXPECT_NE(read_bytes(file("u8.mha")).find("MET_UCHAR"), std::string::npos);
  expect_same(v, io::load_volume(file("u8.mha")));
}

// ---------------------------------------------------------------------------------------------
// Files written by hand, so that the conventions are checked against the format definitions
// and not only against our own writers.

TEST(VolumeIo, ReadsAHandWrittenMetaImageWithTransformMatrix) {
  // ITK's convention: TransformMatrix lists the direction of axis i, then j, then k.
  const std::vector<std::int16_t> data = [] {
    std::vector<std::int16_t> d(24);
    std::iota(d.begin(), d.end(), std::int16_t(-5));
    return d;
  }();
  write_bytes(file("hand.raw"), as_bytes(data));
  write_bytes(file("hand.mhd"),
              "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n"
              "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 1 2 3\nCenterOfRotation = 0 0 0\n"
              "ElementSpacing = 0.5 0.7 0.9\nDimSize = 4 3 2\nElementType = MET_SHORT\nElementDataFile = hand.raw\n");
  const core::Volume v = io::load_volume(file("hand.mhd"));
  ASSERT_EQ(v.size, Eigen::Vector3i(4, 3, 2));
  EXPECT_EQ(v.at(0, 0, 0), -5.f);
  EXPECT_EQ(v.at(3, 2, 1), 18.f);
  EXPECT_EQ(v.at(1, 2, 0), float(-5 + 1 + 4 * 2));
  EXPECT_LT((v.spacing - Eigen::Vector3d(0.5, 0.7, 0.9)).norm(), 1e-12);
  expect_voxel_at(v, {0, 0, 0}, {1, 2, 3});
  expect_voxel_at(v, {1, 0, 0}, {1, 2.5, 3});
  expect_voxel_at(v, {0, 1, 0}, {0.3, 2, 3});
  expect_voxel_at(v, {0, 0, 1}, {1, 2, 3.9});
}

TEST(VolumeIo, ReadsHandWrittenNrrd) {
  // A first axis of 4 voxels (VTK's reader would take it for vector components), rotated
  // axes, big-endian floats, LPS space.
  std::vector<float> values(24);
  for (int i = 0; i < 24; ++i) values[std::size_t(i)] = 0.5f * float(i) - 3;
  std::string be;
  for (float x : values) {
    std::uint32_t u;
    std::memcpy(&u, &x, 4);
    for (int b = 3; b >= 0; --b) be.push_back(char((u >> (8 * b)) & 0xff));
  }
  write_bytes(file("hand.nrrd"),
              "NRRD0004\n# a comment\ntype: float\ndimension: 3\nspace: left-posterior-superior\nsizes: 4 3 2\n"
              "space directions: (0,0.5,0) (-0.7,0,0) (0,0,0.9)\nkinds: domain domain domain\nendian: big\n"
              "encoding: raw\nspace origin: (1,2,3)\n\n" + be);
  core::Volume v = io::load_volume(file("hand.nrrd"));
  ASSERT_EQ(v.size, Eigen::Vector3i(4, 3, 2));
  for (int i = 0; i < 24; ++i) ASSERT_EQ(v.data[std::size_t(i)], values[std::size_t(i)]);
  EXPECT_LT((v.spacing - Eigen::Vector3d(0.5, 0.7, 0.9)).norm(), 1e-12);
  expect_voxel_at(v, {1, 0, 0}, {1, 2.5, 3});
  expect_voxel_at(v, {0, 1, 0}, {0.3, 2, 3});
  expect_voxel_at(v, {0, 0, 1}, {1, 2, 3.9});

  // The same in RAS space, gzip-compressed, detached data file: x and y negated into LPS.
  std::string little = as_bytes(values), packed(compressBound(uLong(little.size())) + 32, '\0');
  z_stream z{};
  deflateInit2(&z, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  z.next_in = reinterpret_cast<Bytef*>(little.data());
  z.avail_in = uInt(little.size());
  z.next_out = reinterpret_cast<Bytef*>(packed.data());
  z.avail_out = uInt(packed.size());
  ASSERT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  packed.resize(z.total_out);
  deflateEnd(&z);
  write_bytes(file("hand_ras.raw.gz"), packed);
  write_bytes(file("hand_ras.nhdr"),
              "NRRD0005\ntype: float\ndimension: 3\nspace: right-anterior-superior\nsizes: 4 3 2\n"
              "space directions: (0,0.5,0) (-0.7,0,0) (0,0,0.9)\nendian: little\nencoding: gzip\n"
              "space origin: (1,2,3)\ndata file: hand_ras.raw.gz\n");
  v = io::load_volume(file("hand_ras.nhdr"));
  for (int i = 0; i < 24; ++i) ASSERT_EQ(v.data[std::size_t(i)], values[std::size_t(i)]);
  expect_voxel_at(v, {0, 0, 0}, {-1, -2, 3});
  expect_voxel_at(v, {1, 0, 0}, {-1, -2.5, 3});
  expect_voxel_at(v, {0, 1, 0}, {-0.3, -2, 3});

  // "spacings" only, ascii.
  write_bytes(file("hand_ascii.nrrd"),
              "NRRD0001\ntype: short\ndimension: 3\nsizes: 2 2 2\nspacings: 0.25 0.5 2\nencoding: ascii\n\n1 2 3 4\n5 6 7 8\n");
  v = io::load_volume(file("hand_ascii.nrrd"));
  EXPECT_EQ(v.at(1, 1, 1), 8.f);
  EXPECT_EQ(v.at(1, 0, 1), 6.f);
  expect_voxel_at(v, {1, 1, 1}, {0.25, 0.5, 2});
}

TEST(VolumeIo, ReadsHandWrittenInrimage) {
  // INRIMAGE-4: a 256-byte text header (padded with newlines, closed by "##}\n"), then the data.
  auto inr = [](const std::string& fields, const std::string& data) {
    std::string h = "#INRIMAGE-4#{\n" + fields;
    h.append(252 - h.size(), '\n');
    return h + "##}\n" + data;
  };
  std::vector<float> f(24);
  for (int i = 0; i < 24; ++i) f[std::size_t(i)] = float(i) * 1.5f - 2;
  const std::string fields =
      "XDIM=4\nYDIM=3\nZDIM=2\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\nVX=0.5\nVY=0.75\nVZ=2\nTX=1\nTY=-2\nTZ=3.5\n";
  write_bytes(file("hand.inr"), inr(fields, as_bytes(f)));
  core::Volume v = io::load_volume(file("hand.inr"));
  ASSERT_EQ(v.size, Eigen::Vector3i(4, 3, 2));
  for (int i = 0; i < 24; ++i) ASSERT_EQ(v.data[std::size_t(i)], f[std::size_t(i)]);
  EXPECT_LT((v.spacing - Eigen::Vector3d(0.5, 0.75, 2)).norm(), 1e-12);
  expect_voxel_at(v, {0, 0, 0}, {1, -2, 3.5}, 1e-6);
  expect_voxel_at(v, {3, 2, 1}, {2.5, -0.5, 5.5}, 1e-6);

  // 16-bit unsigned, gzip-compressed.
  std::vector<std::uint16_t> u(24);
  for (int i = 0; i < 24; ++i) u[std::size_t(i)] = std::uint16_t(1000 + 37 * i);
  const std::string bytes = inr("XDIM=4\nYDIM=3\nZDIM=2\nVDIM=1\nTYPE=unsigned fixed\nPIXSIZE=16 bits\nCPU=decm\nVX=1\nVY=1\nVZ=1\n", as_bytes(u));
  gzFile g = gzopen(file("hand.inr.gz").c_str(), "wb");
  gzwrite(g, bytes.data(), unsigned(bytes.size()));
  gzclose(g);
  v = io::load_volume(file("hand.inr.gz"));
  ASSERT_EQ(v.size, Eigen::Vector3i(4, 3, 2));
  for (int i = 0; i < 24; ++i) ASSERT_EQ(v.data[std::size_t(i)], float(u[std::size_t(i)]));
}

TEST(VolumeIo, ReadsAHandWrittenNifti) {
  // NIfTI-1: 348-byte header, 4 bytes of extension flags, data at 352. The sform maps
  // (i, j, k) to RAS; volume_io gives LPS (x and y negated). scl_slope/inter are applied.
  std::string h(352, '\0');
  auto put = [&](std::size_t at, auto x) { std::memcpy(&h[at], &x, sizeof x); };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * std::size_t(i), dim[i]);
  put(70, std::int16_t(4));   // DT_INT16
  put(72, std::int16_t(16));  // bitpix
  const float pixdim[8] = {1, 0.5f, 0.7f, 0.9f, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(76 + 4 * std::size_t(i), pixdim[i]);
  put(108, 352.f);  // vox_offset
  put(112, 2.f);    // scl_slope
  put(116, 1.f);    // scl_inter
  put(252, std::int16_t(0));  // qform_code
  put(254, std::int16_t(1));  // sform_code
  const float srow[12] = {0, 0.7f, 0, 10, -0.5f, 0, 0, 20, 0, 0, 0.9f, 30};
  for (int i = 0; i < 12; ++i) put(280 + 4 * std::size_t(i), srow[i]);
  std::memcpy(&h[344], "n+1\0", 4);
  std::vector<std::int16_t> data(24);
  std::iota(data.begin(), data.end(), std::int16_t(-3));
  write_bytes(file("hand.nii"), h + as_bytes(data));
  const core::Volume v = io::load_volume(file("hand.nii"));
  ASSERT_EQ(v.size, Eigen::Vector3i(4, 3, 2));
  for (int i = 0; i < 24; ++i) ASSERT_EQ(v.data[std::size_t(i)], 2.f * float(data[std::size_t(i)]) + 1.f);
  EXPECT_LT((v.spacing - Eigen::Vector3d(0.5, 0.7, 0.9)).norm(), 1e-6);
  for (const Eigen::Vector3d& ijk : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(3, 2, 1)}) {
    const Eigen::Vector3d ras(10 + 0.7 * ijk.y(), 20 - 0.5 * ijk.x(), 30 + 0.9 * ijk.z());
    expect_voxel_at(v, ijk, Eigen::Vector3d(-ras.x(), -ras.y(), ras.z()), 1e-5);
  }
}

// ---------------------------------------------------------------------------------------------

TEST(Volume, TrilinearSampleIsExactOnLinearFields) {
  core::Volume v;
  v.size = Eigen::Vector3i(6, 5, 4);
  v.spacing = Eigen::Vector3d(0.5, 0.8, 1.1);
  v.origin = Eigen::Vector3d(3, -2, 7);
  v.direction = rotation(40, {1, -1, 2});
  const Eigen::Vector3d g(0.3, -1.2, 2.5);
  auto field = [&](const Eigen::Vector3d& p) { return 4.0 + g.dot(p); };
  v.data.resize(std::size_t(v.size.prod()));
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i) v.at(i, j, k) = float(field(v.to_world(Eigen::Vector3d(i, j, k))));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 200; ++t) {
    const Eigen::Vector3d ijk(5 * u(rng), 4 * u(rng), 3 * u(rng));
    const Eigen::Vector3d p = v.to_world(ijk);
    EXPECT_NEAR(v.sample(p), field(p), 2e-5) << ijk.transpose();
  }
  EXPECT_NEAR(v.sample(v.to_world({2, 3, 1})), v.at(2, 3, 1), 1e-6);           // a voxel centre
  EXPECT_NEAR(v.sample(v.to_world({5, 4, 3})), v.at(5, 4, 3), 1e-6);           // the last corner
  EXPECT_EQ(v.sample(v.to_world({-0.01, 1, 1}), -7.0), -7.0);                   // beyond the first
  EXPECT_EQ(v.sample(v.to_world({2, 4.01, 1}), -7.0), -7.0);                    // beyond the last
}

// ---------------------------------------------------------------------------------------------
// Segmentation.

TEST(VolumeToMesh, BallHasTheSphereAreaAndVolume) {
  const double r = 10;
  const Eigen::Matrix3d D = rotation(25, {1, 1, 0});
  const Eigen::Vector3d origin(100, -50, 20), centre = origin + D * Eigen::Vector3d(1, 0.5, -0.25);
  const core::Volume v = balls({{centre, r}}, Eigen::Vector3d::Constant(-13), Eigen::Vector3d::Constant(13), 0.5, D, origin);
  const auto t0 = std::chrono::steady_clock::now();
  const core::TriMesh m = segmentation::volume_to_mesh(v, 50, false, 1.0);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double area = 4 * M_PI * r * r, vol = 4.0 / 3 * M_PI * r * r * r;
  EXPECT_TRUE(io::check_mesh(m).ok());
  EXPECT_EQ(pieces(m), 1u);
  EXPECT_NEAR(m.surface_area() / area, 1, 0.02);
  EXPECT_NEAR(m.signed_volume() / vol, 1, 0.02);  // positive: outward
  // In physical coordinates: every vertex on the sphere about the (rotated, shifted) centre.
  double worst = 0;
  for (const auto& p : m.vertices) worst = std::max(worst, std::abs((p - centre).norm() - r));
  EXPECT_LT(worst, 0.05);
  RecordProperty("area_error", std::to_string(m.surface_area() / area - 1));
  RecordProperty("volume_error", std::to_string(m.signed_volume() / vol - 1));
  std::printf("ball r=10 at 0.5 mm, facet 1 mm: %zu faces, area %+.3f %%, volume %+.3f %%, %.2f s\n", m.faces.size(),
              100 * (m.surface_area() / area - 1), 100 * (m.signed_volume() / vol - 1), s);

  // `below` on the negated volume is the same object.
  core::Volume neg = v;
  for (float& x : neg.data) x = -x;
  const core::TriMesh n = segmentation::volume_to_mesh(neg, -50, true, 1.0);
  EXPECT_TRUE(io::check_mesh(n).ok());
  EXPECT_NEAR(n.signed_volume() / vol, 1, 0.02);
}

TEST(VolumeToMesh, IsDeterministic) {
  const core::Volume v = balls({{{0.3, -0.2, 0.1}, 6}}, Eigen::Vector3d::Constant(-8), Eigen::Vector3d::Constant(8), 0.5,
                               Eigen::Matrix3d::Identity(), {0, 0, 0});
  const core::TriMesh a = segmentation::volume_to_mesh(v, 50, false, 1.0), b = segmentation::volume_to_mesh(v, 50, false, 1.0);
  ASSERT_EQ(a.faces, b.faces);
  ASSERT_EQ(a.vertices, b.vertices);
}

TEST(VolumeToMesh, KeepsEveryPieceAndClosesAtTheBox) {
  // Two separate balls, one of them small, and a third cut by the volume's box.
  const core::Volume v =
      balls({{{-8, 0, 0}, 5}, {{8, 2, 0}, 2.5}, {{0, 0, 12}, 4}}, {-15, -8, -8}, {15, 8, 12}, 0.5, Eigen::Matrix3d::Identity(), {0, 0, 0});
  segmentation::MeshOptions o;
  o.iso = 50;
  o.facet_size_mm = 1.0;
  o.facet_distance_mm = 0.05;  // finer than the default (half a voxel), for the closed-form volume
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);
  EXPECT_TRUE(io::check_mesh(m).ok());
  EXPECT_EQ(pieces(m), 3u);
  const double whole = 4.0 / 3 * M_PI * (125 + 15.625), half = 2.0 / 3 * M_PI * 64;
  EXPECT_NEAR(m.signed_volume() / (whole + half), 1, 0.03);
}

TEST(VolumeToMesh, RefusesWhatCannotBeMeshed) {
  const core::Volume v = balls({{{0, 0, 0}, 3}}, Eigen::Vector3d::Constant(-5), Eigen::Vector3d::Constant(5), 0.5,
                               Eigen::Matrix3d::Identity(), {0, 0, 0});
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, 150, false, 1.0), core::InputError);  // nothing above
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, -1, true, 1.0), core::InputError);    // nothing below
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, 50, false, 0.0), std::invalid_argument);
  core::Volume flat = v;
  flat.size.z() = 1;
  flat.data.resize(std::size_t(flat.size.prod()));
  EXPECT_THROW((void)segmentation::volume_to_mesh(flat, 50, false, 1.0), core::InputError);
}

// ---------------------------------------------------------------------------------------------
// The synthetic egg volumes.

TEST(EggVolume, CtSegmentsToTheEgg) {
  const core::Pose O_T_egg = core::pose_from_vector((core::Vector6d() << 2, -1, 1.5, 10, 20, 30).finished());
  const core::Volume v = phantoms::egg_volume(phantoms::Modality::ct, O_T_egg, 7);
  EXPECT_NEAR(v.spacing.x(), 0.45, 1e-12);
  EXPECT_NEAR(v.sample(O_T_egg.translation()), 120, 45);
  EXPECT_NEAR(v.sample(Eigen::Vector3d(-22, 15, 15)), 20, 45);
  EXPECT_EQ(v.data, phantoms::egg_volume(phantoms::Modality::ct, O_T_egg, 7).data);  // deterministic
  const core::TriMesh m = segmentation::volume_to_mesh(v, phantoms::egg_volume_iso(phantoms::Modality::ct), false, 1.5);
  const core::TriMesh egg = phantoms::egg();
  EXPECT_EQ(pieces(m), 1u);
  EXPECT_NEAR(m.signed_volume() / egg.signed_volume(), 1, 0.02);
  EXPECT_NEAR(m.surface_area() / egg.surface_area(), 1, 0.03);
  // Where the pose puts it: in the egg frame, the egg's bounding box (+-19.5, +-9.x, +-9.x).
  core::TriMesh m_egg = m;
  core::transform(m_egg, O_T_egg.inverse().linear(), O_T_egg.inverse().translation());
  EXPECT_LT((m_egg.bbox_min() - egg.bbox_min()).cwiseAbs().maxCoeff(), 0.3);
  EXPECT_LT((m_egg.bbox_max() - egg.bbox_max()).cwiseAbs().maxCoeff(), 0.3);
}

TEST(EggVolume, UsIsSpeckledAttenuatedAndSeparable) {
  const core::Volume v = phantoms::egg_volume(phantoms::Modality::us);
  EXPECT_NEAR(v.spacing.x(), 0.3, 1e-12);
  const auto [lo, hi] = std::minmax_element(v.data.begin(), v.data.end());
  EXPECT_GE(*lo, 0.f);
  EXPECT_LE(*hi, 255.f);
  // Gel brighter near the probe (y = -17.5) than deep down; the egg above the iso value.
  auto mean_box = [&](const Eigen::Vector3d& c, double half) {
    double s = 0;
    int n = 0;
    for (int k = 0; k < v.size.z(); ++k)
      for (int j = 0; j < v.size.y(); ++j)
        for (int i = 0; i < v.size.x(); ++i)
          if ((v.to_world(Eigen::Vector3d(i, j, k)) - c).cwiseAbs().maxCoeff() < half) s += v.at(i, j, k), ++n;
    return s / n;
  };
  const double shallow = mean_box({-22, -15, 0}, 2), deep = mean_box({-22, 15, 0}, 2), egg = mean_box({0, 0, 0}, 2);
  EXPECT_GT(shallow, deep * 1.2);
  EXPECT_GT(egg, phantoms::egg_volume_iso(phantoms::Modality::us) * 1.4);
  EXPECT_LT(shallow, phantoms::egg_volume_iso(phantoms::Modality::us) * 0.6);
}

// ---------------------------------------------------------------------------------------------

TEST(VolumeIo, BadFilesAreInputErrors) {
  expect_input_error(file("missing.mha"), "missing file");
  write_bytes(file("empty.nrrd"), "");
  expect_input_error(file("empty.nrrd"), "empty file");
  write_bytes(file("garbage.mha"), "this is not a volume\n");
  expect_input_error(file("garbage.mha"), "garbage MetaImage");
  write_bytes(file("garbage.nii"), std::string(400, 'x'));
  expect_input_error(file("garbage.nii"), "garbage NIfTI");
  write_bytes(file("garbage.inr"), "#INRIMAGE-4#{\nXDIM=abc\n");
  expect_input_error(file("garbage.inr"), "garbage INR");
  write_bytes(file("garbage.nrrd"), "NRRD0004\ntype: float\ndimension: 3\n\n");
  expect_input_error(file("garbage.nrrd"), "NRRD without sizes");
  write_bytes(file("volume.xyz"), "hello");
  expect_input_error(file("volume.xyz"), "unsupported extension");

  // Truncated files of every format.
  core::Volume big = small_volume(false, Eigen::Matrix3d::Identity());
  big.size = Eigen::Vector3i(30, 30, 30);
  big.data.resize(27000);
  std::mt19937 rng(1);
  for (float& x : big.data) x = float(rng() % 1000) / 7.f;
  for (const std::string name : {"t.mha", "t.nrrd", "t.nii", "t.nii.gz"}) {
    io::save_volume(file(name), big);
    const std::string bytes = read_bytes(file(name));
    write_bytes(file("cut_" + name), bytes.substr(0, bytes.size() * 2 / 3));
    expect_input_error(file("cut_" + name), "truncated " + name);
  }
  io::save_volume(file("t.mhd"), big);
  const std::string raw = read_bytes(file("t.raw"));
  write_bytes(file("t.raw"), raw.substr(0, raw.size() / 2));
  expect_input_error(file("t.mhd"), "truncated raw data of a .mhd");
  fs::remove(file("t.raw"));
  expect_input_error(file("t.mhd"), ".mhd without its raw file");
  std::string inr = "#INRIMAGE-4#{\nXDIM=30\nYDIM=30\nZDIM=30\nVDIM=1\nTYPE=float\nPIXSIZE=32 bits\nCPU=decm\n";
  inr.append(252 - inr.size(), '\n');
  write_bytes(file("cut.inr"), inr + "##}\n" + std::string(1000, '\0'));
  expect_input_error(file("cut.inr"), "truncated INR");

  EXPECT_THROW(io::save_volume(file("out.inr"), big), core::InputError);      // no INR writer
  EXPECT_THROW(io::save_volume(file("out.vtk"), big), core::InputError);      // unknown extension
  EXPECT_THROW(io::save_volume(file("no_dir/out.mha"), big), core::InputError);
  EXPECT_THROW(io::save_volume(file("empty.mha"), core::Volume{}), core::InputError);
}

// Header fields whose damage the readers would not see (docs/bad-inputs.md): each file is one
// our writer wrote, with one field edited as a flipped byte or a lost line would edit it.
TEST(VolumeIo, DamagedGeometryFieldsAreInputErrors) {
  const core::Volume v = small_volume(false, Eigen::Matrix3d::Identity());
  auto edited = [&](const std::string& name, const std::string& from, const std::string& to) {
    io::save_volume(file(name), v);
    std::string bytes = read_bytes(file(name));
    const std::size_t at = bytes.find(from);
    EXPECT_NE(at, std::string::npos) << from << " not in " << name;
    if (at != std::string::npos) bytes.replace(at, from.size(), to);
    write_bytes(file(name), bytes);
    return file(name);
  };
  // MetaImage: a direction entry near the double range (netlib's SVD inside ITK never ended).
  expect_input_error(edited("huge_direction.mha", "TransformMatrix = 1 0 0", "TransformMatrix = 1 1e308 0"), "huge direction",
                     "axis directions are not orthonormal");
  expect_input_error(edited("orientation.mha", "AnatomicalOrientation = RAI", "AnatomicalOrientation = -inf"), "orientation",
                     "AnatomicalOrientation '-inf'");
  expect_input_error(edited("no_spacing.mha", "ElementSpacing", "Comment"), "no spacing", "no ElementSpacing");  // metaio: 1 mm
  const std::string mhd = edited("extra.mhd", "ElementDataFile = extra.raw\n", "ElementDataFile = extra.raw\nElementType = MET_SHORT\n");
  expect_input_error(mhd, "text after ElementDataFile", "text after ElementDataFile");
  // NRRD: a number teem would read up to a stray character, and a space without directions
  // (teem would take a spacing of 1).
  expect_input_error(edited("origin.nrrd", "space origin: (", "space origin: (1/5,"), "bad origin", "space origin");
  io::save_volume(file("no_directions.nrrd"), v);
  std::string nrrd = read_bytes(file("no_directions.nrrd"));
  const std::size_t line = nrrd.find("space directions:");
  ASSERT_NE(line, std::string::npos);
  nrrd.erase(line, nrrd.find('\n', line) + 1 - line);
  write_bytes(file("no_directions.nrrd"), nrrd);
  expect_input_error(file("no_directions.nrrd"), "no directions", "a space without space directions");
}
