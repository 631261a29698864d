// Segmentation of real and analytic volumes: an integer iso on an integer image, labels, the
// pieces of a mesh (volumes against closed forms), and the distance to the iso-surface.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/segmentation/mesh_fidelity.hpp"
#include "usvs/segmentation/mesh_pieces.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

using namespace usvs;

namespace {

const std::string kSource = USVS_SOURCE_DIR;

// A volume of `h`-mm voxels over [lo, hi]^3 with `value(p)` at each voxel centre.
template <class F>
core::Volume grid(double lo, double hi, double h, F value) {
  core::Volume v;
  v.size.setConstant(int(std::ceil((hi - lo) / h)) + 1);
  v.spacing.setConstant(h);
  v.origin.setConstant(lo);
  v.data.resize(std::size_t(v.size.prod()));
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) v.at(i, j, k) = float(value(v.to_world(Eigen::Vector3d(i, j, k))));
  return v;
}

// Balls as a grey ramp: 50 on each sphere, 0..100 over 1 mm across it (the iso-50 surface is
// the spheres, up to the trilinear interpolation of the ramp).
core::Volume balls(const std::vector<std::pair<Eigen::Vector3d, double>>& spheres, double lo, double hi, double h) {
  return grid(lo, hi, h, [&](const Eigen::Vector3d& p) {
    double value = 0;
    for (const auto& [c, r] : spheres) value = std::max(value, std::clamp(50 - 100 * ((p - c).norm() - r), 0.0, 100.0));
    return value;
  });
}

double ball_volume(double r) { return 4.0 / 3 * M_PI * r * r * r; }

}  // namespace

// A 12^3 crop of volumes/plus_spine.mha (tests/data/README.md): uint8 values, twelve of them
// equal to 100. Meshed at the integer iso 100 as it is, Mesh_3 stopped on "... is already
// inserted on surface" (its seeding bisects along grid lines onto the samples equal to the
// iso); volume_to_mesh breaks the tie and meshes it.
TEST(IntegerIso, SpineCropMeshesAtAnIsoEqualToVoxelValues) {
  const core::Volume v = io::load_volume(kSource + "/tests/data/spine_crop_12.mha");
  ASSERT_EQ(v.size, Eigen::Vector3i(12, 12, 12));
  ASSERT_GT(std::count(v.data.begin(), v.data.end(), 100.0f), 0);  // the degenerate case
  for (const double facet : {1.0, 0.6}) {
    const core::TriMesh m = segmentation::volume_to_mesh(v, 100, false, facet);
    EXPECT_TRUE(io::check_mesh(m).ok());
    EXPECT_GT(m.signed_volume(), 0);
    segmentation::MeshOptions o;
    o.iso = 100;
    const segmentation::MeshFidelity f = segmentation::mesh_fidelity(v, o, m);
    EXPECT_EQ(f.vertices.unresolved, 0u);
    // On the iso-surface, but for the level's move (under a thousandth of a voxel) and the
    // measure's slack (an upper bound, along the gradient or the normal).
    EXPECT_LT(f.vertices.max_mm, 0.02 * v.spacing.x());
    EXPECT_LT(f.centroids.max_mm, v.spacing.x());  // speckle at the scale of a voxel, facets of two
  }
}

// Integer values everywhere at the iso (a checkerboard of 99/100/101 about a plateau of 100).
TEST(IntegerIso, PlateauAndCheckerboardAtTheIso) {
  const core::Volume v = grid(-6, 6, 1.0, [](const Eigen::Vector3d& p) {
    const double r = p.norm();
    if (r < 2.5) return 200.0;
    if (r < 4.5) return 100.0 + ((int(std::lround(p.x() + p.y() + p.z())) & 1) ? 1.0 : -1.0) * (r > 3.5);
    return 0.0;
  });
  const core::TriMesh m = segmentation::volume_to_mesh(v, 100, false, 1.0);
  EXPECT_TRUE(io::check_mesh(m).ok());
}

