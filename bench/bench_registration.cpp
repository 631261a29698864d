// Benchmarks of whole registrations against the baseline a user would pick instead
// (docs/benchmarks.md): usvs's multi-plane virtual visual servoing against PCL 1.13's ICP
// (point-to-point and point-to-plane, PCL's own loop with one kd-tree query per point, and the
// same loop with batched queries), on the same case, with the per-mesh preparation of each
// (PlaneSlicer against PCL's kd-tree build), and the full interaction matrix alone. Meshes:
// core::blob(20, 0.3, n) as in bench_slicing.cpp. Plus volume to mesh (CGAL Mesh_3) on an
// organ-sized labelled image.
//
// The case: the probe at a known true pose; the intraoperative data are the mesh's exact
// sections there (features for VVS; contour points about 1 500 in all for ICP); the
// registration starts 2.9 mm and 8.1 deg away. Both methods register against the same mesh:
// VVS slices it, ICP matches the contour points to points sampled on it, about one per face,
// with their face normals. Every benchmark reports its final errors (t_err_mm, r_err_deg) as
// counters, so that speed is compared at the accuracy reached.
#include <benchmark/benchmark.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "usvs/core/shapes.hpp"
#include "usvs/features/interaction.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/registration/icp.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace {

using namespace usvs;

const core::Pose kTruth = core::pose_from_vector((core::Vector6d() << 1.0, -1.5, 0.5, 10, -20, 15).finished());
const core::Pose kInit = kTruth * core::pose_from_vector((core::Vector6d() << 2.0, -1.5, 1.5, 4, -3, 6).finished());
constexpr double kContourPoints = 1500;

struct Case {
  core::TriMesh mesh;
  std::unique_ptr<slicing::PlaneSlicer> slicer;
  servo::Desired desired;
  std::vector<Eigen::Vector3d> contour;  // in the probe frame
  std::unique_ptr<registration::IcpTarget> target;
  double target_spacing = 0;

  explicit Case(int n) : mesh(core::blob(20.0, 0.3, n)) {
    slicer = std::make_unique<slicing::PlaneSlicer>(mesh);
    desired = servo::desired_from_pose(*slicer, features::ProbeKind::multi, kTruth);
    std::vector<core::Section> secs;
    double perimeter = 0;
    for (const auto& p : desired.view.planes) {
      secs.push_back(p.section);
      for (const auto& l : p.section.loops)
        for (std::size_t k = 0; k < l.points.size(); ++k) perimeter += (l.points[(k + 1) % l.points.size()] - l.points[k]).norm();
    }
    contour = registration::contour_points_in_probe(secs, perimeter / kContourPoints);
    target_spacing = std::sqrt(mesh.surface_area() / double(mesh.faces.size()));  // about one sample per face
    target = std::make_unique<registration::IcpTarget>(mesh, target_spacing);
  }
};

Case& fixture(int n) {
  static std::map<int, std::unique_ptr<Case>> cache;
  auto& c = cache[n];
  if (!c) c = std::make_unique<Case>(n);
  return *c;
}

void report(benchmark::State& state, const Case& c, const core::Pose& T, double iterations) {
  const core::PoseError e = core::pose_error(T, kTruth);
  state.counters["faces"] = double(c.mesh.faces.size());
  state.counters["t_err_mm"] = e.t_mm;
  state.counters["r_err_deg"] = e.r_deg;
  state.counters["iterations"] = iterations;
}

// As `usvs register` runs it, the preset "vvs-full": extended features then the paper's six,
// full matrix, restarts (unused here: the first attempt converges).
void BM_Registration_Vvs(benchmark::State& state) {
  Case& c = fixture(int(state.range(0)));
  servo::ServoOptions opt = registration::preset("vvs-full").servo;
  opt.keep_history = false;
  registration::RegistrationResult r;
  for (auto _ : state) {
    r = registration::register_vvs(*c.slicer, c.desired, kInit, opt);
    benchmark::DoNotOptimize(r.servo.pose);
  }
  if (!r.servo.success()) state.SkipWithError("VVS did not converge");
  report(state, c, r.servo.pose, r.servo.iterations);
  state.counters["sections"] = double(c.desired.view.planes[0].section.num_segments() +
                                      c.desired.view.planes[1].section.num_segments() +
                                      c.desired.view.planes[2].section.num_segments());
}

