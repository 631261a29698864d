// usvs study: the basin of convergence. N registrations of a mesh against itself from random
// starts, for each method, on all cores (docs/cli.md).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "common.hpp"
#include "report.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/core/output_file.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/registration/icp.hpp"
#include "usvs/registration/registration.hpp"

namespace usvs::app {

namespace {
struct StudyArgs {
  std::string mesh, methods = "vvs-full,vvs-simplified,single,icp,icp-plane", out;
  int n = 200;
  double t_max = 25, r_max = 90, success_t = 1.0, success_r = 1.0;
  std::optional<double> invariant_tolerance;  // default: by the kind of data (exact sections)
  RestartArgs restart;  // vvs-full's; the search ranges are t_max and r_max
  FovArgs fov;
  features::ProbeFov probe_fov;  // parsed from fov
  unsigned seed = 1;
  bool json = false;
};

struct Trial {
  core::Pose truth, start;
  double t0 = 0, r0 = 0;  // the initial error
};

struct Outcome {
  double t = 0, r = 0, ms = 0;
  std::string status, error;
};

// Truths at random orientations with the probe origin within a fifth of the object's size of
// its centre, and starts moved by a random error of uniform magnitude up to t_max and r_max in
// random directions; a trial is drawn again until all three planes cut the object at both
// poses (a registration needs the object in the images).
std::vector<Trial> draw_trials(slicing::PlaneSlicer& slicer, const core::TriMesh& mesh, const StudyArgs& a) {
  std::mt19937 g(a.seed);
  std::uniform_real_distribution<double> u(-1, 1), m(0, 1);
  std::normal_distribution<double> n;
  const Eigen::Vector3d c = (mesh.bbox_min() + mesh.bbox_max()) / 2;
  const double size = (mesh.bbox_max() - mesh.bbox_min()).minCoeff() / 5;
  std::vector<Trial> out;
  for (int tries = 0; int(out.size()) < a.n; ++tries) {
    if (tries > 1000 * a.n) throw core::InputError("study: the probe planes rarely cut '" + a.mesh + "' at random poses");
    const Eigen::Quaterniond q = Eigen::Quaterniond(n(g), n(g), n(g), n(g)).normalized();  // uniform on SO(3)
    core::Pose T = core::Pose::Identity();
    T.linear() = q.toRotationMatrix();
    T.translation() = c + size * Eigen::Vector3d(u(g), u(g), u(g));
    const Eigen::Vector3d dt = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * a.t_max * m(g);
    const Eigen::Vector3d dr = Eigen::Vector3d(u(g), u(g), u(g)).normalized() * a.r_max * m(g) * M_PI / 180;
    core::Vector6d d;
    d << dt, dr;
    core::Pose S = T * core::exp_se3(d);
    features::View v1, v2;
    features::observe(slicer, features::ProbeKind::multi, T, v1, false, a.probe_fov);
    features::observe(slicer, features::ProbeKind::multi, S, v2, false, a.probe_fov);
    if (v1.missing >= 0 || v2.missing >= 0) continue;
    const auto e = core::pose_error(S, T);
    out.push_back({T, S, e.t_mm, e.r_deg});
  }
  return out;
}

// One trial with one method: the library's preset (vvs-full's search ranges are the study's
// t_max and r_max; its restart options and the invariant tolerance as given), the intraoperative
// data the mesh's exact sections at the truth.
Outcome run_one(const std::string& method, registration::Registration& reg, const Trial& t, const StudyArgs& a) {
  registration::Settings s = registration::preset(method);
  s.servo.keep_history = false;
  if (method == "vvs-full") {
    apply_restarts(a.restart, s.servo);
    s.servo.search_mm = a.t_max;
    s.servo.search_deg = a.r_max;
  }
  s.invariant_tolerance = a.invariant_tolerance;
  s.servo.fov = a.probe_fov;
  registration::Acquired in;
  in.exact = true;
  in.fov = a.probe_fov;
  in.sections.resize(3);
  for (int i = 0; i < 3; ++i) reg.slicer().slice(t.truth * features::probe_T_plane(i), in.sections[i]);
  Outcome o;
  try {
    const registration::Result r = reg.run(in, t.start, s);
    o.ms = r.timings.register_ms;
    o.status = registration::to_string(r.status);
    const auto e = core::pose_error(r.preop_T_probe, t.truth);
    o.t = e.t_mm;
    o.r = e.r_deg;
  } catch (const std::exception& e) {  // marked, and the study goes on
    o.status = "failed";
    o.t = o.r = INFINITY;
    o.error = e.what();
  }
  return o;
}

// A pose as "tx,ty,tz,rx,ry,rz" (mm, deg), quoted for the CSV, as `usvs servo --start/--goal` read it.
std::string pose_text(const core::Pose& T) {
  const core::Vector6d v = core::pose_to_vector(T);
  char buf[256];
  std::snprintf(buf, sizeof buf, "\"%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\"", v(0), v(1), v(2), v(3), v(4), v(5));
  return buf;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5))];
}

