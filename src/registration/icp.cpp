// The ICP baseline: PCL 1.13's IterativeClosestPoint (point-to-point) and
// IterativeClosestPointWithNormals (point-to-plane), and the same loop with batched
// nearest-neighbour queries. The only file of the project that includes PCL.
//
// What PCL needs, read from the 1.13 headers:
// - TransformationEstimationPointToPlaneLLS uses the source xyz and the target xyz + normal
//   only (it minimises sum (n_tgt . (R p_src + t - q_tgt))^2, linearised in the rotation
//   about the target frame's origin). The source normals are never read; the class only
//   carries them through transformPointCloudWithNormals. Contour points have no surface
//   normal (a planar contour gives its tangent, not the normal), so they get zero normals.
//   Only the symmetric objective (setUseSymmetricObjective(true)) would need them.
// - The default correspondence estimation is one nearest neighbour per source point in xyz
//   (DefaultPointRepresentation<PointNormal> is xyz only), dropped beyond the maximum
//   correspondence distance; no other rejector is installed.
// - DefaultConvergenceCriteria: stop when the increment has squared translation <=
//   transformation_epsilon and cos(angle) >= 1 - transformation_epsilon, or when the mean
//   squared pair distance changes by < 1e-12 absolute or < fitness_epsilon relative. By
//   default PCL reports reaching max_iterations as "converged"; here it is not
//   (setFailureAfterMaximumIterations(true)).
//
// - Both variants use PointNormal sources (zero normals) against the PointNormal target:
//   IterativeClosestPoint<PointXYZ, PointNormal> does not compile in 1.13 (the reciprocal
//   search tree of CorrespondenceEstimationBase is typed on the target), and
//   IterativeClosestPoint<PointXYZ, PointXYZ> would need a second target cloud and tree.
//   The SVD estimator reads xyz only, so this is the same point-to-point ICP.
// - KdTreeFLANN keeps its FLANN index private, so the batched path builds its own, identical
//   one at preparation (about 7 ms per 50k points, as much as PCL's own tree).
//
// The target cloud is stored relative to the mesh's bounding-box centre c, so that float
// coordinates stay small and the point-to-plane linearisation is about the object; the
// transform found is T_c = Translation(-c) * T, undone at the end.
#include "usvs/registration/icp.hpp"

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/default_convergence_criteria.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_point_to_plane_lls.h>
#include <pcl/registration/transformation_estimation_svd.h>
#include <pcl/search/kdtree.h>

#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace usvs::registration {

namespace {

using Scalar = double;  // transforms in double; PCL's clouds are float
using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;
using TargetPoint = pcl::PointNormal;
using TargetCloud = pcl::PointCloud<TargetPoint>;
using Criteria = pcl::registration::DefaultConvergenceCriteria<Scalar>;

// Pairs below this count end the registration (PCL's min_number_correspondences_).
constexpr std::size_t min_correspondences = 3;

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// PCL reports a failed registration ("Not enough correspondences") on stderr. Here that is a
// value (IcpStop::too_few_correspondences), and the library does not print. Nothing else in
// the project uses PCL, so its global console level is this file's to set.
void silence_pcl() {
  static const bool once = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)once;
}

// The nearest target point of many queries in one FLANN call. The same index kind and
// parameters as PCL's KdTreeFLANN (a single k-d tree, at most 15 points per leaf, exact
// search), over the same float xyz, so it finds the same neighbours. Compiled without OpenMP,
// FLANN's parallel pragmas are ignored here: the batch runs on the calling thread.
class BatchedNearest {
 public:
  explicit BatchedNearest(const TargetCloud& cloud) : xyz_(3 * cloud.size()) {
    for (std::size_t i = 0; i < cloud.size(); ++i)
      for (int k = 0; k < 3; ++k) xyz_[3 * i + k] = cloud[i].data[k];
    index_ = std::make_unique<Index>(flann::Matrix<float>(xyz_.data(), cloud.size(), 3),
                                     flann::KDTreeSingleIndexParams(15));
    index_->buildIndex();
  }

