// usvs register CASE.json: registration by multi-plane virtual visual servoing (paper IV), or
// PCL's ICP on the same data (--method icp|icp-plane). The case format is in docs/cli.md.
// The work is the library's (registration/case_file.hpp): flags in, one call, printing out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "common.hpp"
#include "report.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/registration/case_file.hpp"
#include "usvs/registration/slicer_files.hpp"

namespace usvs::app {

namespace {
// Flags override the method's preset only where given (docs/cli.md).
struct RegisterArgs {
  std::string case_file, method = "vvs", out;
  std::optional<std::string> matrix, features;
  std::optional<int> max_iter;
  std::optional<double> gain, invariant_tolerance, residual_tolerance;
  RestartArgs restart;
  CLI::App* sub = nullptr;  // to tell given flags from defaults
  bool json = false;
};

// The flags given, as changes to the method's preset (the library applies and checks them).
registration::Settings settings_of(const RegisterArgs& a) {
  registration::SettingsChanges c;
  c.matrix = a.matrix;
  c.features = a.features;
  c.max_iterations = a.max_iter;
  c.gain = a.gain;
  c.restarts = a.restart.restarts;
  auto given = [&](const char* flag, auto value) { return a.sub->count(flag) ? std::optional(value) : std::nullopt; };
  c.search_samples = given("--search", a.restart.search);
  c.search_mm = given("--search-mm", a.restart.search_mm);
  c.search_deg = given("--search-deg", a.restart.search_deg);
  c.restart_mm = given("--restart-mm", a.restart.restart_mm);
  c.restart_deg = given("--restart-deg", a.restart.restart_deg);
  c.invariant_tolerance = a.invariant_tolerance;
  c.residual_tolerance = a.residual_tolerance;
  return registration::settings_for(a.method, c);
}

void progress(const std::string& s) { std::fprintf(stderr, "register: %s\n", s.c_str()); }

// --out DIR: the files for 3D Slicer (every method; docs/conventions.md), and the servo's
// iterations and pictures (VVS).
void write_outputs(const std::string& dir, const registration::CaseRun& run) {
  const registration::Result& r = run.result;
  std::filesystem::create_directories(dir);
  registration::write_itk_transform(dir + "/T_reg.tfm", r.preop_T_probe);
  registration::write_vtk_mesh(dir + "/preop_mesh.vtk", run.preop->mesh());
  registration::write_vtk_sections(dir + "/intraop_contours.vtk", r.intraop.sections, r.preop_T_probe);
  registration::write_vtk_sections(dir + "/virtual_sections.vtk", r.preop_sections, r.preop_T_probe);
  if (r.method != registration::Method::vvs) return;
  const features::ProbeKind kind = r.preop_sections.size() == 1 ? features::ProbeKind::single : features::ProbeKind::multi;
  features::View start, end, desired;
  features::observe_sections(kind, r.start_sections, start);
  features::observe_sections(kind, r.preop_sections, end);
  features::observe_sections(kind, {r.intraop.sections.begin(), r.intraop.sections.begin() + long(r.preop_sections.size())}, desired);
  servo::ServoResult history;
  history.history = r.history;
  write_servo_report(dir, history, start, end, desired, run.c.truth ? &*run.c.truth : nullptr);
}

void run(const RegisterArgs& a) {
  const registration::CaseRun run = registration::run_case(a.case_file, a.method, settings_of(a), progress);
  if (!a.out.empty()) write_outputs(a.out, run);
  exit_status = run.result.converged() ? 0 : 1;
  if (a.json) {
    std::printf("%s\n", run.document.c_str());  // the library's document, as it is
    return;
  }
  const json j = json::parse(run.document);
  std::printf("%s: %s after %d iterations, %.2f ms (prepare %.2f ms)\n", j["method"].get<std::string>().c_str(), j["status"].get<std::string>().c_str(),
              j["iterations"].get<int>(), j["time_ms"].get<double>(), j["prepare_ms"].get<double>());
  std::printf("T_reg: %s\n", j["T_reg"].dump().c_str());
  if (j.contains("pose_error")) {
    std::printf("pose error: %.3f mm, %.3f deg (initial %.3f mm, %.3f deg)\n", j["pose_error"]["t_mm"].get<double>(),
                j["pose_error"]["r_deg"].get<double>(), j["initial_pose_error"]["t_mm"].get<double>(),
                j["initial_pose_error"]["r_deg"].get<double>());
    if (j.contains("pose_error_modulo_roll"))
      std::printf("pose error without the roll about the object's axis (unobservable): %.3f mm, %.3f deg\n",
                  j["pose_error_modulo_roll"]["t_mm"].get<double>(), j["pose_error_modulo_roll"]["r_deg"].get<double>());
  }
  for (const auto& p : j["fit"]["planes"])
    std::printf("fit %s: contour distance mean %.3f, p95 %.3f, max %.3f mm; Dice %.4f\n", p["plane"].get<std::string>().c_str(),
                p["mean_mm"].is_number() ? p["mean_mm"].get<double>() : INFINITY, p["p95_mm"].is_number() ? p["p95_mm"].get<double>() : INFINITY,
                p["max_mm"].is_number() ? p["max_mm"].get<double>() : INFINITY, p["dice"].get<double>());
  if (j["fit"]["gated"].get<bool>()) {
    const json& f = j["fit"];
    std::printf("pose uncertainty from the contour distances: %.3f mm, %.3f deg\n", f["uncertainty_mm"].get<double>(),
                f["uncertainty_deg"].get<double>());
    std::printf("fit %s the tolerance (p95 <= %.3f mm, Dice >= %.2f, uncertainty <= %.2f mm and %.2f deg)\n",
                f["within_tolerance"].get<bool>() ? "within" : "OUTSIDE", f["p95_tolerance_mm"].get<double>(), f["min_dice"].get<double>(),
                f["max_uncertainty_mm"].get<double>(), f["max_uncertainty_deg"].get<double>());
  }
  if (j.contains("centroid_check")) std::printf("centroid distance along a 20 mm move in z: at most %.3f mm\n", j["centroid_check"]["max_d_mm"].get<double>());
}
}  // namespace

namespace {
struct TableArgs {
  std::vector<std::string> cases;
  std::string methods = "vvs-full,vvs-simplified,icp,icp-plane", title;
  bool json = false, markdown = false;
};

void run_table(const TableArgs& t) {
  const std::vector<std::string> methods = split_list(t.methods, registration::preset_names(), "--methods");
  json all = json::object();
  int failed = 0;
  for (const auto& m : methods) {
    all[m] = json::array();
    for (std::size_t i = 0; i < t.cases.size(); ++i) {
      std::fprintf(stderr, "table: %s, case %zu/%zu (%s)\n", m.c_str(), i + 1, t.cases.size(), t.cases[i].c_str());
      // A case that fails is marked and the table goes on; the exit status is 1 at the end.
      try {
        json r = json::parse(registration::run_case(t.cases[i], m, progress).document);
        if (!r.contains("pose_error")) throw core::InputError("case '" + t.cases[i] + "' has no 'truth': a table needs it");
        all[m].push_back(r);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "table: case '%s' failed: %s\n", t.cases[i].c_str(), e.what());
        all[m].push_back({{"case", t.cases[i]}, {"method", m}, {"status", "failed"}, {"error", e.what()}});
        ++failed;
      }
    }
  }
  if (failed > 0) exit_status = 1;
  if (t.json) {
    print_json(all);
    return;
  }
  // The paper's form: initial and final error components per pose, then mean and sd.
  const char* rows[6] = {"tx (mm)", "ty (mm)", "tz (mm)", "Rx (deg)", "Ry (deg)", "Rz (deg)"};
  const bool md = t.markdown;
  const std::string sep = md ? " | " : "  ";
  if (!t.title.empty()) std::printf(md ? "### %s\n\n" : "%s\n", t.title.c_str());
  auto ran = [](const json& x) { return x.contains("pose_error"); };
  for (const auto& m : methods) {
    const json& rs = all[m];
    std::printf(md ? "\n**%s**\n\n| error" : "\n%s\n%-9s", m.c_str(), md ? "" : "");
    for (std::size_t i = 0; i < rs.size(); ++i) std::printf("%s%s%zu init%sfinal", sep.c_str(), md ? "pose " : "p", i + 1, sep.c_str());
    std::printf(md ? " |\n|---" : "\n");
    if (md) {
      for (std::size_t i = 0; i < 2 * rs.size(); ++i) std::printf("|---:");
      std::printf("|\n");
    }
    for (int r = 0; r < 6; ++r) {
      std::printf(md ? "| %s" : "%-9s", rows[r]);
      for (const auto& x : rs)
        if (ran(x))
          std::printf("%s%.2f%s%.2f", sep.c_str(), x["initial_pose_error"]["components"][r].get<double>(), sep.c_str(),
                      x["pose_error"]["components"][r].get<double>());
        else
          std::printf("%sfailed%s-", sep.c_str(), sep.c_str());
      std::printf(md ? " |\n" : "\n");
    }
    const bool roll = std::any_of(rs.begin(), rs.end(), [](const json& x) { return x.contains("pose_error_modulo_roll"); });
    if (roll)  // a body of revolution: what can be registered
      for (const char* f : {"t_mm", "r_deg"}) {
        std::printf(md ? "| %s" : "%-9s", std::string(f) == "t_mm" ? "|t| w/o roll" : "angle w/o roll");
        for (const auto& x : rs)
          if (x.contains("pose_error_modulo_roll")) std::printf("%s%s%.2f", sep.c_str(), sep.c_str(), x["pose_error_modulo_roll"][f].get<double>());
          else std::printf("%s%s-", sep.c_str(), sep.c_str());
        std::printf(md ? " |\n" : "\n");
      }
    // The fit at T_reg (worst plane) and the status of each case.
    auto worst = [](const json& x, const char* field, bool largest) {
      double w = largest ? 0 : 1;
      for (const auto& p : x["fit"]["planes"]) {
        const double v = p[field].is_number() ? p[field].get<double>() : INFINITY;
        w = largest ? std::max(w, v) : std::min(w, v);
      }
      return w;
    };
    std::printf(md ? "| %s" : "%-9s", "fit p95 mm");
    for (const auto& x : rs)
      if (ran(x)) std::printf("%s%s%.2f", sep.c_str(), sep.c_str(), worst(x, "p95_mm", true));
      else std::printf("%s%s-", sep.c_str(), sep.c_str());
    std::printf(md ? " |\n| %s" : "\n%-9s", "Dice");
    for (const auto& x : rs)
      if (ran(x)) std::printf("%s%s%.3f", sep.c_str(), sep.c_str(), worst(x, "dice", false));
      else std::printf("%s%s-", sep.c_str(), sep.c_str());
    std::printf(md ? " |\n| %s" : "\n%-9s", "status");
    for (const auto& x : rs) std::printf("%s%s%s", sep.c_str(), sep.c_str(), x["status"].get<std::string>().c_str());
    std::printf(md ? " |\n" : "\n");
    std::vector<const json*> ok_runs;
    for (const auto& x : rs)
      if (ran(x)) ok_runs.push_back(&x);
    auto stats = [&](const char* key, const char* field) {
      double s = 0, s2 = 0, n = 0;
      for (const json* x : ok_runs)
        if (x->contains(key)) {
          const double v = (*x)[key][field].get<double>();
          s += v;
          s2 += v * v;
          n += 1;
        }
      const double mean = n > 0 ? s / n : NAN;
      return std::pair{mean, n > 0 ? std::sqrt(std::max(0.0, s2 / n - mean * mean)) : NAN};
    };
    const auto [mt, st] = stats("pose_error", "t_mm");
    const auto [mr, sr] = stats("pose_error", "r_deg");
    std::map<std::string, int> count;
    double ms = 0;
    for (const json* x : ok_runs) {
      ++count[(*x)["status"].get<std::string>()];
      ms += (*x)["time_ms"].get<double>() / double(ok_runs.size());
    }
    std::string statuses;
    for (const auto& [name, n] : count)
      if (name != "converged") statuses += ", " + std::to_string(n) + " " + name;
    if (ok_runs.size() < rs.size()) statuses += ", " + std::to_string(rs.size() - ok_runs.size()) + " failed";
    std::printf(md ? "\n" : "");
    std::printf("%s: final error %.3f mm (sd %.3f), %.3f deg (sd %.3f); %d/%zu converged%s; mean time %.1f ms\n", m.c_str(), mt, st,
                mr, sr, count["converged"], rs.size(), statuses.c_str(), ms);
    if (roll) {
      const auto [mt2, st2] = stats("pose_error_modulo_roll", "t_mm");
      const auto [mr2, sr2] = stats("pose_error_modulo_roll", "r_deg");
      std::printf(md ? "\n" : "");
      std::printf("%s, with the unobservable roll about the object's axis factored out: %.3f mm (sd %.3f), %.3f deg (sd %.3f)\n",
                  m.c_str(), mt2, st2, mr2, sr2);
    }
  }
}
}  // namespace

