// Fuzz target: imaging::segment on small images. Bytes 0-1: width and height (1 to 64 pixels),
// byte 2: options (bit 0: Otsu's threshold, else 127.5; bit 1: object below the threshold;
// bits 2-3: smoothing 0, 0.3, 0.6 or 2 mm; bits 4-5: speckle fraction 0, 0.02, 0.5, 1), byte 3:
// pixel size 0.05 to 2.6 mm; then the pixels, row-major, one byte each (missing ones are 0).
#include <array>
#include <limits>

#include "fuzz_input.hpp"
#include "usvs/imaging/probe_images.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  usvs::imaging::PlaneImage image;
  image.width = 1 + data[0] % 64;
  image.height = 1 + data[1] % 64;
  const std::uint8_t flags = data[2];
  image.spacing = Eigen::Vector2d::Constant(0.05 + 0.01 * data[3]);
  image.origin = Eigen::Vector2d(image.width / 2.0, 0);
  image.pixels.assign(std::size_t(image.width) * image.height, 0.0f);
  for (std::size_t i = 0; i < image.pixels.size() && 4 + i < size; ++i) image.pixels[i] = float(data[4 + i]);
  usvs::imaging::SegmentOptions opt;
  opt.iso = (flags & 1) ? std::numeric_limits<double>::quiet_NaN() : 127.5;
  opt.below = flags & 2;
  opt.smoothing_mm = std::array<double, 4>{0, 0.3, 0.6, 2}[(flags >> 2) & 3];
  opt.min_area_fraction = std::array<double, 4>{0, 0.02, 0.5, 1}[(flags >> 4) & 3];
  usvs::fuzz::expect_ok_or_input_error([&] {
    double threshold = 0;
    const usvs::core::Section s = usvs::imaging::segment(image, opt, &threshold);
    (void)usvs::imaging::touches_border(image, opt, threshold);
    (void)s;
  });
  return 0;
}
