// usvs mesh: segments a volume into a closed, outward-oriented surface mesh (docs/cli.md).
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numeric>

#include "common.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/segmentation/volume_to_mesh.hpp"

namespace usvs::app {

namespace {
struct MeshArgs {
  std::string volume, out;
  double iso = 0, facet_size = 0;  // 0: segmentation::default_facet_size
  bool below = false, json = false;
};

// Connected pieces of the mesh (faces joined through shared vertices).
std::size_t count_pieces(const core::TriMesh& m) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& f : m.faces)
    for (int k = 1; k < 3; ++k) parent[find(f[k])] = find(f[0]);
  std::vector<bool> seen(m.vertices.size(), false);
  std::size_t n = 0;
  for (const auto& f : m.faces) {
    const int r = find(f[0]);
    if (!seen[std::size_t(r)]) seen[std::size_t(r)] = true, ++n;
  }
  return n;
}

void run(const MeshArgs& a) {
  if (!(a.facet_size >= 0)) throw core::InputError("mesh: --facet-size must be > 0");
  // Refuse an output format before the work rather than after it.
  std::string ext = std::filesystem::path(a.out).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".ply" && ext != ".stl" && ext != ".obj" && ext != ".off")
    throw core::InputError("mesh '" + a.out + "': unsupported extension (use .ply, .stl, .obj or .off)");
  const core::Volume v = io::load_volume(a.volume);
  std::fprintf(stderr, "mesh: %s: %d x %d x %d voxels of %.3g x %.3g x %.3g mm\n", a.volume.c_str(), v.size.x(), v.size.y(),
               v.size.z(), v.spacing.x(), v.spacing.y(), v.spacing.z());
  const auto t0 = std::chrono::steady_clock::now();
  const double facet = a.facet_size > 0 ? a.facet_size : segmentation::default_facet_size(v);
  const core::TriMesh m = segmentation::volume_to_mesh(v, a.iso, a.below, facet, [](const std::string& s) {
    std::fprintf(stderr, "mesh: %s\n", s.c_str());
  });
  const double ms = ms_since(t0);
  io::save_mesh(a.out, m);
  const std::size_t pieces = count_pieces(m);
  if (a.json)
    print_json({{"out", a.out}, {"volume", a.volume}, {"iso", a.iso}, {"below", a.below}, {"facet_size_mm", facet},
                {"vertices", m.vertices.size()}, {"faces", m.faces.size()}, {"pieces", pieces},
                {"area_mm2", m.surface_area()}, {"volume_mm3", m.signed_volume()}, {"time_ms", ms}});
  else
    std::printf("wrote %s: %zu faces, %zu piece%s, area %.1f mm2, volume %.1f mm3, %.2f s\n", a.out.c_str(), m.faces.size(),
                pieces, pieces == 1 ? "" : "s", m.surface_area(), m.signed_volume(), ms / 1000);
}
}  // namespace

void add_mesh(CLI::App& app) {
  auto a = std::make_shared<MeshArgs>();
  CLI::App* sub = app.add_subcommand("mesh", "Segment a volume at an iso value into a closed surface mesh (CGAL Mesh_3)");
  sub->add_option("--volume", a->volume, "input volume (.mha, .mhd, .nrrd, .nhdr, .nii, .nii.gz, .inr, .inr.gz)")->required();
  sub->add_option("--iso", a->iso, "iso value: the object is where the value is above it")->required();
  sub->add_option("--out", a->out, "output mesh (.ply, .stl, .obj, .off)")->required();
  sub->add_flag("--below", a->below, "the object is where the value is below the iso value");
  sub->add_option("--facet-size", a->facet_size, "largest facet size in mm (Mesh_3 facet_size); default 1 mm, or two voxels where they are coarser");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
