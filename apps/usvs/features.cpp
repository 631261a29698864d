// usvs features: the sections, moments, features and interaction matrices at one pose.
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/registration/slicer_files.hpp"

namespace usvs::app {

namespace {
struct FeaturesArgs {
  std::string mesh, pose, probe = "multi", contours;
  FovArgs fov;
  bool json = false;
};

json plane_json(const char* name, const features::PlaneView& p) {
  const auto& m = p.moments.m;
  const auto& f = p.features;
  return {{"name", name},         {"loops", p.section.loops.size()}, {"segments", p.section.num_segments()},
          {"m00", m[0][0]},       {"m10", m[1][0]},                   {"m01", m[0][1]},
          {"m20", m[2][0]},       {"m11", m[1][1]},                   {"m02", m[0][2]},
          {"m30", m[3][0]},       {"m21", m[2][1]},                   {"m12", m[1][2]},
          {"m03", m[0][3]},       {"xg", f.xg},                       {"yg", f.yg},
          {"alpha", f.alpha},     {"area", f.area},                   {"phi1", f.phi1},
          {"phi2", f.phi2},       {"fov", p.fov.spec()},              {"clipped", p.region.clipped},
          {"fov_border_mm", p.region.clipped ? p.region.border_length() : 0.0},
          {"contour_in_fov_mm", p.region.clipped ? p.region.contour_length() : -1.0},
          {"whole_image", p.whole_image()}};
}

void run(const FeaturesArgs& a) {
  const features::ProbeKind kind = parse_probe(a.probe);
  const core::Pose T = core::parse_pose(a.pose);
  const features::ProbeFov fov = parse_fov_args(a.fov);
  slicing::PlaneSlicer slicer(io::load_mesh(a.mesh));
  features::View view;
  features::observe(slicer, kind, T, view, true, fov);
  if (view.missing >= 0)
    throw core::InputError(std::string("plane ") + features::plane_name(view.missing) +
                           (view.planes[view.missing].section.empty() ? " does not cut the object" : " does not see the object in its field of view") +
                           " at pose '" + a.pose + "'");
  const features::FeatureSet set = features::paper_features(kind);
  const Eigen::VectorXd s = features::feature_vector(view, set);
  const Eigen::MatrixXd L = features::interaction_full(view, set);
  // A section whose orientation alpha is undefined (mu20 = mu02 and mu11 = 0: a square, a
  // disc) has no finite row for alpha: no singular values then, and the run did not succeed.
  const bool finite = L.allFinite();
  const Eigen::VectorXd sv = finite ? Eigen::VectorXd(Eigen::JacobiSVD<Eigen::MatrixXd>(L).singularValues())
                                    : Eigen::VectorXd::Constant(L.cols(), std::nan(""));
  if (!a.contours.empty()) {
    std::vector<core::Section> secs;
    for (const auto& p : view.planes) secs.push_back(p.section);
    registration::write_vtk_sections(a.contours, secs, T);
  }

  json j = {{"pose", pose_json(T)}, {"probe", a.probe}, {"planes", json::array()}};
  for (std::size_t i = 0; i < view.planes.size(); ++i) j["planes"].push_back(plane_json(features::plane_name(int(i)), view.planes[i]));
  j["s"] = vec_json(s);
  j["L_full"] = to_json(L);
  if (kind == features::ProbeKind::multi) j["L_simplified"] = to_json(features::interaction_simplified(view, set));
  j["singular_values_full"] = vec_json(sv);  // null when L_full is not finite
  if (!finite) {
    j["warning"] = "L_full is not finite at this pose (an orientation alpha is undefined: mu20 = mu02 and mu11 = 0)";
    std::fprintf(stderr, "features: warning: %s\n", j["warning"].get<std::string>().c_str());
    exit_status = 1;
  }
  j["fov"] = fov_json(fov);
  // A plane whose field of view lies inside the object sees no edge: its rows are zero.
  json blind = json::array();
  for (std::size_t i = 0; i < view.planes.size(); ++i)
    if (view.planes[i].whole_image()) blind.push_back(features::plane_name(int(i)));
  if (!blind.empty()) {
    j["status"] = "unobservable";
    j["warning"] = "the object covers the whole field of view of " + blind.dump() + ": no information (zero rows)";
    std::fprintf(stderr, "features: warning: %s\n", j["warning"].get<std::string>().c_str());
  }
  if (a.json) {
    print_json(j);
    return;
  }
  for (std::size_t i = 0; i < view.planes.size(); ++i) {
    const auto& p = view.planes[i];
    std::printf("%s: %zu loop(s), %zu segments, area %.4f mm2, centroid (%.4f, %.4f) mm, alpha %.3f deg, phi1 %.5f, phi2 %.5f%s\n",
                features::plane_name(int(i)), p.section.loops.size(), p.section.num_segments(), p.features.area,
                p.features.xg, p.features.yg, p.features.alpha * 180 / M_PI, p.features.phi1, p.features.phi2,
                p.region.clipped ? (", clipped by " + p.fov.spec()).c_str() : "");
  }
  std::printf("s = [%s]\n", j["s"].dump().c_str());
  std::printf("singular values of L_full: [%s]\n", j["singular_values_full"].dump().c_str());
}
}  // namespace

void add_features(CLI::App& app) {
  auto a = std::make_shared<FeaturesArgs>();
  CLI::App* sub = app.add_subcommand("features", "Slice a mesh with the probe planes at a pose: moments, features s, L_s");
  sub->add_option("--mesh", a->mesh, "closed surface mesh (STL, OBJ, PLY, OFF, ...), mm")->required();
  sub->add_option("--pose", a->pose, "probe pose tx,ty,tz,rx,ry,rz (mm, theta*u deg), 16 numbers (4x4) or a file")->required();
  sub->add_option("--probe", a->probe, "multi (US0, US1, US2) or single (US0)")->capture_default_str();
  add_fov_options(sub, a->fov);
  sub->add_option("--contours", a->contours, "write the sections as VTK polydata (.vtk, the mesh's frame; 3D Slicer opens it)");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
