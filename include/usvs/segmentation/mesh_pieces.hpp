#pragma once
/// The connected pieces of a closed surface mesh, and which of them to keep (the speckle and
/// noise pieces of a segmented real volume are small).
#include <cstddef>
#include <string>
#include <vector>

#include "usvs/core/mesh.hpp"

namespace usvs::segmentation {

/// Which pieces to keep: every one, the largest, or those whose volume is at least `fraction`
/// of the largest one's. A piece is a connected solid: an outer shell with the cavities
/// (inner, inward-facing shells) that it encloses; its volume is the enclosed volume net of
/// its cavities, and its cavities go with it.
struct KeepPieces {
  enum class Mode { all, largest, fraction };
  Mode mode = Mode::fraction;
  double fraction = 0.05;  ///< the default: docs/cli.md (usvs mesh --keep-pieces)

  [[nodiscard]] static KeepPieces all() { return {Mode::all, 0}; }
  [[nodiscard]] static KeepPieces largest() { return {Mode::largest, 1}; }
  [[nodiscard]] static KeepPieces above(double fraction) { return {Mode::fraction, fraction}; }
  [[nodiscard]] std::string to_string() const;
};

/// "all", "largest" or a fraction in (0, 1] ("0.05"); InputError otherwise.
[[nodiscard]] KeepPieces parse_keep_pieces(const std::string& text);

/// What keep_pieces found and dropped (volumes in mm^3, net of cavities).
struct PiecesReport {
  std::size_t pieces = 0, kept = 0, dropped = 0;  ///< solids
  std::size_t cavities = 0;                       ///< inner shells (counted with their solids)
  double largest_mm3 = 0, kept_mm3 = 0, dropped_mm3 = 0;
  std::vector<double> kept_volumes_mm3;  ///< largest first
};

/// The pieces of `m` (a closed, welded, outward-oriented mesh, as volume_to_mesh gives) that
/// the rule keeps, vertices renumbered; `report` (optional) says what was found and dropped.
[[nodiscard]] core::TriMesh keep_pieces(const core::TriMesh& m, const KeepPieces& rule, PiecesReport* report = nullptr);

}  // namespace usvs::segmentation
