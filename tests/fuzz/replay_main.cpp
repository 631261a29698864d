// Replays fuzz inputs through a fuzz target's entry function without libFuzzer, in the normal
// (gcc) build: `replay_TARGET [--valid DIR] DIR_OR_FILE...` runs every file (folders
// recursively, in name order); the inputs under --valid must also be accepted (seeds: valid
// files). ctest runs it over tests/fuzz/corpus/TARGET (--valid) and tests/fuzz/regressions/TARGET
// (docs/fuzzing.md). Exits 0 when every input ran (a crash ends the process) and every seed was
// accepted; 1 otherwise or when no input was found.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<std::pair<fs::path, bool>> files;  // and whether it must be accepted
  for (int i = 1; i < argc; ++i) {
    const bool valid = std::string(argv[i]) == "--valid" && i + 1 < argc;
    const fs::path p = argv[valid ? ++i : i];
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().filename().string()[0] != '.' && e.path().filename() != "README.md")
          files.emplace_back(e.path(), valid);
    } else if (fs::is_regular_file(p)) {
      files.emplace_back(p, valid);
    } else {
      std::fprintf(stderr, "replay: no such file or folder: %s\n", argv[i]);
      return 1;
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "replay: no inputs\n");
    return 1;
  }
  int refused_seeds = 0;
  for (const auto& [f, valid] : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", f.c_str(), bytes.size());
    usvs::fuzz::last_rejection.clear();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    if (!usvs::fuzz::last_rejection.empty())
      std::fprintf(stderr, "replay:   refused%s: %s\n", valid ? " (a seed: FAIL)" : "", usvs::fuzz::last_rejection.c_str());
    refused_seeds += valid && !usvs::fuzz::last_rejection.empty();
  }
  std::printf("replay: %zu inputs, no crash, %d seeds refused\n", files.size(), refused_seeds);
  return refused_seeds == 0 ? 0 : 1;
}
