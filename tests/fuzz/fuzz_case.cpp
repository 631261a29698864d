// Fuzz target: case files (docs/cli.md "A case file"), as `usvs register` reads them: the bytes
// are a case file, read and checked by registration::read_case. The files it names are looked
// up beside it, in the target's scratch folder, where there are none: the parsing and the
// checks before loading are what is fuzzed.
#include "fuzz_input.hpp"
#include "usvs/registration/case_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = usvs::fuzz::write_file("case.json", std::string_view(reinterpret_cast<const char*>(data), size));
  usvs::fuzz::expect_ok_or_input_error([&] { (void)usvs::registration::read_case(path); });
  return 0;
}
