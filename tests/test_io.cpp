// Mesh files: round trips through every writable format, hand-written ASCII STL, re-orientation
// of inside-out meshes, and bad input (each an InputError naming the file).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <unistd.h>

#include "usvs/core/errors.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/slicing/plane_slicer.hpp"

using namespace usvs;
using core::TriMesh;
using Eigen::Vector3d;
namespace fs = std::filesystem;

namespace {

class MeshIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("usvs_test_io_" + std::to_string(::getpid()) + "_" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TriMesh octahedron(double s) {
  TriMesh m;
  m.vertices = {{s, 0, 0}, {-s, 0, 0}, {0, s, 0}, {0, -s, 0}, {0, 0, s}, {0, 0, -s}};
  m.faces = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

// Features of the three probe planes at a pose that cuts the test meshes with every plane.
std::vector<features::PlaneFeatures> features_at(const TriMesh& m, const core::Pose& T) {
  slicing::PlaneSlicer slicer(m);
  features::View v;
  features::observe(slicer, features::ProbeKind::multi, T, v, false);
  EXPECT_EQ(v.missing, -1);
  std::vector<features::PlaneFeatures> f;
  for (const auto& p : v.planes) f.push_back(p.features);
  return f;
}

// Relative to the size of the object L: centroid in mm, area in mm^2, angle in rad, phi1 unitless.
void expect_same_features(const std::vector<features::PlaneFeatures>& a, const std::vector<features::PlaneFeatures>& b, double L,
                          double rel, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].xg, b[i].xg, rel * L) << what << " plane " << i;
    EXPECT_NEAR(a[i].yg, b[i].yg, rel * L) << what << " plane " << i;
    EXPECT_NEAR(a[i].area, b[i].area, rel * std::abs(b[i].area)) << what << " plane " << i;
    EXPECT_NEAR(features::fold_angle(a[i].alpha - b[i].alpha), 0, rel * 10) << what << " plane " << i;
    EXPECT_NEAR(a[i].phi1, b[i].phi1, rel * std::abs(b[i].phi1) * 10) << what << " plane " << i;
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Expects load_mesh(path) to throw an InputError whose message names the file (and, when given,
// contains `also`).
void expect_input_error(const std::string& path, const std::string& also = "") {
  try {
    (void)io::load_mesh(path);
    ADD_FAILURE() << "no error for " << path;
  } catch (const core::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << "message does not name the file: " << msg;
    if (!also.empty()) {
      EXPECT_NE(msg.find(also), std::string::npos) << msg;
    }
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an InputError for " << path << ": " << e.what();
  }
}

const core::Pose kPose = core::pose_from_vector((core::Vector6d() << 1.5, -2, 0.7, 12, -25, 40).finished());

}  // namespace

TEST_F(MeshIo, RoundTripInEveryFormatKeepsFeatures) {
  const TriMesh mesh = core::blob(20, 0.3, 12);
  ASSERT_TRUE(io::check_mesh(mesh).ok());
  const auto ref = features_at(mesh, kPose);
  const double L = 40;
  for (const char* ext : {".ply", ".stl", ".obj", ".off"}) {
    SCOPED_TRACE(ext);
    const std::string p = path(std::string("blob") + ext);
    io::save_mesh(p, mesh);
    EXPECT_FALSE(fs::exists(p + ".tmp"));
    const TriMesh back = io::load_mesh(p);
    EXPECT_EQ(back.vertices.size(), mesh.vertices.size());  // STL's unshared corners joined again
    EXPECT_EQ(back.faces.size(), mesh.faces.size());
    EXPECT_TRUE(io::check_mesh(back).ok());
    EXPECT_NEAR(back.signed_volume(), mesh.signed_volume(), 1e-6 * mesh.signed_volume());
    // Binary PLY and STL hold floats: each coordinate moves by up to 2^-24 relative.
    double moved = 0;
    for (const auto& v : back.vertices) {
      double best = 1e300;
      for (const auto& w : mesh.vertices) best = std::min(best, (v - w).squaredNorm());
      moved = std::max(moved, std::sqrt(best));
    }
    EXPECT_LT(moved, 1e-5) << "largest vertex move " << moved << " mm";
    const auto got = features_at(back, kPose);
    expect_same_features(got, ref, L, 1e-6, ext);
    double d_xy = 0, d_area = 0, d_alpha = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      d_xy = std::max({d_xy, std::abs(got[i].xg - ref[i].xg), std::abs(got[i].yg - ref[i].yg)});
      d_area = std::max(d_area, std::abs(got[i].area - ref[i].area) / ref[i].area);
      d_alpha = std::max(d_alpha, std::abs(features::fold_angle(got[i].alpha - ref[i].alpha)));
    }
    std::printf("%s: largest vertex move %.3g mm; feature changes: centroid %.3g mm, area %.3g rel, alpha %.3g rad\n", ext, moved, d_xy,
                d_area, d_alpha);
  }
}

TEST_F(MeshIo, OffRoundTripKeepsCoordinates) {
  const TriMesh mesh = core::blob(20, 0.3, 8);
  io::save_mesh(path("b.off"), mesh);
  const TriMesh back = io::load_mesh(path("b.off"));
  ASSERT_EQ(back.vertices.size(), mesh.vertices.size());
  // Assimp may reorder vertices; OFF is written with 17 digits.
  std::vector<std::array<double, 3>> a, b;
  for (const auto& v : mesh.vertices) a.push_back({v.x(), v.y(), v.z()});
  for (const auto& v : back.vertices) b.push_back({v.x(), v.y(), v.z()});
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  // Assimp's ai_real is float unless built for double: accept either, but say which.
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a[i][k] - b[i][k]));
  EXPECT_LT(worst, 1e-5);
  std::printf("OFF round trip: largest coordinate change %.3g mm\n", worst);
}