// Three-valued noise (0, 50, 100) at the iso 75 halfway between two of them: on a face whose
// corners alternate 50/100/50/100 the bilinear saddle lies exactly on the level and the
// surface crosses itself; the manifold refinement then never ends (it ran past two minutes).
// The level, moved off the grid values (volume_to_mesh), has no such saddle: a closed mesh.
TEST(IntegerIso, HalfwayIsoOnThreeValuedNoiseFinishes) {
  unsigned state = 1;  // a fixed linear congruential sequence: the same volume everywhere
  const core::Volume v = grid(0, 15, 1.0, [&](const Eigen::Vector3d&) {
    state = state * 1103515245u + 12345u;
    return 50.0 * ((state >> 16) % 3);
  });
  segmentation::MeshOptions o;
  o.iso = 75;
  o.max_seconds = 60;  // far above what it takes: a MeshingError, not a hang, if it regresses
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);
  EXPECT_TRUE(io::check_mesh(m).ok());
  EXPECT_GT(m.signed_volume(), 0);
  // On the iso-surface, but for the level's move (vertices, on average).
  EXPECT_LT(segmentation::mesh_fidelity(v, o, m).vertices.mean_mm, 0.01);
}

TEST(Label, MeshesTheVoxelsOfOneLabel) {
  // Labels as in a segmented CT: 0 background, 84 and 85 two touching organs, 127 a third.
  const double r = 6;
  const Eigen::Vector3d a(-7, 0, 0), b(5.5, 0, 0), c(0, 0, 12);
  const core::Volume v = grid(-16, 20, 0.5, [&](const Eigen::Vector3d& p) {
    if ((p - a).norm() < r) return 85.0;
    if ((p - b).norm() < r) return 84.0;
    if ((p - c).norm() < 4) return 127.0;
    return 0.0;
  });
  segmentation::MeshOptions o;
  o.label = 85;
  o.facet_distance_mm = 0.05;  // finer than the default, for the closed-form volumes
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);
  EXPECT_TRUE(io::check_mesh(m).ok());
  // The 1/2 level of the interpolated indicator: the ball, within the voxel staircase.
  EXPECT_NEAR(m.signed_volume() / ball_volume(r), 1, 0.04);
  EXPECT_LT((m.bbox_min() - (a - Eigen::Vector3d::Constant(r))).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT((m.bbox_max() - (a + Eigen::Vector3d::Constant(r))).cwiseAbs().maxCoeff(), 0.5);
  o.label = 127;
  EXPECT_NEAR(segmentation::volume_to_mesh(v, o).signed_volume() / ball_volume(4), 1, 0.05);
  // The iso 50 would take all three organs as one object.
  EXPECT_GT(segmentation::volume_to_mesh(v, 50, false, 1.0).signed_volume(), 1.9 * ball_volume(r));

  o.label = 86;  // absent
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, o), core::InputError);
  o.iso = 50;  // both
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, o), core::InputError);
  o = {};  // neither
  EXPECT_THROW((void)segmentation::volume_to_mesh(v, o), core::InputError);
}

TEST(Pieces, LargestFractionAllAgainstClosedForms) {
  const double r1 = 6, r2 = 3;
  const core::Volume v = balls({{{-6, 0, 0}, r1}, {{7, 0, 0}, r2}}, -13, 13, 0.5);
  segmentation::MeshOptions o;
  o.iso = 50;
  o.facet_size_mm = 1.0;
  o.facet_distance_mm = 0.05;  // finer than the default, for the closed-form volumes
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);
  const double v1 = ball_volume(r1), v2 = ball_volume(r2);  // v2 / v1 = 1/8

  segmentation::PiecesReport r;
  const core::TriMesh largest = segmentation::keep_pieces(m, segmentation::KeepPieces::largest(), &r);
  EXPECT_EQ(r.pieces, 2u);
  EXPECT_EQ(r.kept, 1u);
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_NEAR(r.kept_mm3 / v1, 1, 0.02);
  EXPECT_NEAR(r.dropped_mm3 / v2, 1, 0.05);  // six voxels across
  EXPECT_NEAR(r.largest_mm3 / v1, 1, 0.02);
  EXPECT_TRUE(io::check_mesh(largest).ok());
  EXPECT_NEAR(largest.signed_volume(), r.kept_mm3, 1e-6 * v1);
  EXPECT_LT(largest.bbox_max().x(), 0.5);  // the ball at x = -6

  (void)segmentation::keep_pieces(m, segmentation::KeepPieces::above(0.05), &r);  // 1/8 > 0.05
  EXPECT_EQ(r.kept, 2u);
  EXPECT_EQ(r.dropped, 0u);
  (void)segmentation::keep_pieces(m, segmentation::KeepPieces::above(0.2), &r);  // 1/8 < 0.2
  EXPECT_EQ(r.kept, 1u);
  EXPECT_NEAR(r.dropped_mm3 / v2, 1, 0.05);  // six voxels across
  const core::TriMesh all = segmentation::keep_pieces(m, segmentation::KeepPieces::all(), &r);
  EXPECT_EQ(all.faces.size(), m.faces.size());
  EXPECT_NEAR(r.kept_mm3 / (v1 + v2), 1, 0.02);
}

