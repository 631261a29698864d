#pragma once
// Pictures and tables for --out DIR: the planes with current (green) and desired (red)
// contours, a convergence plot, iterations.csv. Each file is written whole or not at all.
#include <string>

#include "usvs/features/probe.hpp"
#include "usvs/servo/servo_loop.hpp"

namespace cv {
class Mat;
}

namespace usvs::app {

/// Writes a PNG whole or not at all (core::write_file).
void save_png(const std::string& path, const cv::Mat& img);

/// Everything --out writes for a servo run: iterations.csv, the plane pictures at start and
/// end, convergence.png (the paper's features of the desired view's probe; truth may be null).
void write_servo_report(const std::string& dir, const servo::ServoResult& r, const features::View& start,
                        const features::View& end, const features::View& desired, const core::Pose* truth);

}  // namespace usvs::app
