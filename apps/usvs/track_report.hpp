#pragma once
// usvs track --out DIR: the time series of every run (CSV) and plots (PNG) of the errors and
// of the motion. Each file is written whole or not at all.
#include <string>
#include <vector>

#include "usvs/tracking/tracking.hpp"

namespace usvs::app {

/// series_CONTROLLER.csv per run, errors.png (translation and rotation error against time, one
/// colour per controller), motion.png (the object's translation and rotation against time).
void write_track_report(const std::string& dir, const std::vector<tracking::TrackResult>& runs);

}  // namespace usvs::app