void write_plot(const std::string& path, const std::vector<std::string>& methods, const std::vector<Trial>& trials,
                const std::vector<std::vector<Outcome>>& res, const StudyArgs& a) {
  const int W = 760, H = 420, m = 55, bins = 5;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(img, {m, 30}, {W - 170, H - m}, cv::Scalar(0, 0, 0));
  cv::putText(img, "success rate against initial error (fraction of t-max, r-max)", {m, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0));
  for (int b = 0; b <= bins; ++b) {
    const int x = m + (W - 170 - m) * b / bins;
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.1f", double(b) / bins);
    cv::putText(img, buf, {x - 8, H - m + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  for (int k = 0; k <= 4; ++k) {
    const int y = H - m - (H - m - 30) * k / 4;
    cv::putText(img, std::to_string(25 * k) + "%", {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0));
  }
  const cv::Scalar colours[] = {{200, 0, 0}, {0, 150, 0}, {0, 0, 200}, {200, 0, 200}, {0, 150, 150}, {0, 110, 220}};
  for (std::size_t mi = 0; mi < methods.size(); ++mi) {
    std::vector<int> ok(bins, 0), all(bins, 0);
    for (std::size_t i = 0; i < trials.size(); ++i) {
      const double f = std::max(trials[i].t0 / a.t_max, trials[i].r0 / a.r_max);
      const int b = std::min(bins - 1, int(f * bins));
      ++all[b];
      ok[b] += res[mi][i].t < a.success_t && res[mi][i].r < a.success_r;
    }
    std::vector<cv::Point> pts;
    for (int b = 0; b < bins; ++b)
      if (all[b]) pts.emplace_back(m + int((W - 170 - m) * (b + 0.5) / bins), H - m - int((H - m - 30) * double(ok[b]) / all[b]));
    cv::polylines(img, pts, false, colours[mi % 6], 2, cv::LINE_AA);
    cv::putText(img, methods[mi], {W - 160, 50 + 20 * int(mi)}, cv::FONT_HERSHEY_SIMPLEX, 0.5, colours[mi % 6]);
  }
  save_png(path, img);
}

void run(const StudyArgs& a) {
  const std::vector<std::string> methods =
      split_list(a.methods, registration::preset_names(), "--methods");
  if (a.n < 1 || !(a.t_max >= 0) || !(a.r_max >= 0) || !(a.success_t > 0) || !(a.success_r > 0))
    throw core::InputError("study: --n must be >= 1, the ranges >= 0 and the thresholds > 0");
  check_restarts(a.restart);
  if (a.invariant_tolerance && !(*a.invariant_tolerance >= 0)) throw core::InputError("study: --invariant-tolerance must be >= 0");
  registration::Preop preop;
  preop.mesh = io::load_mesh(a.mesh);
  registration::Registration reg(preop);
  const std::vector<Trial> trials = draw_trials(reg.slicer(), reg.mesh(), a);

  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::vector<Outcome>> res(methods.size(), std::vector<Outcome>(trials.size()));
  std::atomic<std::size_t> next{0}, done{0};
  const std::size_t total = methods.size() * trials.size();
  std::mutex print;
  auto worker = [&] {
    registration::Registration mine(reg);  // shares the slicer's hierarchy, has its own scratch and ICP target
    for (std::size_t job; (job = next++) < total;) {
      const std::size_t mi = job / trials.size(), i = job % trials.size();
      res[mi][i] = run_one(methods[mi], mine, trials[i], a);
      const std::size_t d = ++done;
      std::lock_guard<std::mutex> lock(print);
      const int width = 40, filled = int(width * d / total);
      std::fprintf(stderr, "\rstudy [%s%s] %zu/%zu", std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(), d, total);
    }
  };
  std::vector<std::thread> pool;
  for (unsigned k = 0; k < threads; ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  std::fprintf(stderr, "\n");

  json j = {{"n", a.n}, {"t_max", a.t_max}, {"r_max", a.r_max}, {"success_t", a.success_t}, {"success_r", a.success_r},
            {"mesh", a.mesh}, {"seed", a.seed}, {"fov", fov_json(a.probe_fov)}, {"methods", json::object()}};
  for (std::size_t mi = 0; mi < methods.size(); ++mi) {
    std::vector<double> ts, rs, ms;
    int ok = 0, failed = 0;
    json statuses = json::object(), errors = json::array();
    for (std::size_t i = 0; i < res[mi].size(); ++i) {
      const auto& o = res[mi][i];
      ts.push_back(o.t);
      rs.push_back(o.r);
      ms.push_back(o.ms);
      ok += o.t < a.success_t && o.r < a.success_r;
      statuses[o.status] = statuses.value(o.status, 0) + 1;
      if (o.status == "failed") {
        ++failed;
        errors.push_back({{"run", i}, {"error", o.error}});
        std::fprintf(stderr, "study: %s, run %zu failed: %s\n", methods[mi].c_str(), i, o.error.c_str());
      }
    }
    j["methods"][methods[mi]] = {{"success_rate", double(ok) / double(trials.size())}, {"median_t_mm", quantile(ts, 0.5)},
                                 {"median_r_deg", quantile(rs, 0.5)},                 {"p95_t_mm", quantile(ts, 0.95)},
                                 {"p95_r_deg", quantile(rs, 0.95)},                   {"median_time_ms", quantile(ms, 0.5)},
                                 {"statuses", statuses},                              {"failed", failed}};
    if (failed > 0) {
      j["methods"][methods[mi]]["errors"] = errors;
      exit_status = 1;  // the study went on past them
    }
  }
  if (!a.out.empty()) {
    core::create_output_folder(a.out);
    core::write_file(a.out + "/study.csv", [&](std::ostream& f) {
      f.precision(10);
      f << "run,method,initial_t_mm,initial_r_deg,final_t_mm,final_r_deg,success,status,time_ms,truth,start\n";
      for (std::size_t mi = 0; mi < methods.size(); ++mi)
        for (std::size_t i = 0; i < trials.size(); ++i) {
          const auto& o = res[mi][i];
          f << i << ',' << methods[mi] << ',' << trials[i].t0 << ',' << trials[i].r0 << ',' << o.t << ',' << o.r << ','
            << (o.t < a.success_t && o.r < a.success_r) << ',' << o.status << ',' << o.ms << ',' << pose_text(trials[i].truth)
            << ',' << pose_text(trials[i].start) << '\n';
        }
    });
    write_plot(a.out + "/success.png", methods, trials, res, a);
  }
  j["peak_rss_mb"] = peak_rss_mb();
  if (a.json) {
    print_json(j);
    return;
  }
  std::printf("%d runs on %s, starts within %.1f mm and %.1f deg; success: below %.2f mm and %.2f deg\n", a.n, a.mesh.c_str(), a.t_max,
              a.r_max, a.success_t, a.success_r);
  std::printf("%-15s %8s %10s %10s %10s %10s %10s\n", "method", "success", "med mm", "med deg", "p95 mm", "p95 deg", "med ms");
  for (const auto& mname : methods) {
    const json& x = j["methods"][mname];
    std::printf("%-15s %7.1f%% %10.4f %10.4f %10.4f %10.4f %10.2f%s\n", mname.c_str(), 100 * x["success_rate"].get<double>(),
                x["median_t_mm"].get<double>(), x["median_r_deg"].get<double>(), x["p95_t_mm"].get<double>(),
                x["p95_r_deg"].get<double>(), x["median_time_ms"].get<double>(),
                x["failed"].get<int>() > 0 ? ("  (" + std::to_string(x["failed"].get<int>()) + " failed)").c_str() : "");
  }
}
}  // namespace

void add_study(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  CLI::App* sub = app.add_subcommand("study", "Convergence study: N random starts on a mesh, every method, all cores");
  sub->add_option("--mesh", a->mesh, "closed surface mesh")->required();
  sub->add_option("--n", a->n, "number of random trials")->capture_default_str();
  sub->add_option("--t-max", a->t_max, "largest initial translation error (mm)")->capture_default_str();
  sub->add_option("--r-max", a->r_max, "largest initial rotation error (deg)")->capture_default_str();
  sub->add_option("--methods", a->methods, "comma-separated: vvs-full, vvs-paper, vvs-simplified, single, icp, icp-plane")->capture_default_str();
  sub->add_option("--success-t", a->success_t, "success: final translation error below (mm)")->capture_default_str();
  sub->add_option("--success-r", a->success_r, "success: final rotation error below (deg)")->capture_default_str();
  sub->add_option("--seed", a->seed, "random seed")->capture_default_str();
  add_restart_options(sub, a->restart, false);  // vvs-full's
  sub->add_option("--invariant-tolerance", a->invariant_tolerance, "vvs: largest deviation of the unused invariants at a match (default 1e-6, 1e-4 for a body of revolution)");
  add_fov_options(sub, a->fov);
  sub->add_option("--out", a->out, "folder for study.csv and success.png");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] {
    a->probe_fov = parse_fov_args(a->fov);
    run(*a);
  });
}

}  // namespace usvs::app
