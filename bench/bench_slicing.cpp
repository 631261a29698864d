// Benchmarks of the multi-plane section pipeline (docs/benchmarks.md):
//   usvs's PlaneSlicer + moments against CGAL's Polygon_mesh_slicer + the same moments, for
//   three planes (US0, US1, US2) and for US0 alone, one full servo iteration, and the
//   per-mesh preparation of PlaneSlicer (and, for reference, three planes along a smooth path
//   of small steps). Meshes: core::blob(20, 0.3, n), 20 n^2 faces, for
//   n = 22, 71, 224 (about 10k, 100k and 1M faces). The probe pose moves every iteration: it
//   cycles through 64 random poses near the blob's centre, at each of which all three planes
//   cut the object. Before any timing, the usvs and CGAL sections are checked to agree at
//   every pose (same number of loops, same area to 1e-9 relative); the program aborts if not.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "slicing/cgal_reference_slicer.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/moments/contour_moments.hpp"
#include "usvs/servo/control_law.hpp"
#include "usvs/servo/servo_loop.hpp"
#include "usvs/slicing/plane_slicer.hpp"

namespace {

using namespace usvs;

constexpr int kNumPoses = 64;
constexpr double kMaxOffsetMm = 3.0;    // probe origin within +-3 mm of the blob centre, per axis
constexpr double kMaxAngleDeg = 45.0;   // rotation away from the identity, about a random axis
constexpr double kLambda = 0.5;
constexpr int kPathLength = 256;

[[noreturn]] void fail(const char* what, int n, int pose, int plane, double a, double b) {
  std::fprintf(stderr, "usvs_bench: usvs and CGAL sections disagree (%s) for blob n=%d, pose %d, plane %s: %.17g vs %.17g\n",
               what, n, pose, features::plane_name(plane), a, b);
  std::abort();
}

struct Fixture {
  int n = 0;
  core::TriMesh mesh;
  std::unique_ptr<slicing::PlaneSlicer> slicer;
  std::unique_ptr<slicing::CgalReferenceSlicer> cgal;
  std::vector<core::Pose> poses;
  std::vector<core::Pose> path;  // a smooth closed path of small steps (servo-like), for BM_ThreePlanes_Usvs_SmallSteps
  double segments3 = 0;  // mean segments per 3-plane section over the poses
  double segments1 = 0;  // mean segments of US0
  double segments_path = 0;  // mean segments per 3-plane section along `path`
  std::vector<core::Pose> servo_run;  // the poses of one servo run to the identity (BM_ServoIteration_Converging)
  features::FeatureSet set = features::paper_features(features::ProbeKind::multi);
  Eigen::VectorXd s_star;  // the features at the identity pose (the servo's goal)