TEST_F(MeshIo, ReadsHandWrittenAsciiStl) {
  // An octahedron of "radius" 10 as ASCII STL: 8 facets, 24 corners, 6 distinct vertices.
  const TriMesh oct = octahedron(10);
  std::string text = "solid octahedron\n";
  for (std::size_t f = 0; f < oct.faces.size(); ++f) {
    const Vector3d n = oct.face_normal(f);
    text += "  facet normal " + std::to_string(n.x()) + " " + std::to_string(n.y()) + " " + std::to_string(n.z()) + "\n    outer loop\n";
    for (int v : oct.faces[f]) {
      const Vector3d& x = oct.vertices[v];
      text += "      vertex " + std::to_string(x.x()) + " " + std::to_string(x.y()) + " " + std::to_string(x.z()) + "\n";
    }
    text += "    endloop\n  endfacet\n";
  }
  text += "endsolid octahedron\n";
  write_text(path("oct.stl"), text);
  const TriMesh m = io::load_mesh(path("oct.stl"));
  EXPECT_EQ(m.vertices.size(), 6u);
  EXPECT_EQ(m.faces.size(), 8u);
  EXPECT_TRUE(io::check_mesh(m).ok());
  EXPECT_NEAR(m.signed_volume(), 4.0 / 3 * 1000, 1e-9);  // |x| + |y| + |z| <= s: 4 s^3 / 3
  EXPECT_NEAR(m.surface_area(), 8 * std::sqrt(3.0) / 4 * 200, 1e-9);  // 8 equilateral faces of edge s sqrt(2)
  // The probe at the identity sees z = 0, x = 0, y = 0: three squares of area 2 s^2.
  const auto f = features_at(m, core::Pose::Identity());
  for (const auto& p : f) {
    EXPECT_NEAR(p.area, 200, 1e-9);
    EXPECT_NEAR(p.xg, 0, 1e-12);
    EXPECT_NEAR(p.yg, 0, 1e-12);
  }
  expect_same_features(features_at(m, kPose), features_at(oct, kPose), 20, 1e-12, "ascii stl");
}