  // Query k's x, y, z are the first three floats of points[k].
  template <class Point>
  void find(const pcl::PointCloud<Point>& points, std::vector<std::size_t>& index, std::vector<float>& d2) const {
    const std::size_t n = points.size();
    index.resize(n);
    d2.resize(n);
    if (n == 0) return;
    // FLANN takes a non-const pointer but only reads the queries.
    flann::Matrix<float> queries(const_cast<float*>(points[0].data), n, 3, sizeof(Point));
    flann::Matrix<std::size_t> index_mat(index.data(), n, 1);
    flann::Matrix<float> d2_mat(d2.data(), n, 1);
    flann::SearchParams params(-1, 0.0f);  // as KdTreeFLANN's: exact, sorted, one core
    index_->knnSearch(queries, index_mat, d2_mat, 1, params);
  }

 private:
  using Index = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
  std::vector<float> xyz_;  // the index points into it
  std::unique_ptr<Index> index_;
};

// PCL's ICP classes with read access to what they keep protected.
template <class Icp>
class Inspectable : public Icp {
 public:
  [[nodiscard]] int iterations() const { return this->nr_iterations_; }
  [[nodiscard]] std::size_t num_correspondences() const { return this->correspondences_->size(); }
};
// Point-to-point uses PointNormal sources too (zero normals, unused by the SVD); see the top.
using IcpPointToPoint = Inspectable<pcl::IterativeClosestPoint<TargetPoint, TargetPoint, Scalar>>;
using IcpPointToPlane = Inspectable<pcl::IterativeClosestPointWithNormals<TargetPoint, TargetPoint, Scalar>>;

// The source transforms, exactly as the ICP classes apply them between iterations.
// IterativeClosestPoint::transformCloud (float matrix; normals rotated where finite):
void transform_like_icp(const TargetCloud& in, TargetCloud& out, const Matrix4& T) {
  const Eigen::Matrix4f tr = T.cast<float>();
  const Eigen::Matrix3f rot = tr.block<3, 3>(0, 0);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector4f p(in[i].x, in[i].y, in[i].z, 1.0f);
    const Eigen::Vector4f q = tr * p;
    out[i].x = q[0];
    out[i].y = q[1];
    out[i].z = q[2];
    const Eigen::Vector3f n(in[i].normal_x, in[i].normal_y, in[i].normal_z);
    if (!n.allFinite()) continue;
    const Eigen::Vector3f m = rot * n;
    out[i].normal_x = m[0];
    out[i].normal_y = m[1];
    out[i].normal_z = m[2];
  }
}
// IterativeClosestPointWithNormals::transformCloud:
void transform_like_icp_with_normals(const TargetCloud& in, TargetCloud& out, const Matrix4& T) {
  pcl::transformPointCloudWithNormals(in, out, T);
}

struct Outcome {
  Matrix4 T_c = Matrix4::Identity();  // probe -> centred target frame
  Criteria::ConvergenceState state = Criteria::CONVERGENCE_CRITERIA_NOT_CONVERGED;
  int iterations = 0;
  std::size_t correspondences = 0;
};

void configure(Criteria& criteria, const IcpOptions& o) {
  // What IterativeClosestPoint::computeTransformation sets, plus max iterations = failure.
  criteria.setMaximumIterations(o.max_iterations);
  criteria.setRelativeMSE(o.fitness_epsilon);
  criteria.setTranslationThreshold(o.transformation_epsilon);
  criteria.setRotationThreshold(1.0 - o.transformation_epsilon);
  criteria.setFailureAfterMaximumIterations(true);
}

