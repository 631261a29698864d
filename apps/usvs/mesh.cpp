// usvs mesh: segments a volume into a closed, outward-oriented surface mesh (docs/cli.md).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "common.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/segmentation/mesh_fidelity.hpp"
#include "usvs/segmentation/mesh_pieces.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::app {

namespace {
struct MeshArgs {
  std::string volume, out, keep = "0.05";
  std::optional<double> iso, label;
  double facet_size = 0, facet_distance = 0;  // 0: the library's defaults
  int max_seconds = segmentation::MeshOptions{}.max_seconds;
  bool below = false, json = false;
};

void run(const MeshArgs& a) {
  if (a.iso.has_value() == a.label.has_value()) throw core::InputError("mesh: give --iso or --label (one of them)");
  if (a.below && a.label) throw core::InputError("mesh: --below goes with --iso, not --label");
  if (!(a.facet_size >= 0) || !std::isfinite(a.facet_size)) throw core::InputError("mesh: --facet-size must be > 0");
  if (!(a.facet_distance >= 0) || !std::isfinite(a.facet_distance)) throw core::InputError("mesh: --facet-distance must be > 0");
  if (a.max_seconds < 0) throw core::InputError("mesh: --max-seconds must be >= 0");
  const segmentation::KeepPieces keep = segmentation::parse_keep_pieces(a.keep);
  // Refuse an output format before the work rather than after it.
  std::string ext = std::filesystem::path(a.out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".ply" && ext != ".stl" && ext != ".obj" && ext != ".off")
    throw core::InputError("mesh '" + a.out + "': unsupported extension (use .ply, .stl, .obj or .off)");
  const auto t0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& s) { std::fprintf(stderr, "mesh: [%6.1f s] %s\n", ms_since(t0) / 1000, s.c_str()); };
  const core::Volume v = io::load_volume(a.volume);
  char line[200];
  std::snprintf(line, sizeof line, "%s: %d x %d x %d voxels of %.3g x %.3g x %.3g mm", a.volume.c_str(), v.size.x(), v.size.y(),
                v.size.z(), v.spacing.x(), v.spacing.y(), v.spacing.z());
  say(line);
  segmentation::MeshOptions o;
  if (a.iso) o.iso = *a.iso;
  o.label = a.label;
  o.below = a.below;
  o.max_seconds = a.max_seconds;
  o.facet_size_mm = a.facet_size > 0 ? a.facet_size : segmentation::default_facet_size(v);
  o.facet_distance_mm = a.facet_distance > 0 ? a.facet_distance : segmentation::default_facet_distance(v, o.facet_size_mm);
  const auto t_mesh = std::chrono::steady_clock::now();
  core::TriMesh all;
  try {
    all = segmentation::volume_to_mesh(v, o, say);
  } catch (const core::InputError& e) {  // name the volume: "volume 'V': volume_to_mesh: ..."
    throw core::InputError("volume '" + a.volume + "': " + e.what());
  }
  const double mesh_ms = ms_since(t_mesh);
  segmentation::PiecesReport pr;
  const core::TriMesh m = segmentation::keep_pieces(all, keep, &pr);
  std::snprintf(line, sizeof line, "%zu pieces (%zu cavities); kept %zu (%s), dropped %zu: %.1f mm3 of %.1f", pr.pieces, pr.cavities,
                pr.kept, keep.to_string().c_str(), pr.dropped, pr.dropped_mm3, pr.kept_mm3 + pr.dropped_mm3);
  say(line);
  const segmentation::MeshFidelity fid = segmentation::mesh_fidelity(v, o, m);
  std::snprintf(line, sizeof line, "distance to the iso-surface: vertices mean %.4f max %.4f mm, face centroids mean %.4f max %.4f mm (voxel %.3g mm)",
                fid.vertices.mean_mm, fid.vertices.max_mm, fid.centroids.mean_mm, fid.centroids.max_mm, fid.voxel_mm);
  say(line);
  io::save_mesh(a.out, m);
  const double ms = ms_since(t0);
  if (a.json) {
    auto dist = [](const segmentation::IsoDistance& d) {
      return json{{"mean_mm", d.mean_mm}, {"max_mm", d.max_mm}, {"points", d.points}, {"unresolved", d.unresolved}};
    };
    json j = {{"out", a.out}, {"volume", a.volume}, {"below", a.below}, {"facet_size_mm", o.facet_size_mm},
              {"facet_distance_mm", o.facet_distance_mm}, {"vertices", m.vertices.size()}, {"faces", m.faces.size()},
              {"pieces", pr.kept}, {"keep_pieces", keep.to_string()},
              {"pieces_report", {{"found", pr.pieces}, {"kept", pr.kept}, {"dropped", pr.dropped}, {"cavities", pr.cavities},
                                 {"largest_mm3", pr.largest_mm3}, {"kept_mm3", pr.kept_mm3}, {"dropped_mm3", pr.dropped_mm3}}},
              {"area_mm2", m.surface_area()}, {"volume_mm3", m.signed_volume()},
              {"fidelity", {{"vertices", dist(fid.vertices)}, {"centroids", dist(fid.centroids)}, {"voxel_mm", fid.voxel_mm},
                            {"half_voxel_mm", 0.5 * fid.voxel_mm}}},
              {"mesh_ms", mesh_ms}, {"time_ms", ms}, {"peak_rss_mb", peak_rss_mb()}};
    j["iso"] = a.iso ? json(*a.iso) : json(nullptr);
    j["label"] = a.label ? json(*a.label) : json(nullptr);
    print_json(j);
  } else {
    std::printf("wrote %s: %zu faces, %zu piece%s (%zu dropped), area %.1f mm2, volume %.1f mm3, %.2f s\n", a.out.c_str(),
                m.faces.size(), pr.kept, pr.kept == 1 ? "" : "s", pr.dropped, m.surface_area(), m.signed_volume(), ms / 1000);
  }
}
}  // namespace

void add_mesh(CLI::App& app) {
  auto a = std::make_shared<MeshArgs>();
  CLI::App* sub = app.add_subcommand("mesh", "Segment a volume at an iso value or a label into a closed surface mesh (CGAL Mesh_3)");
  sub->add_option("--volume", a->volume, "input volume (.mha, .mhd, .nrrd, .nhdr, .nii, .nii.gz, .inr, .inr.gz)")->required();
  auto* iso = sub->add_option("--iso", a->iso, "iso value: the object is where the value is above it");
  auto* label = sub->add_option("--label", a->label, "label: the object is the voxels equal to it (a labelled image)");
  iso->excludes(label);
  sub->add_option("--out", a->out, "output mesh (.ply, .stl, .obj, .off)")->required();
  sub->add_flag("--below", a->below, "the object is where the value is below the iso value");
  sub->add_option("--facet-size", a->facet_size, "largest facet size in mm (Mesh_3 facet_size); default 1 mm, or two voxels where they are coarser");
  sub->add_option("--facet-distance", a->facet_distance,
                  "largest facet-to-surface distance in mm (Mesh_3 facet_distance); default half the largest voxel spacing, "
                  "or facet size / 20 where coarser");
  sub->add_option("--keep-pieces", a->keep, "largest, all, or FRACTION: the pieces whose volume is at least that fraction of the largest's")
      ->capture_default_str();
  sub->add_option("--max-seconds", a->max_seconds, "stop the refinement past this many seconds (exit 2); 0: no limit")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