void add_table(CLI::App& app) {
  auto t = std::make_shared<TableArgs>();
  CLI::App* sub = app.add_subcommand("table", "Run registration cases with several methods and print the paper's Table I");
  sub->add_option("cases", t->cases, "case files with a truth")->required();
  sub->add_option("--methods", t->methods, "comma-separated presets: vvs-full, vvs-paper, vvs-simplified, single, icp, icp-plane")->capture_default_str();
  sub->add_option("--title", t->title, "a title line");
  sub->add_flag("--markdown", t->markdown, "print Markdown tables");
  sub->add_flag("--json", t->json, "print every result as JSON");
  sub->callback([t] { run_table(*t); });
}

void add_register(CLI::App& app) {
  auto a = std::make_shared<RegisterArgs>();
  CLI::App* sub = app.add_subcommand("register", "Register intraoperative images to preoperative data (case file, docs/cli.md)");
  a->sub = sub;
  sub->add_option("case", a->case_file, "case file (JSON)")->required();
  sub->add_option("--method", a->method,
                  "a preset: vvs (= vvs-full, multi-plane virtual visual servoing), vvs-paper, vvs-simplified, single, icp or "
                  "icp-plane (PCL); the flags below change it")
      ->capture_default_str();
  sub->add_option("--matrix", a->matrix, "full or simplified (vvs)");
  sub->add_option("--features", a->features, "extended (default with --matrix full) or paper (vvs; see usvs servo --help)");
  add_restart_options(sub, a->restart);
  sub->add_option("--gain", a->gain, "lambda of eq. 1 (vvs; default 1)");
  sub->add_option("--max-iter", a->max_iter, "iteration limit (default 500)");
  sub->add_option("--invariant-tolerance", a->invariant_tolerance,
                  "largest deviation of the unused invariants accepted at a feature match (default 0.1 for images, 1e-6 "
                  "for an intraoperative mesh, 1e-4 for a body of revolution)");
  sub->add_option("--residual-tolerance", a->residual_tolerance,
                  "|s - s*| accepted as a match once it stops decreasing (default 0.05 for images, 1e-5 for a mesh)");
  sub->add_option("--out", a->out,
                  "folder for T_reg.tfm (ITK transform), preop_mesh.vtk, intraop_contours.vtk and virtual_sections.vtk "
                  "(3D Slicer models, preoperative frame) and, for vvs, iterations.csv, plane pictures and convergence.png");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