  explicit Fixture(int n_) : n(n_), mesh(core::blob(20.0, 0.3, n_)) {
    slicer = std::make_unique<slicing::PlaneSlicer>(mesh);
    cgal = std::make_unique<slicing::CgalReferenceSlicer>(mesh);

    features::View view;
    features::observe(*slicer, features::ProbeKind::multi, core::Pose::Identity(), view, false);
    if (view.missing >= 0) {
      std::fprintf(stderr, "usvs_bench: the identity pose misses the blob (n=%d)\n", n);
      std::abort();
    }
    s_star = features::feature_vector(view, set);

    std::mt19937_64 rng(20240611u + n);  // the same poses on every run
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    while (int(poses.size()) < kNumPoses) {
      Eigen::Vector3d axis(u(rng), u(rng), u(rng));
      if (axis.norm() < 1e-3 || axis.norm() > 1) continue;
      const double angle = kMaxAngleDeg * M_PI / 180 * (0.5 * (u(rng) + 1));
      core::Pose T = core::Pose::Identity();
      T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
      T.translation() = kMaxOffsetMm * Eigen::Vector3d(u(rng), u(rng), u(rng));
      features::observe(*slicer, features::ProbeKind::multi, T, view, false);
      if (view.missing >= 0) continue;  // cannot happen for a star-shaped blob; kept as a guard
      poses.push_back(T);
    }

    // The check against CGAL, at every pose and plane (builds CGAL's AABB tree, which it does
    // lazily at the first query, so that no timed iteration pays for it).
    std::size_t seg3 = 0, seg1 = 0;
    for (int p = 0; p < kNumPoses; ++p) {
      features::observe(*slicer, features::ProbeKind::multi, poses[p], view, false);
      int loops_usvs = 0, loops_cgal = 0;
      for (int i = 0; i < 3; ++i) {
        const core::Section& s = view.planes[i].section;
        const core::Section c = cgal->slice(poses[p] * features::probe_T_plane(i));
        const double a = view.planes[i].moments.area(), b = moments::moments_of(c).area();
        if (!(std::abs(a - b) <= 1e-9 * std::abs(a))) fail("area m00", n, p, i, a, b);
        if (s.loops.size() != c.loops.size()) fail("loops in this plane", n, p, i, double(s.loops.size()), double(c.loops.size()));
        loops_usvs += int(s.loops.size());
        loops_cgal += int(c.loops.size());
        seg3 += s.num_segments();
        if (i == 0) seg1 += s.num_segments();
      }
      if (loops_usvs != loops_cgal) fail("total loops", n, p, 0, loops_usvs, loops_cgal);
    }
    segments3 = double(seg3) / kNumPoses;
    segments1 = double(seg1) / kNumPoses;

    // Steps of about 0.05 mm and at most 0.5 deg, as in a converging servo loop.
    for (int k = 0; k < kPathLength; ++k) {
      const double th = 2 * M_PI * k / kPathLength;
      core::Pose T = core::Pose::Identity();
      T.linear() = (Eigen::AngleAxisd(0.35 * std::sin(th), Eigen::Vector3d(1, 1, 0).normalized()) *
                    Eigen::AngleAxisd(0.25 * std::cos(th), Eigen::Vector3d(0, 0.6, 0.8)))
                       .toRotationMatrix();
      T.translation() = 2.0 * Eigen::Vector3d(std::cos(th), std::sin(th), 0.5 * std::sin(2 * th));
      features::observe(*slicer, features::ProbeKind::multi, T, view, false);
      if (view.missing >= 0) {
        std::fprintf(stderr, "usvs_bench: the small-step path misses the blob (n=%d)\n", n);
        std::abort();
      }
      path.push_back(T);
      for (const auto& p : view.planes) segments_path += double(p.section.num_segments()) / kPathLength;
    }

    // A servo run with the paper's law from 2.9 mm and 8.1 deg off the identity.
    servo::ServoOptions opt;
    const core::Pose start = core::pose_from_vector((core::Vector6d() << 2.0, -1.5, 1.5, 4, -3, 6).finished());
    const servo::ServoResult r = servo::servo(*slicer, start, servo::desired_from_pose(*slicer, features::ProbeKind::multi, core::Pose::Identity()), opt);
    if (!r.success()) {
      std::fprintf(stderr, "usvs_bench: the servo run did not converge (n=%d)\n", n);
      std::abort();
    }
    for (const auto& it : r.history) servo_run.push_back(it.pose);
  }
};

Fixture& fixture(int n) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& f = cache[n];
  if (!f) f = std::make_unique<Fixture>(n);
  return *f;
}

void counters(benchmark::State& state, const Fixture& f, double segments) {
  state.counters["faces"] = benchmark::Counter(double(f.mesh.faces.size()));
  state.counters["segments"] = benchmark::Counter(segments);
}

void BM_ThreePlanes_Usvs(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  features::View view;
  std::size_t k = 0;
  for (auto _ : state) {
    features::observe(*f.slicer, features::ProbeKind::multi, f.poses[k++ % kNumPoses], view, false);
    benchmark::DoNotOptimize(view.planes.data());
    benchmark::ClobberMemory();
  }
  counters(state, f, f.segments3);
}

// Not one of the comparisons: the same as BM_ThreePlanes_Usvs along a smooth path of small
// steps (as a servo loop moves), where consecutive sections touch mostly the same memory.
void BM_ThreePlanes_Usvs_SmallSteps(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  features::View view;
  std::size_t k = 0;
  for (auto _ : state) {
    features::observe(*f.slicer, features::ProbeKind::multi, f.path[k++ % kPathLength], view, false);
    benchmark::DoNotOptimize(view.planes.data());
    benchmark::ClobberMemory();
  }
  counters(state, f, f.segments_path);
}