TEST_F(MeshIo, InsideOutMeshIsTurnedOutward) {
  TriMesh mesh = core::blob(20, 0.3, 8);
  const double volume = mesh.signed_volume();
  ASSERT_GT(volume, 0);
  core::flip_faces(mesh);
  ASSERT_LT(mesh.signed_volume(), 0);
  for (const char* ext : {".ply", ".off", ".stl"}) {
    SCOPED_TRACE(ext);
    io::save_mesh(path(std::string("inside_out") + ext), mesh);
    const TriMesh back = io::load_mesh(path(std::string("inside_out") + ext));
    EXPECT_NEAR(back.signed_volume(), volume, 1e-6 * volume);
    EXPECT_TRUE(io::check_mesh(back).ok());
  }
  // A hollow ball written entirely inside out: the outer shell is turned outward and the
  // cavity inward, so the volume is the shell's and a section through it is a ring.
  TriMesh hollow = core::geodesic_sphere(8);
  core::transform(hollow, 20 * Eigen::Matrix3d::Identity(), Vector3d::Zero());
  TriMesh cavity = core::geodesic_sphere(6);
  core::transform(cavity, 10 * Eigen::Matrix3d::Identity(), Vector3d(1, 0, 0));
  const double v_outer = hollow.signed_volume(), v_inner = cavity.signed_volume();
  core::append(hollow, cavity);  // both outward: wrong for the cavity
  io::save_mesh(path("hollow.off"), hollow);
  const TriMesh back = io::load_mesh(path("hollow.off"));
  EXPECT_NEAR(back.signed_volume(), v_outer - v_inner, 1e-6 * v_outer);
  slicing::PlaneSlicer slicer(back);
  const core::Section s = slicer.slice(core::Pose::Identity());
  ASSERT_EQ(s.loops.size(), 2u);
  const double a = moments::moments_of(s).area();
  EXPECT_GT(a, 0.95 * M_PI * (400 - 100));
  EXPECT_LT(a, M_PI * (400 - 100) * 1.01);
}

TEST_F(MeshIo, MissingEmptyAndGarbageFilesAreInputErrors) {
  expect_input_error(path("no_such_mesh.ply"), "no such file");
  write_text(path("empty.stl"), "");
  expect_input_error(path("empty.stl"), "empty");
  std::mt19937 g(1);
  std::string garbage(4000, '\0');
  for (auto& c : garbage) c = char(g() & 0xff);
  for (const char* ext : {".ply", ".stl", ".obj", ".off", ".xyz"}) {
    SCOPED_TRACE(ext);
    write_text(path(std::string("garbage") + ext), garbage);
    expect_input_error(path(std::string("garbage") + ext));
    write_text(path(std::string("text") + ext), "this is not a mesh\n");
    expect_input_error(path(std::string("text") + ext));
  }
  // A directory is not a mesh file either.
  fs::create_directories(path("a_directory.ply"));
  expect_input_error(path("a_directory.ply"));
}

TEST_F(MeshIo, OpenAndNonManifoldMeshesAreInputErrors) {
  TriMesh open = core::geodesic_sphere(4);
  open.faces.erase(open.faces.begin() + 7);
  io::save_mesh(path("open.ply"), open);
  expect_input_error(path("open.ply"), "not closed (3 border edges)");
  io::save_mesh(path("open.off"), open);
  expect_input_error(path("open.off"), "not closed");
  // Two octahedra |x| + |y| + |z| <= 1 and |x - 1| + |y - 1| + |z| <= 1 touch along the edge
  // (1, 0, 0) - (0, 1, 0), which then has four faces: not manifold.
  TriMesh two = octahedron(1);
  TriMesh other = octahedron(1);
  core::transform(other, Eigen::Matrix3d::Identity(), Vector3d(1, 1, 0));
  core::append(two, other);
  core::weld_vertices(two);
  ASSERT_EQ(two.vertices.size(), 10u);
  EXPECT_EQ(io::check_mesh(two).nonmanifold_edges, 1u);
  io::save_mesh(path("edge_shared.off"), two);
  expect_input_error(path("edge_shared.off"), "not manifold");
  // Touching at a vertex only: the faces around it cannot be oriented as one surface.
  TriMesh pair = octahedron(1);
  TriMesh third = octahedron(1);
  core::transform(third, Eigen::Matrix3d::Identity(), Vector3d(2, 0, 0));
  core::append(pair, third);
  core::weld_vertices(pair);
  ASSERT_EQ(pair.vertices.size(), 11u);
  EXPECT_TRUE(io::check_mesh(pair).ok());  // every edge is fine; the vertex is not
  io::save_mesh(path("vertex_shared.off"), pair);
  expect_input_error(path("vertex_shared.off"));
}

