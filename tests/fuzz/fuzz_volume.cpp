// Fuzz target: io::load_volume on every volume format. The first byte picks the extension
// (byte % 8: .mha, .mhd, .nrrd, .nhdr, .nii, .nii.gz, .inr, .inr.gz); the rest is the file, up
// to a line "#usvs-fuzz-data" after which the bytes go to "data.raw" beside it (the data file
// of a detached .mhd or .nhdr header; docs/fuzzing.md).
#include <array>

#include "fuzz_input.hpp"
#include "usvs/io/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static constexpr std::array<const char*, 8> extensions{".mha", ".mhd", ".nrrd", ".nhdr", ".nii", ".nii.gz", ".inr", ".inr.gz"};
  static constexpr std::string_view marker = "\n#usvs-fuzz-data\n";
  if (size < 1) return 0;
  std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1), detached;
  if (const std::size_t at = bytes.find(marker); at != std::string_view::npos) {
    detached = bytes.substr(at + marker.size());
    bytes = bytes.substr(0, at + 1);
  }
  usvs::fuzz::write_file("data.raw", detached);
  const std::string path = usvs::fuzz::write_file(std::string("volume") + extensions[data[0] % extensions.size()], bytes);
  usvs::fuzz::expect_ok_or_input_error([&] { (void)usvs::io::load_volume(path); });
  return 0;
}
