// Writes the registration cases of examples/ (Table I of the paper, US-US and US-CT) and the
// volumes they use. Run from the repository root: build/bin/usvs_make_examples
//
// The intraoperative US volume holds the egg at pose B, the preoperative US volume at the
// identity, the preoperative CT volume at pose C. For each of the paper's five initial errors
// E (Table I, as E = T_init^-1 T_true) a probe pose Q in the egg's frame is drawn (fixed seed)
// such that the three planes cut the egg at Q and at Q E^-1; then the intraoperative probe is
// at B Q, the truth is Q (US-US) or C Q (US-CT), and the case holds init_error = E.
#include <cstdio>
#include <fstream>
#include <random>

#include "usvs/features/probe.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/phantoms/phantoms.hpp"

using namespace usvs;

namespace {
std::string vec(const core::Pose& T) {
  const core::Vector6d p = core::pose_to_vector(T);
  char b[256];
  std::snprintf(b, sizeof b, "[%.6f, %.6f, %.6f, %.6f, %.6f, %.6f]", p(0), p(1), p(2), p(3), p(4), p(5));
  return b;
}

// Every plane cuts the egg, and no section is nearly circular (alpha stays defined).
bool good_view(slicing::PlaneSlicer& egg, const core::Pose& T) {
  features::View v;
  features::observe(egg, features::ProbeKind::multi, T, v, false);
  if (v.missing >= 0) return false;
  for (const auto& p : v.planes) {
    const auto& mu = p.moments.mu;
    const double aniso = std::hypot(mu[2][0] - mu[0][2], 2 * mu[1][1]) / (mu[2][0] + mu[0][2]);
    if (aniso < 0.15 || p.features.area < 60) return false;
  }
  return true;
}
}  // namespace

int main() {
  const double E[5][6] = {{-13.25, -1.5, 14.2, -11.5, -6.3, 9.7},
                          {-20.5, 22.6, 20.5, 8.0, 12.0, 10.3},
                          {-13.47, 12.6, 13.5, -11.5, -12.0, 9.7},
                          {4.7, 13.2, -2.5, 89.4, 1.4, 1.2},
                          {-6.5, 20.8, -14.5, 75.6, -1.0, 38.4}};
  const core::Pose B = core::pose_from_vector((core::Vector6d() << 3, -2, 1.5, 4, -6, 12).finished());
  const core::Pose C = core::pose_from_vector((core::Vector6d() << -2.5, 1.5, -1, -8, 5, -10).finished());
  io::save_volume("volumes/egg_us.mha", phantoms::egg_volume(phantoms::Modality::us, core::Pose::Identity(), 1));
  io::save_volume("volumes/egg_us_intraop.mha", phantoms::egg_volume(phantoms::Modality::us, B, 2));
  io::save_volume("volumes/egg_ct.mha", phantoms::egg_volume(phantoms::Modality::ct, C, 3));
  const double iso_us = phantoms::egg_volume_iso(phantoms::Modality::us), iso_ct = phantoms::egg_volume_iso(phantoms::Modality::ct);

  slicing::PlaneSlicer egg(phantoms::egg(32));
  std::mt19937 g(2010);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 5; ++k) {
    const core::Pose Ek = core::pose_from_vector(core::Vector6d(E[k]));
    core::Pose Q;
    for (int tries = 0;; ++tries) {
      // Between the truth and the start, so that both see the egg.
      const Eigen::Vector3d half = -0.5 * (Ek.linear().transpose() * Ek.translation());
      core::Vector6d q;
      q << half.x() + 4 * u(g), half.y() + 4 * u(g), half.z() + 4 * u(g), 180 * u(g), 180 * u(g), 180 * u(g);
      // q is the egg centre in the probe frame; the probe pose in the egg frame is its inverse.
      core::Pose P = core::pose_from_vector((core::Vector6d() << 0, 0, 0, q(3), q(4), q(5)).finished());
      P.translation() = -(P.linear() * q.head<3>());
      if (good_view(egg, P) && good_view(egg, P * Ek.inverse())) {
        Q = P;
        break;
      }
      if (tries > 200000) {
        std::fprintf(stderr, "pose %d: no probe pose sees the egg both at the truth and at the start\n", k + 1);
        return 1;
      }
    }
    for (const char* kind : {"us-us", "us-ct"}) {
      const bool ct = std::string(kind) == "us-ct";
      const std::string path = std::string("examples/") + kind + "/pose" + std::to_string(k + 1) + ".json";
      std::ofstream f(path);
      f << "{\n  \"preop\": { \"volume\": \"../../volumes/" << (ct ? "egg_ct.mha" : "egg_us.mha") << "\", \"iso\": " << (ct ? iso_ct : iso_us)
        << ", \"facet_size\": 1.0 },\n"
        << "  \"intraop\": { \"volume\": \"../../volumes/egg_us_intraop.mha\", \"iso\": " << iso_us
        << ", \"probe_pose\": " << vec(B * Q) << ", \"pixel_mm\": 0.3 },\n"
        << "  \"init_error\": " << vec(Ek) << ",\n"
        << "  \"truth\": " << vec(ct ? C * Q : Q) << "\n}\n";
      std::printf("wrote %s\n", path.c_str());
    }
  }
  return 0;
}
