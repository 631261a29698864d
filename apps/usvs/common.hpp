#pragma once
// Shared by the subcommands: poses, JSON, output.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "usvs/core/pose.hpp"
#include "usvs/features/probe.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace usvs::app {

using nlohmann::json;

[[nodiscard]] json to_json(const Eigen::MatrixXd& M);  // rows of numbers
[[nodiscard]] json vec_json(const Eigen::VectorXd& v);
[[nodiscard]] json pose_json(const core::Pose& T);    // [tx, ty, tz, rx, ry, rz] (mm, deg)
[[nodiscard]] json pose_error_json(const core::PoseError& e);
[[nodiscard]] features::ProbeKind parse_probe(const std::string& s);
/// JSON document to stdout (numbers in shortest round-trip form).
void print_json(const json& j);
/// "a,b,c" -> {"a", "b", "c"}, each checked against `allowed` (InputError naming `option`).
[[nodiscard]] std::vector<std::string> split_list(const std::string& s, const std::vector<std::string>& allowed,
                                                  const std::string& option);
/// Milliseconds since t0.
[[nodiscard]] double ms_since(std::chrono::steady_clock::time_point t0);
/// The process's peak resident memory so far (getrusage), in MB.
[[nodiscard]] double peak_rss_mb();

/// The restarts of the servo loop, one set of options for usvs servo, register and study.
struct RestartArgs {
  std::optional<int> restarts;  ///< default: 64 for the multi-plane probe, 0 for the single plane
  int search = 1000;
  double search_mm = 25, search_deg = 90, restart_mm = 10, restart_deg = 60;
};
/// --restarts, --search, --restart-mm, --restart-deg and, with `ranges`, --search-mm and
/// --search-deg (usvs study takes its ranges from --t-max and --r-max).
void add_restart_options(CLI::App* sub, RestartArgs& r, bool ranges = true);
/// Throws InputError for a negative count or range.
void check_restarts(const RestartArgs& r);
/// Checks them and sets them in `opt`, for opt.probe.
void apply_restarts(const RestartArgs& r, servo::ServoOptions& opt);

/// The field of view of each plane (docs/cli.md): --fov for all three, --fov-us0/1/2 for one.
struct FovArgs {
  std::string all = "none";
  std::string plane[3];
};
void add_fov_options(CLI::App* sub, FovArgs& f);
/// Parses them (InputError naming the option on a bad spec).
[[nodiscard]] features::ProbeFov parse_fov_args(const FovArgs& f);
[[nodiscard]] json fov_json(const features::ProbeFov& fov);  // {"US0": spec, "US1": ..., "US2": ...}

/// SIGINT, SIGTERM and SIGHUP end usvs with 128 + the signal's number after removing the output
/// files not finished (interrupt.cpp); called first in main, before any thread starts.
void handle_interrupts();

/// Set by a subcommand: 1 when the work ran but did not succeed (docs/cli.md).
inline int exit_status = 0;

// Subcommand registration: each adds itself to the app and sets its callback.
void add_features(CLI::App& app);
void add_servo(CLI::App& app);
void add_phantom(CLI::App& app);
void add_mesh(CLI::App& app);
void add_register(CLI::App& app);
void add_table(CLI::App& app);
void add_study(CLI::App& app);
void add_track(CLI::App& app);

}  // namespace usvs::app