template <class Icp>
Outcome run_pcl(Icp& icp, const TargetCloud::Ptr& source, const TargetCloud::ConstPtr& target,
                const pcl::search::KdTree<TargetPoint>::Ptr& tree, const Matrix4& guess, const IcpOptions& o) {
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setSearchMethodTarget(tree, true);  // built once in IcpTarget: never rebuilt here
  icp.setMaxCorrespondenceDistance(o.max_correspondence_mm);
  icp.setMaximumIterations(o.max_iterations);
  icp.setTransformationEpsilon(o.transformation_epsilon);
  icp.setEuclideanFitnessEpsilon(o.fitness_epsilon);
  icp.getConvergeCriteria()->setFailureAfterMaximumIterations(true);
  TargetCloud aligned;
  icp.align(aligned, guess);
  return {icp.getFinalTransformation(), icp.getConvergeCriteria()->getConvergenceState(), icp.iterations(),
          icp.num_correspondences()};
}

// IterativeClosestPoint::computeTransformation, step for step, with the nearest neighbours
// of each iteration found by one batched call instead of one query per point.
template <class Estimator, class Transform>
Outcome run_batched(const TargetCloud& source, const TargetCloud& target, const BatchedNearest& nearest,
                    const Estimator& estimator, Transform transform_cloud, const Matrix4& guess, const IcpOptions& o) {
  Outcome out;
  TargetCloud moved = source;
  if (guess != Matrix4::Identity()) transform_cloud(source, moved, guess);
  out.T_c = guess;

  Matrix4 increment = Matrix4::Identity();
  pcl::Correspondences pairs;
  Criteria criteria(out.iterations, increment, pairs);
  configure(criteria, o);

  const double max_d2 = o.max_correspondence_mm * o.max_correspondence_mm;
  std::vector<std::size_t> index;
  std::vector<float> d2;
  do {
    nearest.find(moved, index, d2);
    pairs.clear();
    for (std::size_t i = 0; i < moved.size(); ++i)
      if (d2[i] <= max_d2) pairs.emplace_back(static_cast<int>(i), static_cast<int>(index[i]), d2[i]);
    if (pairs.size() < min_correspondences) {
      criteria.setConvergenceState(Criteria::CONVERGENCE_CRITERIA_NO_CORRESPONDENCES);
      break;
    }
    estimator.estimateRigidTransformation(moved, target, pairs, increment);
    out.T_c = increment * out.T_c;
    if (!out.T_c.allFinite()) break;  // a degenerate system: reported as numerical_failure
    transform_cloud(moved, moved, increment);
    ++out.iterations;
    (void)criteria.hasConverged();  // updates the state the loop tests
  } while (criteria.getConvergenceState() == Criteria::CONVERGENCE_CRITERIA_NOT_CONVERGED);

  out.state = criteria.getConvergenceState();
  out.correspondences = pairs.size();
  return out;
}

IcpStop stop_of(Criteria::ConvergenceState state) {
  switch (state) {
    case Criteria::CONVERGENCE_CRITERIA_TRANSFORM: return IcpStop::transform;
    case Criteria::CONVERGENCE_CRITERIA_ABS_MSE:
    case Criteria::CONVERGENCE_CRITERIA_REL_MSE: return IcpStop::mse;
    case Criteria::CONVERGENCE_CRITERIA_NO_CORRESPONDENCES: return IcpStop::too_few_correspondences;
    default: return IcpStop::max_iterations;
  }
}

Matrix4 translation(const Eigen::Vector3d& t) {
  Matrix4 M = Matrix4::Identity();
  M.topRightCorner<3, 1>() = t;
  return M;
}

void check_options(const IcpOptions& o) {
  if (o.max_iterations < 1) throw std::invalid_argument("ICP: max_iterations must be >= 1");
  if (!(o.max_correspondence_mm > 0) || !std::isfinite(o.max_correspondence_mm))
    throw std::invalid_argument("ICP: max_correspondence_mm must be positive and finite");
  if (!(o.transformation_epsilon >= 0) || !(o.fitness_epsilon >= 0))
    throw std::invalid_argument("ICP: epsilons must be >= 0");
}

}  // namespace

