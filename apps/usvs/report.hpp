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

/// Writes a PNG under a temporary name, then renames it.
void save_png(const std::string& path, const cv::Mat& img);

/// plane_<name>_<tag>.png for each plane of the view, with the desired contours over them.
void write_plane_images(const std::string& dir, const std::string& tag, const features::View& current,
                        const features::View& desired);
/// convergence.png: log10 |e_i| of each feature and the pose error against the iteration.
/// truth may be null (no pose error then).
void write_convergence_plot(const std::string& dir, const servo::ServoResult& r, const features::FeatureSet& set,
                            const core::Pose* truth);
/// iterations.csv: iteration, s, s*, |e|, pose error (t mm, r deg) when truth is given.
void write_iterations_csv(const std::string& dir, const servo::ServoResult& r, const features::FeatureSet& set,
                          const Eigen::VectorXd& s_star, const core::Pose* truth);

}  // namespace usvs::app
