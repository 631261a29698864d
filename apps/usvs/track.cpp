// usvs track: the probe keeps its view of a moving object (docs/tracking.md, docs/cli.md).
#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "track_report.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/registration/registration.hpp"
#include "usvs/tracking/tracking.hpp"

namespace usvs::app {

namespace {
struct TrackArgs {
  std::string mesh, view, motion, controller = "all", out;
  tracking::TrackOptions opt;
  std::optional<double> warmup, period;
  bool json = false;
};

json run_json(const tracking::TrackResult& r) {
  json p = json::array();
  for (double x : r.period_rms_t_mm) p.push_back(x);
  return {{"controller", tracking::to_string(r.controller)},
          {"rms_t_mm", r.rms_t_mm},
          {"rms_r_deg", r.rms_r_deg},
          {"max_t_mm", r.max_t_mm},
          {"max_r_deg", r.max_r_deg},
          {"feature_rms", r.feature_rms},
          {"frames", r.frames},
          {"lost_frames", r.lost_frames},
          {"ms_per_step", r.ms_per_step},
          {"period_rms_t_mm", p}};
}

void run(TrackArgs a) {
  a.opt.warmup_s = a.warmup;
  a.opt.period_s = a.period;
  tracking::check_options(a.opt);
  const tracking::Motion motion = tracking::Motion::parse(a.motion);
  const std::vector<tracking::Controller> controllers =
      a.controller == "all" ? tracking::all_controllers() : std::vector{tracking::parse_controller(a.controller)};
  const core::Pose view = core::parse_pose(a.view);
  const core::TriMesh mesh = io::load_mesh(a.mesh);
  slicing::PlaneSlicer slicer(mesh);
  // A body of revolution: its roll is kept out of the control and out of the errors.
  a.opt.symmetry = registration::revolution_axis(mesh);

  std::vector<tracking::TrackResult> results;
  for (tracking::Controller c : controllers) {
    results.push_back(tracking::track(slicer, view, motion, c, a.opt));
    const auto& r = results.back();
    if (r.lost_frames > 0)
      std::fprintf(stderr, "track: %s: %d of %d images had a plane that missed the object\n", tracking::to_string(c),
                   r.lost_frames, r.frames);
  }
  std::fprintf(stderr, "track: %zu faces, motion %s, %g Hz, %d frame(s) of latency, %g s%s\n", slicer.num_faces(),
               a.motion.c_str(), a.opt.rate_hz, a.opt.latency_frames, a.opt.duration_s,
               a.opt.symmetry ? "; a body of revolution: errors modulo its roll" : "");
  if (!a.out.empty()) write_track_report(a.out, results);
  bool lost = false;
  json runs = json::array();
  for (const auto& r : results) {
    runs.push_back(run_json(r));
    lost = lost || r.lost_frames > 0;
  }
  exit_status = lost ? 1 : 0;
  if (a.json) {
    json j = {{"motion", a.motion},
              {"rate_hz", a.opt.rate_hz},
              {"latency_frames", a.opt.latency_frames},
              {"duration_s", a.opt.duration_s},
              {"gain", a.opt.gain},
              {"warmup_s", results.front().warmup_s},
              {"modulo_roll", results.front().modulo_roll},
              {"faces", slicer.num_faces()},
              {"runs", runs}};
    if (results.size() == 1) j.update(runs.front());
    print_json(j);
    return;
  }
  std::printf("%-13s %9s %9s %9s %9s %11s %6s %6s %11s\n", "controller", "rms_t_mm", "rms_r_deg", "max_t_mm", "max_r_deg",
              "feature_rms", "frames", "lost", "ms_per_step");
  for (const auto& r : results)
    std::printf("%-13s %9.4f %9.4f %9.4f %9.4f %11.4g %6d %6d %11.3f\n", tracking::to_string(r.controller), r.rms_t_mm,
                r.rms_r_deg, r.max_t_mm, r.max_r_deg, r.feature_rms, r.frames, r.lost_frames, r.ms_per_step);
  std::printf("errors after t = %g s%s\n", results.front().warmup_s, results.front().modulo_roll ? ", modulo the roll" : "");
}
}  // namespace

void add_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  CLI::App* sub = app.add_subcommand("track", "Keep the probe's view of a moving object (breathing, heartbeat): a simulated tracking loop");
  sub->add_option("--mesh", a->mesh, "closed surface mesh, mm")->required();
  sub->add_option("--view", a->view, "the probe's pose relative to the object to keep (tx,ty,tz,rx,ry,rz mm, deg)")->required();
  sub->add_option("--motion", a->motion,
                  "breathing:AMP_MM,PERIOD_S,N[,AX,AY,AZ[,ROT_DEG]], sine:AMP_MM,PERIOD_S[,AX,AY,AZ], ramp:SPEED_MM_S[,AX,AY,AZ] "
                  "or file:motion.csv (t,tx,ty,tz,rx,ry,rz)")
      ->required();
  sub->add_option("--rate", a->opt.rate_hz, "images per second")->capture_default_str();
  sub->add_option("--latency", a->opt.latency_frames, "frames between an image and its use by the controller")->capture_default_str();
  sub->add_option("--duration", a->opt.duration_s, "simulated time (s)")->capture_default_str();
  sub->add_option("--controller", a->controller, "proportional, kalman, repetitive or all")->capture_default_str();
  sub->add_option("--gain", a->opt.gain, "lambda (1/s) of the feedback term")->capture_default_str();
  sub->add_option("--period", a->period, "the motion's period for the repetitive controller (default: the spec's)");
  sub->add_option("--warmup", a->warmup, "summarise the errors from this time on (default: one period, or half the run)");
  sub->add_option("--out", a->out, "folder for the time series (CSV) and plots (PNG)");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