const char* stop_name(IcpStop stop) {
  switch (stop) {
    case IcpStop::transform: return "transform";
    case IcpStop::mse: return "mse";
    case IcpStop::max_iterations: return "max_iterations";
    case IcpStop::too_few_correspondences: return "too_few_correspondences";
    case IcpStop::numerical_failure: return "numerical_failure";
  }
  return "unknown";
}

struct IcpTarget::Impl {
  Eigen::Vector3d center;  // mesh frame coordinates of the target cloud's origin
  TargetCloud::Ptr cloud{new TargetCloud};
  pcl::search::KdTree<TargetPoint>::Ptr tree{new pcl::search::KdTree<TargetPoint>};
  std::unique_ptr<BatchedNearest> batched;
  double prepare_ms = 0;

  Impl(const core::TriMesh& mesh, double spacing);
};

IcpTarget::Impl::Impl(const core::TriMesh& mesh, double spacing) {
  silence_pcl();
  const auto t0 = Clock::now();
  if (!(spacing > 0) || !std::isfinite(spacing)) throw std::invalid_argument("IcpTarget: spacing_mm must be positive");
  const auto nv = static_cast<int>(mesh.vertices.size());
  double area = 0;
  for (const auto& f : mesh.faces) {
    for (int v : f)
      if (v < 0 || v >= nv) throw std::invalid_argument("IcpTarget: face index out of range");
    area += 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]).norm();
  }
  if (!(area > 0) || !std::isfinite(area)) throw std::invalid_argument("IcpTarget: the mesh has no surface area");
  const double per_mm2 = 1.0 / (spacing * spacing);
  if (area * per_mm2 > 2e7)
    throw std::invalid_argument("IcpTarget: spacing " + std::to_string(spacing) + " mm gives more than 2e7 points");

  center = 0.5 * (mesh.bbox_min() + mesh.bbox_max());
  std::mt19937_64 rng(20240613);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  cloud->reserve(static_cast<std::size_t>(area * per_mm2 * 1.05) + 16);
  for (std::size_t fi = 0; fi < mesh.faces.size(); ++fi) {
    const auto& f = mesh.faces[fi];
    const Eigen::Vector3d a = mesh.vertices[f[0]] - center, b = mesh.vertices[f[1]] - center,
                          c = mesh.vertices[f[2]] - center;
    const Eigen::Vector3d n = mesh.face_normal(fi);
    if (n.isZero()) continue;  // degenerate: no area, no samples
    const double expected = 0.5 * (b - a).cross(c - a).norm() * per_mm2;
    const int count = static_cast<int>(std::floor(expected + u01(rng)));
    for (int k = 0; k < count; ++k) {
      // Uniform in the triangle: barycentric (1 - sqrt r1, sqrt r1 (1 - r2), sqrt r1 r2).
      const double s = std::sqrt(u01(rng)), r2 = u01(rng);
      const Eigen::Vector3d x = (1 - s) * a + s * (1 - r2) * b + s * r2 * c;
      TargetPoint p;
      p.x = static_cast<float>(x.x());
      p.y = static_cast<float>(x.y());
      p.z = static_cast<float>(x.z());
      p.normal_x = static_cast<float>(n.x());
      p.normal_y = static_cast<float>(n.y());
      p.normal_z = static_cast<float>(n.z());
      p.curvature = 0;
      cloud->push_back(p);
    }
  }
  if (cloud->size() < min_correspondences)
    throw std::invalid_argument("IcpTarget: spacing " + std::to_string(spacing) + " mm leaves fewer than 3 points");

  tree->setInputCloud(cloud);
  batched = std::make_unique<BatchedNearest>(*cloud);
  prepare_ms = ms_since(t0);
}

