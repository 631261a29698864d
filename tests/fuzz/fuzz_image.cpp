// Fuzz target: imaging::load_image on PNG bytes, then, for an image it accepts, segment with
// Otsu's threshold (docs/fuzzing.md).
#include <limits>

#include "fuzz_input.hpp"
#include "usvs/imaging/probe_images.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = usvs::fuzz::write_file("image.png", std::string_view(reinterpret_cast<const char*>(data), size));
  usvs::fuzz::expect_ok_or_input_error([&] {
    const usvs::imaging::PlaneImage image = usvs::imaging::load_image(path, Eigen::Vector2d(0.3, 0.3), Eigen::Vector2d(0, 0));
    usvs::imaging::SegmentOptions opt;
    opt.iso = std::numeric_limits<double>::quiet_NaN();
    if (std::size_t(image.width) * std::size_t(image.height) <= 256 * 256) (void)usvs::imaging::segment(image, opt);
  });
  return 0;
}