// PCL's ICP on the contour points; range(1): 0 point-to-point, 1 point-to-plane; range(2): 1
// batched queries. The kd-tree is built once, in IcpTarget, and passed in.
void BM_Registration_Icp(benchmark::State& state) {
  Case& c = fixture(int(state.range(0)));
  // The presets "icp" and "icp-plane", with a fixed correspondence distance (the preset's is
  // the mesh's diagonal, set by Registration).
  registration::IcpOptions opt = registration::preset(state.range(1) == 1 ? "icp-plane" : "icp").icp;
  opt.batched_queries = state.range(2) == 1;
  opt.max_correspondence_mm = 10;
  registration::IcpResult r;
  for (auto _ : state) {
    r = c.target->register_points(c.contour, kInit, opt);
    benchmark::DoNotOptimize(r.T);
  }
  if (!r.converged) state.SkipWithError("ICP did not converge");
  report(state, c, r.T, r.iterations);
  state.counters["points"] = double(c.contour.size());
  state.counters["target_points"] = double(c.target->size());
}

// The full matrix of the paper's six features from the three sections: the per-plane rows
// (interaction_of, the out-of-plane columns from the normals) and their stacking.
void BM_InteractionFull(benchmark::State& state) {
  Case& c = fixture(int(state.range(0)));
  features::View view;
  features::observe(*c.slicer, features::ProbeKind::multi, kInit, view, false);
  const features::FeatureSet set = features::paper_features(features::ProbeKind::multi);
  for (auto _ : state) {
    for (auto& p : view.planes) p.interaction = features::interaction_of(p.section, p.moments, false);
    Eigen::MatrixXd L = features::interaction_full(view, set);
    benchmark::DoNotOptimize(L.data());
  }
  state.counters["faces"] = double(c.mesh.faces.size());
  state.counters["segments"] = double(view.planes[0].section.num_segments() + view.planes[1].section.num_segments() +
                                      view.planes[2].section.num_segments());
}

// PCL's kd-tree (pcl::search::KdTree, FLANN) over as many points as the ICP target has,
// the preparation ICP needs per mesh; compare with BM_PrepareSlicer.
void BM_PrepareKdTree_Pcl(benchmark::State& state) {
  Case& c = fixture(int(state.range(0)));
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  // The face centroids: one point per face, like the target's samples.
  for (const auto& [a, b, d] : c.mesh.faces) {
    const Eigen::Vector3f p = ((c.mesh.vertices[a] + c.mesh.vertices[b] + c.mesh.vertices[d]) / 3).cast<float>();
    cloud->push_back({p.x(), p.y(), p.z()});
  }
  for (auto _ : state) {
    pcl::search::KdTree<pcl::PointXYZ> tree;
    tree.setInputCloud(cloud);
    benchmark::DoNotOptimize(&tree);
  }
  state.counters["points"] = double(cloud->size());
}

// An organ-sized labelled image (438 x 353 x 165 voxels of 0.8 x 0.8 x 1.5 mm, as CT organ
// masks come): two overlapping ellipsoids (about 190 x 150 x 110 mm in all), meshed at the
// default facet size, as `usvs mesh` does.
void BM_VolumeToMesh_Organ(benchmark::State& state) {
  core::Volume v;
  v.size = {438, 353, 165};
  v.spacing = {0.8, 0.8, 1.5};
  v.data.assign(std::size_t(v.size.prod()), 0.0f);
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const Eigen::Vector3d p = v.to_world(Eigen::Vector3d(i, j, k));
        const Eigen::Vector3d a = (p - Eigen::Vector3d(150, 140, 120)).cwiseQuotient(Eigen::Vector3d(80, 70, 55));
        const Eigen::Vector3d b = (p - Eigen::Vector3d(220, 160, 110)).cwiseQuotient(Eigen::Vector3d(60, 50, 45));
        v.at(i, j, k) = a.squaredNorm() < 1 || b.squaredNorm() < 1 ? 1.0f : 0.0f;
      }
  const double facet = segmentation::default_facet_size(v);
  core::TriMesh m;
  for (auto _ : state) {
    m = segmentation::volume_to_mesh(v, 0.5, false, facet);
    benchmark::DoNotOptimize(m.faces.data());
  }
  state.counters["faces"] = double(m.faces.size());
  state.counters["facet_mm"] = facet;
}

#define USVS_SIZES ->ArgName("n")->Arg(22)->Arg(71)->Arg(224)->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_Registration_Vvs) USVS_SIZES;
BENCHMARK(BM_Registration_Icp)
    ->ArgNames({"n", "plane", "batched"})
    ->ArgsProduct({{22, 71, 224}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_InteractionFull) USVS_SIZES;
BENCHMARK(BM_PrepareKdTree_Pcl) USVS_SIZES;
BENCHMARK(BM_VolumeToMesh_Organ)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