TEST(CheckMesh, CountsFaults) {
  const TriMesh closed = core::geodesic_sphere(4);
  EXPECT_TRUE(io::check_mesh(closed).ok());
  // One face removed: its three edges are border edges.
  TriMesh one = closed;
  one.faces.erase(one.faces.begin());
  EXPECT_EQ(io::check_mesh(one).border_edges, 3u);
  EXPECT_FALSE(io::check_mesh(one).ok());
  // Two faces that share an edge: 3 + 3 - 2 (the shared edge has no face left).
  TriMesh adjacent = closed;
  const auto f0 = adjacent.faces[0];
  int neighbour = -1;
  for (std::size_t f = 1; f < adjacent.faces.size() && neighbour < 0; ++f) {
    int common = 0;
    for (int a : adjacent.faces[f])
      for (int b : f0) common += a == b;
    if (common == 2) neighbour = int(f);
  }
  ASSERT_GT(neighbour, 0);
  adjacent.faces.erase(adjacent.faces.begin() + neighbour);
  adjacent.faces.erase(adjacent.faces.begin());
  EXPECT_EQ(io::check_mesh(adjacent).border_edges, 4u);
  // Two faces far apart: six border edges.
  TriMesh apart = closed;
  const Vector3d c0 = apart.vertices[apart.faces[0][0]];
  std::size_t far = 0;
  for (std::size_t f = 0; f < apart.faces.size(); ++f)
    if ((apart.vertices[apart.faces[f][0]] + c0).norm() < 0.3) far = f;  // near the antipode
  ASSERT_GT(far, 0u);
  apart.faces.erase(apart.faces.begin() + far);
  apart.faces.erase(apart.faces.begin());
  EXPECT_EQ(io::check_mesh(apart).border_edges, 6u);
  // A face given twice: each of its edges has three faces.
  TriMesh twice = closed;
  twice.faces.push_back(twice.faces[5]);
  EXPECT_EQ(io::check_mesh(twice).nonmanifold_edges, 3u);
  EXPECT_EQ(io::check_mesh(twice).border_edges, 0u);
  // One face turned: its three edges run the same way in both their faces.
  TriMesh turned = closed;
  std::swap(turned.faces[9][1], turned.faces[9][2]);
  EXPECT_EQ(io::check_mesh(turned).misoriented_edges, 3u);
  EXPECT_EQ(io::check_mesh(turned).border_edges, 0u);
  // A degenerate face (a repeated vertex).
  TriMesh degenerate = closed;
  degenerate.faces.push_back({1, 1, 2});
  EXPECT_EQ(io::check_mesh(degenerate).degenerate_faces, 1u);
  // The whole mesh inside out is still consistent (orientation is global, not per edge).
  TriMesh flipped = closed;
  core::flip_faces(flipped);
  EXPECT_TRUE(io::check_mesh(flipped).ok());
  // The torus and a hollow ball are closed too.
  EXPECT_TRUE(io::check_mesh(core::torus(20, 6, 24, 12)).ok());
}

TEST_F(MeshIo, SaveRejectsUnknownExtension) {
  EXPECT_THROW(io::save_mesh(path("mesh.xyz"), octahedron(1)), core::InputError);
  EXPECT_FALSE(fs::exists(path("mesh.xyz")));
}