IcpTarget::IcpTarget(const core::TriMesh& mesh, double spacing_mm) : impl_(std::make_unique<const Impl>(mesh, spacing_mm)) {}
IcpTarget::IcpTarget(IcpTarget&&) noexcept = default;
IcpTarget& IcpTarget::operator=(IcpTarget&&) noexcept = default;
IcpTarget::~IcpTarget() = default;

double IcpTarget::prepare_ms() const { return impl_->prepare_ms; }
std::size_t IcpTarget::size() const { return impl_->cloud->size(); }

IcpResult IcpTarget::register_points(const std::vector<Eigen::Vector3d>& source_in_probe, const core::Pose& init,
                                     const IcpOptions& options) const {
  check_options(options);
  if (source_in_probe.size() < min_correspondences) throw std::invalid_argument("ICP: needs at least 3 source points");
  for (const auto& p : source_in_probe)
    if (!p.allFinite()) throw std::invalid_argument("ICP: non-finite source point");
  if (!init.matrix().allFinite()) throw std::invalid_argument("ICP: non-finite initial pose");

  const Impl& t = *impl_;
  const Matrix4 guess = translation(-t.center) * init.matrix();
  const auto t0 = Clock::now();
  // The contour points have no surface normals; neither estimator reads source normals.
  TargetCloud::Ptr source(new TargetCloud);
  source->reserve(source_in_probe.size());
  for (const auto& p : source_in_probe) {
    TargetPoint q;
    q.x = float(p.x());
    q.y = float(p.y());
    q.z = float(p.z());
    q.normal_x = q.normal_y = q.normal_z = 0;
    q.curvature = 0;
    source->push_back(q);
  }
  Outcome out;
  if (!options.point_to_plane) {
    if (options.batched_queries) {
      const pcl::registration::TransformationEstimationSVD<TargetPoint, TargetPoint, Scalar> svd;
      out = run_batched(*source, *t.cloud, *t.batched, svd, transform_like_icp, guess, options);
    } else {
      IcpPointToPoint icp;
      out = run_pcl(icp, source, t.cloud, t.tree, guess, options);
    }
  } else {
    if (options.batched_queries) {
      const pcl::registration::TransformationEstimationPointToPlaneLLS<TargetPoint, TargetPoint, Scalar> lls;
      out = run_batched(*source, *t.cloud, *t.batched, lls, transform_like_icp_with_normals, guess, options);
    } else {
      IcpPointToPlane icp;
      out = run_pcl(icp, source, t.cloud, t.tree, guess, options);
    }
  }

  IcpResult r;
  r.time_ms = ms_since(t0);
  r.iterations = out.iterations;
  r.correspondences = static_cast<int>(out.correspondences);
  const Matrix4 T = translation(t.center) * out.T_c;
  r.T.matrix() = T;
  if (!T.allFinite()) {
    r.stop = IcpStop::numerical_failure;
    r.converged = false;
    r.fitness = std::nan("");
    return r;
  }
  r.stop = stop_of(out.state);
  r.converged = r.stop == IcpStop::transform || r.stop == IcpStop::mse;

  // Fitness: every source point at the final pose against its nearest target point.
  pcl::PointCloud<pcl::PointXYZ> moved;
  moved.resize(source_in_probe.size());
  for (std::size_t i = 0; i < source_in_probe.size(); ++i) {
    const Eigen::Vector3d x = out.T_c.topLeftCorner<3, 3>() * source_in_probe[i] + out.T_c.topRightCorner<3, 1>();
    moved[i] = pcl::PointXYZ(float(x.x()), float(x.y()), float(x.z()));
  }
  std::vector<std::size_t> index;
  std::vector<float> d2;
  t.batched->find(moved, index, d2);
  double sum = 0;
  for (float d : d2) sum += d;
  r.fitness = sum / static_cast<double>(d2.size());
  return r;
}

}  // namespace usvs::registration
