#pragma once
/// Registration case files (JSON, docs/cli.md "A case file"): read into plain descriptions,
/// and run as `usvs register CASE --json` runs them.
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "usvs/core/pose.hpp"
#include "usvs/registration/registration.hpp"

namespace usvs::registration {

/// A case file, read: the preoperative and intraoperative descriptions (files loaded, paths
/// relative to the case file), the start and the truth (both preop_T_probe).
struct Case {
  std::string path;
  Preop preop;
  std::string preop_key;  ///< identifies the preoperative description (files and settings)
  Intraop intraop;
  core::Pose init = core::Pose::Identity();
  std::optional<core::Pose> truth;
};

/// Reads and checks a case file. Every fault — unreadable file, JSON that does not parse or
/// holds a number out of range, a missing or mistyped key, a pose or size out of range, a
/// file it names that cannot be read — is a core::InputError whose text starts with
/// "case 'PATH': " and names the key.
[[nodiscard]] Case read_case(const std::string& path);

/// What `usvs register CASE --json` computes and prints, for a method (a preset name, or
/// `settings` as given): the case run from its start, evaluated against its truth (or by the
/// centroid check), `fit` per plane, timings. `document` is the JSON text the command line
/// prints (docs/cli.md lists its fields). Preoperative sides are prepared once per process
/// and description (a table runs many cases on one volume).
struct CaseRun {
  Case c;
  std::shared_ptr<Registration> preop;  ///< the prepared preoperative side (shared by the cache)
  Result result;
  std::optional<Evaluation> evaluation;
  std::string document;  ///< JSON text
};
[[nodiscard]] CaseRun run_case(const std::string& path, std::string_view method, const Settings& settings,
                               const Progress& progress = {});
[[nodiscard]] CaseRun run_case(const std::string& path, std::string_view method = "vvs", const Progress& progress = {});

/// The same document as a JSON string: `usvs register PATH --method METHOD --json`.
[[nodiscard]] std::string register_case_json(const std::string& path, std::string_view method = "vvs");

}  // namespace usvs::registration