void BM_ThreePlanes_CgalSlicer(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  std::size_t k = 0;
  for (auto _ : state) {
    const core::Pose& T = f.poses[k++ % kNumPoses];
    for (int i = 0; i < 3; ++i) {
      const core::Section s = f.cgal->slice(T * features::probe_T_plane(i));
      moments::Moments M = moments::moments_of(s);
      benchmark::DoNotOptimize(M);
    }
  }
  counters(state, f, f.segments3);
}

void BM_OnePlane_Usvs(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  features::View view;
  std::size_t k = 0;
  for (auto _ : state) {
    features::observe(*f.slicer, features::ProbeKind::single, f.poses[k++ % kNumPoses], view, false);
    benchmark::DoNotOptimize(view.planes.data());
    benchmark::ClobberMemory();
  }
  counters(state, f, f.segments1);
}

void BM_OnePlane_Cgal(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  std::size_t k = 0;
  for (auto _ : state) {
    const core::Section s = f.cgal->slice(f.poses[k++ % kNumPoses] * features::probe_T_plane(0));
    moments::Moments M = moments::moments_of(s);
    benchmark::DoNotOptimize(M);
  }
  counters(state, f, f.segments1);
}

void BM_ServoIteration(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  features::View view;
  std::size_t k = 0;
  for (auto _ : state) {
    features::observe(*f.slicer, features::ProbeKind::multi, f.poses[k++ % kNumPoses], view, true);
    const Eigen::MatrixXd L = features::interaction_full(view, f.set);
    const Eigen::VectorXd e = features::feature_error(f.set, features::feature_vector(view, f.set), f.s_star);
    core::Vector6d v = servo::control_law(L, e, kLambda);
    benchmark::DoNotOptimize(v);
  }
  counters(state, f, f.segments3);
}

// As BM_ServoIteration, through the poses of an actual servo run (the paper's law from 2.9 mm
// and 8.1 deg off), over and over: the first iterations take large steps, the later ones
// small steps, where the slicer's remembered near faces spare the hierarchy descent.
void BM_ServoIteration_Converging(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  features::View view;
  std::size_t k = 0;
  for (auto _ : state) {
    features::observe(*f.slicer, features::ProbeKind::multi, f.servo_run[k++ % f.servo_run.size()], view, true);
    const Eigen::MatrixXd L = features::interaction_full(view, f.set);
    const Eigen::VectorXd e = features::feature_error(f.set, features::feature_vector(view, f.set), f.s_star);
    core::Vector6d v = servo::control_law(L, e, 1.0, 1e-6);
    benchmark::DoNotOptimize(v);
  }
  counters(state, f, f.segments3);
  state.counters["run_iterations"] = double(f.servo_run.size());
}

void BM_PrepareSlicer(benchmark::State& state) {
  Fixture& f = fixture(int(state.range(0)));
  for (auto _ : state) {
    slicing::PlaneSlicer s(f.mesh);
    benchmark::DoNotOptimize(s.num_faces());
  }
  state.counters["faces"] = benchmark::Counter(double(f.mesh.faces.size()));
}

// n = 22, 71, 224: 9680, 100820, 1003520 faces.
#define USVS_SIZES ->ArgName("n")->Arg(22)->Arg(71)->Arg(224)->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_ThreePlanes_Usvs) USVS_SIZES;
BENCHMARK(BM_ThreePlanes_CgalSlicer) USVS_SIZES;
BENCHMARK(BM_OnePlane_Usvs) USVS_SIZES;
BENCHMARK(BM_OnePlane_Cgal) USVS_SIZES;
BENCHMARK(BM_ServoIteration) USVS_SIZES;
BENCHMARK(BM_ServoIteration_Converging) USVS_SIZES;
BENCHMARK(BM_PrepareSlicer) USVS_SIZES;
BENCHMARK(BM_ThreePlanes_Usvs_SmallSteps) USVS_SIZES;

}  // namespace

BENCHMARK_MAIN();
