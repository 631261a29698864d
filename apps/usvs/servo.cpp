// usvs servo: the paper's simulation, a virtual probe driven on a mesh to a goal pose.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common.hpp"
#include "report.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace usvs::app {

namespace {
struct ServoArgs {
  std::string mesh, start, goal, probe = "multi", matrix = "full", features, out;
  double gain = 1.0, tolerance = 1e-9;
  int max_iter = 500;
  RestartArgs restart;
  FovArgs fov;
  bool json = false;
};

void run(const ServoArgs& a) {
  servo::ServoOptions opt;
  opt.probe = parse_probe(a.probe);
  if (a.matrix != "full" && a.matrix != "simplified") throw core::InputError("--matrix must be full or simplified");
  opt.matrix = a.matrix == "full" ? servo::MatrixKind::full : servo::MatrixKind::simplified;
  const bool multi = opt.probe == features::ProbeKind::multi;
  // The extended set needs the full matrix (its area rows have no in-plane terms).
  const std::string feats = a.features.empty() ? (multi && opt.matrix == servo::MatrixKind::full ? "extended" : "paper") : a.features;
  if (feats == "extended" && opt.matrix == servo::MatrixKind::simplified)
    throw core::InputError("--features extended needs --matrix full (the simplified matrix has no rows for the areas)");
  if (feats != "paper" && feats != "extended") throw core::InputError("--features must be paper or extended");
  opt.features = feats == "paper" ? servo::FeatureChoice::paper : servo::FeatureChoice::extended;
  apply_restarts(a.restart, opt);
  if (opt.probe == features::ProbeKind::single && (opt.matrix == servo::MatrixKind::simplified || opt.features == servo::FeatureChoice::extended))
    throw core::InputError("--probe single takes --matrix full and --features paper only");
  if (!(a.gain > 0) || !(a.tolerance > 0) || a.max_iter < 0) throw core::InputError("--gain and --tolerance must be > 0, --max-iter >= 0");
  opt.gain = a.gain;
  opt.tolerance = a.tolerance;
  opt.max_iterations = a.max_iter;
  const core::Pose T0 = core::parse_pose(a.start), TG = core::parse_pose(a.goal);
  opt.fov = parse_fov_args(a.fov);

  const core::TriMesh mesh = io::load_mesh(a.mesh);
  const auto t_prepare = std::chrono::steady_clock::now();
  slicing::PlaneSlicer slicer(mesh);
  const double prepare_ms = ms_since(t_prepare);
  const servo::Desired desired = servo::desired_from_pose(slicer, opt.probe, TG, opt.fov);
  if (desired.view.missing >= 0)
    throw core::InputError(std::string("plane ") + features::plane_name(desired.view.missing) + " does not see the object at the goal pose");
  features::View start;
  features::observe(slicer, opt.probe, T0, start, false, opt.fov);
  if (start.missing >= 0)
    throw core::InputError(std::string("plane ") + features::plane_name(start.missing) + " does not see the object at the start pose");

  std::fprintf(stderr, "servo: %zu faces, probe %s, %s matrix, %s features\n", slicer.num_faces(), a.probe.c_str(),
               a.matrix.c_str(), feats.c_str());
  // A body of revolution: its roll is left alone, and the goal pose cannot be confirmed.
  opt.symmetry = registration::revolution_axis(mesh);
  if (opt.symmetry) opt.invariant_tolerance = 1e-4;  // a faceted body's sections change a little as it turns
  servo::ServoResult r = servo::servo(slicer, T0, desired, opt);
  const auto e0 = core::pose_error(T0, TG), e1 = core::pose_error(r.pose, TG);
  exit_status = r.success() ? 0 : 1;
  if (!r.unobservable.empty())
    std::fprintf(stderr, "servo: warning: near-singular interaction matrix; unobservable motion: %s\n", r.unobservable.c_str());
  if (r.status == servo::Status::feature_alias)
    std::fprintf(stderr, "servo: warning: features match but %s differs (%.4g against %.4g): a pose that looks alike, not the goal\n",
                 r.invariants.front().name.c_str(), r.invariants.front().value, r.invariants.front().desired);

  if (!a.out.empty()) {
    features::View end;
    features::observe(slicer, opt.probe, r.pose, end, false, opt.fov);
    write_servo_report(a.out, r, start, end, desired.view, &TG);
  }

  json inv = json::array();
  for (const auto& c : r.invariants) inv.push_back({{"name", c.name}, {"value", c.value}, {"desired", c.desired}, {"deviation", c.deviation}});
  json j = {{"converged", r.success()},
            {"status", servo::to_string(r.status)},
            {"iterations", r.iterations},
            {"restarts", r.restarts},
            {"feature_error", r.feature_error},
            {"pose_error", pose_error_json(e1)},
            {"initial_pose_error", pose_error_json(e0)},
            {"final_pose", pose_json(r.pose)},
            {"ms_per_iteration", r.ms_per_iteration},
            {"prepare_ms", prepare_ms},
            {"faces", slicer.num_faces()},
            {"peak_rss_mb", peak_rss_mb()},
            {"singular_values_full", vec_json(r.singular_values)},
            {"condition_number", r.condition_number},
            {"invariants", inv},
            {"fov", fov_json(opt.fov)}};
  if (!r.unobservable.empty()) j["warning"] = "unobservable motion: " + r.unobservable;
  if (a.json) {
    print_json(j);
    return;
  }
  std::printf("status: %s after %d iterations (%.3f ms each), feature error %.3g\n", servo::to_string(r.status), r.iterations,
              r.ms_per_iteration, r.feature_error);
  std::printf("pose error: %.4f mm, %.4f deg (start: %.3f mm, %.3f deg)\n", e1.t_mm, e1.r_deg, e0.t_mm, e0.r_deg);
  std::printf("final pose: %s\n", j["final_pose"].dump().c_str());
}
}  // namespace

void add_servo(CLI::App& app) {
  auto a = std::make_shared<ServoArgs>();
  CLI::App* sub = app.add_subcommand("servo", "Drive a virtual probe on a mesh from a start pose until it sees what it sees at the goal");
  sub->add_option("--mesh", a->mesh, "closed surface mesh, mm")->required();
  sub->add_option("--start", a->start, "start pose tx,ty,tz,rx,ry,rz (mm, deg), 4x4 or file")->required();
  sub->add_option("--goal", a->goal, "goal pose (its features are the desired ones)")->required();
  sub->add_option("--probe", a->probe, "multi or single")->capture_default_str();
  sub->add_option("--matrix", a->matrix, "full (eq. 9, mesh normals) or simplified (eq. 10)")->capture_default_str();
  sub->add_option("--features", a->features,
                  "paper: the six of eq. 5 (single: of reference [8]); extended (default with the full matrix): first also "
                  "yg1, xg2, yg2 and sqrt(area) of each plane (least squares), then the paper's six");
  add_restart_options(sub, a->restart);
  add_fov_options(sub, a->fov);
  sub->add_option("--gain", a->gain, "lambda of eq. 1")->capture_default_str();
  sub->add_option("--max-iter", a->max_iter, "iteration limit")->capture_default_str();
  sub->add_option("--tolerance", a->tolerance, "stop when |s - s*| is below")->capture_default_str();
  sub->add_option("--out", a->out, "folder for iterations.csv, plane pictures and convergence.png");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