TEST(Pieces, ACavityGoesWithItsSolid) {
  // A hollow ball (r 3 to 7) and a speck beside it.
  const core::Volume v = grid(-11, 11, 0.5, [](const Eigen::Vector3d& p) {
    const double d = p.norm(), e = (p - Eigen::Vector3d(9, 0, 0)).norm();
    const double value = std::clamp(50 - 100 * std::max(d - 7, 3 - d), 0.0, 100.0);  // the shell
    return std::max(value, std::clamp(50 - 100 * (e - 1.0), 0.0, 100.0));             // the speck
  });
  segmentation::MeshOptions o;
  o.iso = 50;
  o.facet_size_mm = 0.7;
  o.facet_distance_mm = 0.035;  // finer than the default, for the closed-form volumes
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);
  segmentation::PiecesReport r;
  const core::TriMesh kept = segmentation::keep_pieces(m, segmentation::KeepPieces::largest(), &r);
  EXPECT_EQ(r.pieces, 2u);  // the shell with its cavity, the speck
  EXPECT_EQ(r.cavities, 1u);
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_NEAR(r.largest_mm3 / (ball_volume(7) - ball_volume(3)), 1, 0.02);
  EXPECT_NEAR(r.dropped_mm3 / ball_volume(1.0), 1, 0.2);  // four voxels across: the trilinear ramp cuts it
  EXPECT_TRUE(io::check_mesh(kept).ok());
  EXPECT_NEAR(kept.signed_volume() / (ball_volume(7) - ball_volume(3)), 1, 0.02);
}

TEST(Pieces, ParsesTheRule) {
  EXPECT_EQ(segmentation::parse_keep_pieces("all").mode, segmentation::KeepPieces::Mode::all);
  EXPECT_EQ(segmentation::parse_keep_pieces("largest").mode, segmentation::KeepPieces::Mode::largest);
  EXPECT_DOUBLE_EQ(segmentation::parse_keep_pieces("0.05").fraction, 0.05);
  EXPECT_DOUBLE_EQ(segmentation::parse_keep_pieces("1").fraction, 1.0);
  for (const char* bad : {"", "0", "-0.1", "1.5", "nan", "big", "0.05x"})
    EXPECT_THROW((void)segmentation::parse_keep_pieces(bad), core::InputError) << bad;
}

TEST(Fidelity, BelowHalfAVoxelAndMeasuresAKnownOffset) {
  const double r = 8, h = 0.5;
  const core::Volume v = balls({{{0.3, -0.2, 0.1}, r}}, -11, 11, h);
  segmentation::MeshOptions o;
  o.iso = 50;
  const core::TriMesh m = segmentation::volume_to_mesh(v, o);  // default criteria
  const segmentation::MeshFidelity f = segmentation::mesh_fidelity(v, o, m);
  EXPECT_DOUBLE_EQ(f.voxel_mm, h);
  EXPECT_EQ(f.vertices.points, m.vertices.size());
  EXPECT_EQ(f.centroids.points, m.faces.size());
  EXPECT_EQ(f.vertices.unresolved + f.centroids.unresolved, 0u);
  EXPECT_LT(f.vertices.max_mm, 1e-3);
  EXPECT_LT(f.centroids.max_mm, 0.5 * h);
  // The measure itself: the mesh pushed out radially by 0.4 mm is 0.4 mm off the surface (the
  // iso-surface is the sphere to within the trilinear error, a few hundredths of a mm here).
  core::TriMesh out = m;
  const Eigen::Vector3d c(0.3, -0.2, 0.1);
  for (auto& p : out.vertices) p = c + (p - c) * (1 + 0.4 / (p - c).norm());
  const segmentation::MeshFidelity g = segmentation::mesh_fidelity(v, o, out);
  EXPECT_NEAR(g.vertices.mean_mm, 0.4, 0.03);
  EXPECT_NEAR(g.vertices.max_mm, 0.4, 0.05);
}
