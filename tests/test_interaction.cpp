// Interaction matrices against finite differences of the features (interaction-matrix.md §6).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "usvs/core/shapes.hpp"
#include "usvs/features/probe.hpp"

using namespace usvs;
using features::ProbeKind;

namespace {

core::Pose random_pose(std::mt19937& g, double t, double r_deg) {
  std::uniform_real_distribution<double> u(-1, 1);
  core::Vector6d p;
  p << t * u(g), t * u(g), t * u(g), r_deg * u(g), r_deg * u(g), r_deg * u(g);
  return core::pose_from_vector(p);
}

Eigen::VectorXd features_at(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& T, const features::FeatureSet& set) {
  features::View v;
  features::observe(slicer, kind, T, v, false);
  EXPECT_LT(v.missing, 0);
  return features::feature_vector(v, set);
}

// Central differences of s along each probe twist direction, T <- T exp(h e_j).
Eigen::MatrixXd fd_jacobian(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& T, const features::FeatureSet& set,
                            double h_t, double h_r) {
  Eigen::MatrixXd J(set.size(), 6);
  for (int j = 0; j < 6; ++j) {
    const double h = j < 3 ? h_t : h_r;
    core::Vector6d e = core::Vector6d::Zero();
    e(j) = h;
    const Eigen::VectorXd sp = features_at(slicer, kind, T * core::exp_se3(e), set);
    const Eigen::VectorXd sm = features_at(slicer, kind, T * core::exp_se3(-e), set);
    J.col(j) = features::feature_error(set, sp, sm) / (2 * h);
  }
  return J;
}

// max over rows of |L - J| / max |row of J|
double row_relative_error(const Eigen::MatrixXd& L, const Eigen::MatrixXd& J) {
  double worst = 0;
  for (int i = 0; i < L.rows(); ++i)
    worst = std::max(worst, (L.row(i) - J.row(i)).cwiseAbs().maxCoeff() / std::max(1e-12, J.row(i).cwiseAbs().maxCoeff()));
  return worst;
}

struct Case {
  const char* name;
  core::TriMesh mesh;
};

std::vector<Case> asymmetric_meshes() {
  core::TriMesh egg = core::mapped_sphere(24, [](const Eigen::Vector3d& u) -> Eigen::Vector3d {
    return Eigen::Vector3d(19.5 * u.x(), 9 * u.y() * (1 + 0.25 * u.x()), 9 * u.z() * (1 + 0.25 * u.x()));
  });
  return {{"blob", core::blob(15, 0.3, 24)}, {"egg", egg}, {"blob_coarse", core::blob(12, 0.4, 10)}};
}

}  // namespace

// The full matrix is the exact derivative of the mesh's section features (both probes, all
// feature rows of the paper), to 1e-5 of each row's largest entry at steps of 1e-5 mm / rad.
TEST(Interaction, FullMatrixMatchesFiniteDifferences) {
  std::mt19937 g(3);
  for (auto& c : asymmetric_meshes()) {
    slicing::PlaneSlicer slicer(c.mesh);
    for (ProbeKind kind : {ProbeKind::multi, ProbeKind::single})
      for (int k = 0; k < 6; ++k) {
        const core::Pose T = random_pose(g, 3, 30);
        const features::FeatureSet set = features::paper_features(kind);
        features::View v;
        features::observe(slicer, kind, T, v);
        ASSERT_LT(v.missing, 0);
        const Eigen::MatrixXd L = features::interaction_full(v, set);
        double err = row_relative_error(L, fd_jacobian(slicer, kind, T, set, 1e-5, 1e-5));
        if (err > 1e-5) err = row_relative_error(L, fd_jacobian(slicer, kind, T, set, 1e-6, 1e-6));  // a vertex crossing?
        EXPECT_LT(err, 1e-5) << c.name << (kind == ProbeKind::multi ? " multi" : " single") << " pose " << k << "\nL=\n"
                             << L << "\nFD=\n"
                             << fd_jacobian(slicer, kind, T, set, 1e-6, 1e-6);
      }
  }
}

// The rows the paper leaves out (areas, phi1, the other centroid coordinates) are exact too.
TEST(Interaction, ExtendedRowsMatchFiniteDifferences) {
  std::mt19937 g(5);
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  features::FeatureSet set = features::extended_features();
  for (int p = 0; p < 3; ++p) set.push_back({p, features::Feature::phi1});
  for (int k = 0; k < 5; ++k) {
    const core::Pose T = random_pose(g, 3, 30);
    features::View v;
    features::observe(slicer, ProbeKind::multi, T, v);
    const Eigen::MatrixXd L = features::interaction_full(v, set);
    double err = row_relative_error(L, fd_jacobian(slicer, ProbeKind::multi, T, set, 1e-5, 1e-5));
    if (err > 1e-5) err = row_relative_error(L, fd_jacobian(slicer, ProbeKind::multi, T, set, 1e-6, 1e-6));
    EXPECT_LT(err, 1e-5) << "pose " << k;
  }
}

