// usvs phantom: writes the phantom meshes and synthetic volumes the examples and tests use.
#include <algorithm>
#include <cstdio>

#include "common.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/phantoms/phantoms.hpp"

namespace usvs::app {

namespace {
struct PhantomArgs {
  std::string kind, volume, out, pose;
  int resolution = 0;
  unsigned seed = 1;
  bool json = false;
};

void write_mesh(const PhantomArgs& a) {
  core::TriMesh m;
  if (a.kind == "egg") m = phantoms::egg(a.resolution > 0 ? a.resolution : 32);
  else if (a.kind == "spheres") m = phantoms::four_spheres(a.resolution > 0 ? a.resolution : 24);
  else if (a.kind == "blob") m = core::blob(20.0, 0.3, a.resolution > 0 ? a.resolution : 32);
  else throw core::InputError("phantom: --kind must be egg, spheres or blob, not '" + a.kind + "'");
  io::save_mesh(a.out, m);
  if (a.json) print_json({{"out", a.out}, {"kind", a.kind}, {"vertices", m.vertices.size()}, {"faces", m.faces.size()},
                          {"volume_mm3", m.signed_volume()}, {"area_mm2", m.surface_area()}});
  else std::printf("wrote %s: %zu faces, volume %.1f mm3\n", a.out.c_str(), m.faces.size(), m.signed_volume());
}

void write_volume(const PhantomArgs& a) {
  phantoms::Modality m;
  if (a.volume == "ct") m = phantoms::Modality::ct;
  else if (a.volume == "us") m = phantoms::Modality::us;
  else throw core::InputError("phantom: --volume must be ct or us, not '" + a.volume + "'");
  const core::Pose O_T_egg = a.pose.empty() ? core::Pose::Identity() : core::parse_pose(a.pose);
  const core::Volume v = phantoms::egg_volume(m, O_T_egg, a.seed);
  io::save_volume(a.out, v);
  const auto [lo, hi] = std::minmax_element(v.data.begin(), v.data.end());
  if (a.json)
    print_json({{"out", a.out}, {"volume", a.volume}, {"size", {v.size.x(), v.size.y(), v.size.z()}},
                {"spacing", vec_json(v.spacing)}, {"origin", vec_json(v.origin)}, {"min", *lo}, {"max", *hi},
                {"iso", phantoms::egg_volume_iso(m)}, {"egg_pose", pose_json(O_T_egg)}, {"seed", a.seed}});
  else
    std::printf("wrote %s: %d x %d x %d voxels of %.2f mm, values %.0f to %.0f, suggested iso %.0f\n", a.out.c_str(), v.size.x(),
                v.size.y(), v.size.z(), v.spacing.x(), double(*lo), double(*hi), phantoms::egg_volume_iso(m));
}

void run(const PhantomArgs& a) {
  if (a.out.empty()) throw core::InputError("phantom: --out is required");
  if (a.kind.empty() == a.volume.empty()) throw core::InputError("phantom: give either --kind egg|spheres|blob or --volume ct|us");
  if (!a.kind.empty()) write_mesh(a);
  else write_volume(a);
}
}  // namespace

void add_phantom(CLI::App& app) {
  auto a = std::make_shared<PhantomArgs>();
  CLI::App* sub = app.add_subcommand(
      "phantom", "Write a phantom mesh (the CIRS-055-like egg or the paper's four spheres) or a synthetic CT/US volume of the egg");
  auto* kind = sub->add_option("--kind", a->kind, "mesh: egg (39 x 18 x 18 mm), spheres (four-sphere union, paper III.C) or blob (asymmetric, about 54 x 40 x 32 mm)");
  auto* volume = sub->add_option("--volume", a->volume,
                                 "volume: ct (0.45 mm, HU-like, gel 20 / egg 120) or us (0.3 mm, 0-255, speckle, attenuation along y)");
  kind->excludes(volume);
  sub->add_option("--out", a->out, "output mesh (.ply, .stl, .obj, .off) or volume (.mha, .mhd, .nrrd, .nii, .nii.gz)")->required();
  sub->add_option("--resolution", a->resolution, "mesh: geodesic frequency n (20 n^2 faces a sphere); default 32 (egg, blob), 24 (spheres)");
  sub->add_option("--pose", a->pose, "volume: the egg's pose in the volume frame, tx,ty,tz,rx,ry,rz (mm, deg) or a 4x4 matrix; default identity");
  sub->add_option("--seed", a->seed, "volume: noise seed (default 1)");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
