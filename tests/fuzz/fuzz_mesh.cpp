// Fuzz target: io::load_mesh on every mesh format. The first byte picks the file's extension
// (byte % 4: .ply, .stl, .obj, .off), the rest is the file (docs/fuzzing.md).
#include <array>

#include "fuzz_input.hpp"
#include "usvs/io/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static constexpr std::array<const char*, 4> extensions{".ply", ".stl", ".obj", ".off"};
  if (size < 1) return 0;
  const std::string path = usvs::fuzz::write_file(std::string("mesh") + extensions[data[0] % extensions.size()],
                                                  std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  usvs::fuzz::expect_ok_or_input_error([&] { (void)usvs::io::load_mesh(path); });
  return 0;
}
