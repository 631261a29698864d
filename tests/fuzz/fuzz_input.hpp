#pragma once
// Shared by the fuzz targets (docs/fuzzing.md): the bytes as a file in a private folder, and
// which exceptions are the contract's answer to bad input (docs/cli.md: exit status 2).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "usvs/core/errors.hpp"

namespace usvs::fuzz {

/// A folder of this process's own under $TMPDIR, removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::string t = (std::filesystem::temp_directory_path() / "usvs-fuzz-XXXXXX").string();
    if (!mkdtemp(t.data())) throw std::runtime_error("fuzz: cannot create a scratch folder");
    std::atexit([] { std::error_code ec; std::filesystem::remove_all(scratch_dir(), ec); });
    return std::filesystem::path(t);
  }();
  return dir;
}

/// Writes `bytes` to scratch_dir()/name (replacing it) and returns the path.
inline std::string write_file(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("fuzz: cannot write " + p.string());
  return p.string();
}

/// Why the last input was refused (empty: accepted); the replay driver checks that seeds are accepted.
inline std::string last_rejection;

/// Runs `f`; the exceptions that the CLI turns into "usvs: error: ..." and exit 2 are the
/// expected answer to bad input. Anything else escapes, and the fuzzer reports it as a crash
/// (the CLI would say "internal error", exit 3).
template <class F>
void expect_ok_or_input_error(F&& f) {
  last_rejection.clear();
  try {
    f();
  } catch (const core::InputError& e) {
    last_rejection = e.what();
  } catch (const std::filesystem::filesystem_error& e) {
    last_rejection = e.what();
  } catch (const std::invalid_argument& e) {
    last_rejection = e.what();
  }
}

}  // namespace usvs::fuzz
