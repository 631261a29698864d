#pragma once
/// Plain polygon measures on a loop's vertices (plane coordinates, mm), shared by the stages
/// that sort loops into outer loops and holes.
#include <Eigen/Core>
#include <vector>

namespace usvs::core {

/// The shoelace area: positive for a counter-clockwise polygon, negative for a clockwise one.
[[nodiscard]] double signed_area(const std::vector<Eigen::Vector2d>& polygon);

/// Whether p is inside the closed polygon (even-odd rule; a point on an edge may go either way).
[[nodiscard]] bool contains(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p);

}  // namespace usvs::core
