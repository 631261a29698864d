// usvs phantom: writes the phantom meshes the examples and tests use.
#include <cstdio>

#include "common.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/io/mesh_io.hpp"
#include "usvs/phantoms/phantoms.hpp"

namespace usvs::app {

namespace {
struct PhantomArgs {
  std::string kind, out;
  int resolution = 0;
  bool json = false;
};

void run(const PhantomArgs& a) {
  if (a.out.empty()) throw core::InputError("phantom: --out is required");
  core::TriMesh m;
  if (a.kind == "egg") m = phantoms::egg(a.resolution > 0 ? a.resolution : 32);
  else if (a.kind == "spheres") m = phantoms::four_spheres(a.resolution > 0 ? a.resolution : 24);
  else throw core::InputError("phantom: --kind must be egg or spheres, not '" + a.kind + "'");
  io::save_mesh(a.out, m);
  if (a.json) print_json({{"out", a.out}, {"kind", a.kind}, {"vertices", m.vertices.size()}, {"faces", m.faces.size()},
                          {"volume_mm3", m.signed_volume()}, {"area_mm2", m.surface_area()}});
  else std::printf("wrote %s: %zu faces, volume %.1f mm3\n", a.out.c_str(), m.faces.size(), m.signed_volume());
}
}  // namespace

void add_phantom(CLI::App& app) {
  auto a = std::make_shared<PhantomArgs>();
  CLI::App* sub = app.add_subcommand("phantom", "Write a phantom mesh: the CIRS-055-like egg or the paper's four spheres");
  sub->add_option("--kind", a->kind, "egg (39 x 18 x 18 mm) or spheres (four-sphere union, paper III.C)")->required();
  sub->add_option("--out", a->out, "output mesh (.ply, .stl, .obj, .off)")->required();
  sub->add_option("--resolution", a->resolution, "geodesic frequency n (20 n^2 faces a sphere); default 32 (egg), 24 (spheres)");
  sub->add_flag("--json", a->json, "print one JSON document on stdout");
  sub->callback([a] { run(*a); });
}

}  // namespace usvs::app