// A smooth ellipsoid, finely meshed: the mesh's L approaches the smooth surface's, here
// measured by finite differences at a step much larger than the facets (0.2 mm vs 0.5 mm edges).
TEST(Interaction, FineEllipsoidCloseToSmoothDerivative) {
  slicing::PlaneSlicer slicer(core::ellipsoid(20, 11, 8, 64));
  const core::Pose T = core::pose_from_vector((core::Vector6d() << 2, -1, 1.5, 12, -8, 20).finished());
  const features::FeatureSet set = features::paper_features(ProbeKind::multi);
  features::View v;
  features::observe(slicer, ProbeKind::multi, T, v);
  const Eigen::MatrixXd L = features::interaction_full(v, set);
  EXPECT_LT(row_relative_error(L, fd_jacobian(slicer, ProbeKind::multi, T, set, 0.2, 0.01)), 2e-2);
}

// Sphere of radius R centred at probe-frame z = c: a = pi (R^2 - c^2), da/dt = 2 pi c vz.
TEST(Interaction, SphereAreaRate) {
  const double R = 10, c = 4;
  slicing::PlaneSlicer slicer(core::mapped_sphere(90, [&](const Eigen::Vector3d& u) -> Eigen::Vector3d { return R * u; }));
  core::Pose T = core::Pose::Identity();
  T.translation() = Eigen::Vector3d(0.3, -0.2, -c);  // sphere centre at probe z = +c
  features::View v;
  features::observe(slicer, ProbeKind::single, T, v);
  const features::Row6 La = v.planes[0].interaction.area;
  EXPECT_NEAR(La(2), 2 * M_PI * c, 2 * M_PI * c * 2e-3);
  EXPECT_NEAR(La(0), 0, 1e-9);
  EXPECT_NEAR(La(1), 0, 1e-9);
  EXPECT_NEAR(La(5), 0, 1e-9);
}

// The out-of-plane terms need an oriented contour, not oriented normals.
TEST(Interaction, FlippingNormalsLeavesLUnchanged) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 16));
  features::View v;
  features::observe(slicer, ProbeKind::multi, core::pose_from_vector((core::Vector6d() << 1, 2, -1, 5, 10, -15).finished()), v);
  std::vector<core::Section> flipped;
  for (auto& p : v.planes) {
    flipped.push_back(p.section);
    for (auto& l : flipped.back().loops)
      for (auto& n : l.normals) n = -n;
  }
  features::View w;
  features::observe_sections(ProbeKind::multi, flipped, w);
  const auto set = features::paper_features(ProbeKind::multi);
  EXPECT_EQ((features::interaction_full(v, set) - features::interaction_full(w, set)).norm(), 0.0);
}

// Reversing every contour flips the sign of every moment: the bug the orientation rules prevent.
TEST(Interaction, ReversingContoursFlipsMoments) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 16));
  core::Section s = slicer.slice(core::Pose::Identity());
  const moments::Moments a = moments::moments_of(s);
  for (auto& l : s.loops) std::reverse(l.points.begin(), l.points.end());
  const moments::Moments b = moments::moments_of(s);
  for (int i = 0; i <= 3; ++i)
    for (int j = 0; i + j <= 3; ++j) EXPECT_NEAR(b.m[i][j], -a.m[i][j], 1e-9 * std::abs(a.m[i][j]) + 1e-9);
}

// The simplified matrix built in code against its closed form (interaction-matrix.md §5):
// rows [-1 0 0 0 0 yg0; 0 -1 0 0 0 -xg0; 0 0 -1 -yg1 0 0; 0 0 0 1 0 0; 0 0 0 0 1 0; 0 0 0 0 0 -1].
TEST(Interaction, SimplifiedMatrixClosedForm) {
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 16));
  features::View v;
  features::observe(slicer, ProbeKind::multi, core::pose_from_vector((core::Vector6d() << 2, 1, -1, 10, 5, -20).finished()), v);
  const auto& f0 = v.planes[0].features;
  const auto& f1 = v.planes[1].features;
  Eigen::MatrixXd expected(6, 6);
  expected << -1, 0, 0, 0, 0, f0.yg, 0, -1, 0, 0, 0, -f0.xg, 0, 0, -1, -f1.yg, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0,
      0, 0, 0, 0, 0, -1;
  EXPECT_LT((features::interaction_simplified(v, features::paper_features(ProbeKind::multi)) - expected).norm(), 1e-12);
}

// Near the goal the simplified law is locally stable: Re eig(L_true * pinv(L_simplified)) > 0.
TEST(Interaction, SimplifiedLawLocallyStable) {
  std::mt19937 g(11);
  slicing::PlaneSlicer slicer(core::blob(15, 0.3, 24));
  const auto set = features::paper_features(ProbeKind::multi);
  for (int k = 0; k < 10; ++k) {
    features::View v;
    features::observe(slicer, ProbeKind::multi, random_pose(g, 2, 15), v);
    const Eigen::MatrixXd P = features::interaction_full(v, set) *
                              features::interaction_simplified(v, set).completeOrthogonalDecomposition().pseudoInverse();
    const Eigen::VectorXcd ev = P.eigenvalues();
    EXPECT_GT(ev.real().minCoeff(), 0) << "pose " << k << ": " << ev.transpose();
  }
}
