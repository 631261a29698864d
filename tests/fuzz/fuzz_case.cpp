// Fuzz target: case-file parsing. The bytes are parsed as JSON the way a case file is
// (docs/cli.md "A case file"); every string under a pose key (probe_pose, init, init_error,
// truth) is then read as a pose (core::parse_pose).
#include <nlohmann/json.hpp>

#include "fuzz_input.hpp"
#include "usvs/core/pose.hpp"

namespace {
void poses_in(const nlohmann::json& j, int depth) {
  if (depth > 64 || !j.is_structured()) return;
  if (j.is_object())
    for (const char* key : {"probe_pose", "init", "init_error", "truth"})
      if (j.contains(key) && j.at(key).is_string())
        usvs::fuzz::expect_ok_or_input_error([&] { (void)usvs::core::parse_pose(j.at(key).get<std::string>()); });
  for (const auto& e : j) poses_in(e, depth + 1);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(data, data + size);
  } catch (const nlohmann::json::parse_error&) {
    return 0;  // the CLI's "not valid JSON" (exit 2)
  }
  poses_in(j, 0);
  return 0;
}
