#include "usvs/features/probe.hpp"

#include <cmath>
#include <stdexcept>

namespace usvs::features {

int num_planes(ProbeKind kind) { return kind == ProbeKind::multi ? 3 : 1; }

const char* plane_name(int i) {
  static const char* names[3] = {"US0", "US1", "US2"};
  return names[i];
}

core::Pose probe_T_plane(int i) {
  core::Pose T = core::Pose::Identity();
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  if (i == 1) T.linear() << Z, Y, -X;  // columns: x1 = z0, y1 = y0, z1 = -x0
  if (i == 2) T.linear() << X, Z, -Y;  // columns: x2 = x0, y2 = z0, z2 = -y0
  return T;
}

namespace {
// phi2 is a feature of the single-plane set only.
// Without a field of view, or when it cuts nothing off, the region is the section itself and
// the rows come from the closed contour (bit for bit as without one).
void finish(PlaneView& p, bool interaction, ProbeKind kind, const FieldOfView& fov) {
  p.fov = fov;
  if (fov.none()) p.region = ClippedSection{};
  else p.region = clip(p.section, fov);
  const bool with_phi2 = kind == ProbeKind::single;
  if (p.region.clipped) {
    p.moments = moments_of(p.region);
    p.features = features_of(p.moments);
    if (interaction) p.interaction = interaction_of(p.region, p.moments, with_phi2);
    return;
  }
  p.moments = moments::moments_of(p.section);
  p.features = features_of(p.moments);
  if (interaction) p.interaction = interaction_of(p.section, p.moments, with_phi2);
}

void find_missing(View& view) {
  view.missing = view.whole_image = -1;
  for (std::size_t i = 0; i < view.planes.size(); ++i) {
    const PlaneView& p = view.planes[i];
    if (view.missing < 0 && (p.section.empty() || !(p.moments.area() > 0))) view.missing = int(i);
    if (view.whole_image < 0 && p.whole_image()) view.whole_image = int(i);
  }
}
}  // namespace

void observe(slicing::PlaneSlicer& slicer, ProbeKind kind, const core::Pose& O_T_P, View& view, bool interaction,
             const ProbeFov& fov) {
  view.kind = kind;
  view.planes.resize(num_planes(kind));
  for (int i = 0; i < num_planes(kind); ++i) {
    slicer.slice(O_T_P * probe_T_plane(i), view.planes[i].section, i);  // slot i: the plane moves little between calls
    finish(view.planes[i], interaction, kind, fov[i]);
  }
  find_missing(view);
}

void observe_sections(ProbeKind kind, std::vector<core::Section> sections, View& view, const ProbeFov& fov) {
  if (int(sections.size()) != num_planes(kind)) throw std::invalid_argument("observe_sections: wrong number of planes");
  view.kind = kind;
  view.planes.resize(sections.size());
  for (std::size_t i = 0; i < sections.size(); ++i) {
    view.planes[i].section = std::move(sections[i]);
    finish(view.planes[i], true, kind, fov[i]);
  }
  find_missing(view);
}

std::vector<Eigen::Vector3d> edge_points_in_probe(const View& view, double spacing_mm) {
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < view.planes.size(); ++i) {
    const PlaneView& p = view.planes[i];
    const core::Pose P_T_i = probe_T_plane(int(i));
    double carry = 0;  // arc length since the last point
    auto walk = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const double len = (b - a).norm();
      for (double t = spacing_mm - carry; t < len; t += spacing_mm) {
        const Eigen::Vector2d q = a + (b - a) * (t / len);
        out.push_back(P_T_i * Eigen::Vector3d(q.x(), q.y(), 0));
      }
      carry = std::fmod(carry + len, spacing_mm);
    };
    if (p.region.clipped) {
      for (const ContourPiece& c : p.region.contour) walk(c.a, c.b);
      continue;
    }
    for (const auto& l : p.section.loops)
      for (std::size_t k = 0; k < l.points.size(); ++k) walk(l.points[k], l.points[(k + 1) % l.points.size()]);
  }
  return out;
}

FeatureSet paper_features(ProbeKind kind) {
  using F = Feature;
  if (kind == ProbeKind::single) return {{0, F::xg}, {0, F::yg}, {0, F::alpha}, {0, F::sqrt_a}, {0, F::phi1}, {0, F::phi2}};
  return {{0, F::xg}, {0, F::yg}, {1, F::xg}, {1, F::alpha}, {2, F::alpha}, {0, F::alpha}};
}

FeatureSet extended_features() {
  using F = Feature;
  FeatureSet s = paper_features(ProbeKind::multi);
  s.insert(s.end(), {{1, F::yg}, {2, F::xg}, {2, F::yg}, {0, F::sqrt_a}, {1, F::sqrt_a}, {2, F::sqrt_a}});
  return s;
}

std::string feature_name(const FeatureRef& f) {
  static const char* names[] = {"xg", "yg", "alpha", "sqrt_a", "phi1", "phi2"};
  return names[int(f.feature)] + std::to_string(f.plane);
}

namespace {
double value(const PlaneFeatures& p, Feature f) {
  switch (f) {
    case Feature::xg: return p.xg;
    case Feature::yg: return p.yg;
    case Feature::alpha: return p.alpha;
    case Feature::sqrt_a: return std::sqrt(p.area);
    case Feature::phi1: return p.phi1;
    case Feature::phi2: return p.phi2;
  }
  return 0;
}

const Row6& row(const PlaneInteraction& L, Feature f) {
  switch (f) {
    case Feature::xg: return L.xg;
    case Feature::yg: return L.yg;
    case Feature::alpha: return L.alpha;
    case Feature::sqrt_a: return L.sqrt_a;
    case Feature::phi1: return L.phi1;
    case Feature::phi2: break;
  }
  return L.phi2;
}

// Row k: the feature's row in its own plane (optionally without that plane's out-of-plane
// entries) times the plane's twist transform (eq. 7-8).
Eigen::MatrixXd stack(const View& v, const FeatureSet& set, bool in_plane_only) {
  Eigen::MatrixXd L(set.size(), 6);
  for (std::size_t k = 0; k < set.size(); ++k) {
    Row6 r = row(v.planes.at(set[k].plane).interaction, set[k].feature);
    if (in_plane_only) r(2) = r(3) = r(4) = 0;
    L.row(k) = r * core::twist_transform(probe_T_plane(set[k].plane));
  }
  return L;
}
}  // namespace

Eigen::VectorXd feature_vector(const View& v, const FeatureSet& set) {
  Eigen::VectorXd s(set.size());
  for (std::size_t k = 0; k < set.size(); ++k) s(k) = value(v.planes.at(set[k].plane).features, set[k].feature);
  return s;
}

Eigen::VectorXd feature_error(const FeatureSet& set, const Eigen::VectorXd& s, const Eigen::VectorXd& s_star) {
  Eigen::VectorXd e = s - s_star;
  for (std::size_t k = 0; k < set.size(); ++k)
    if (set[k].feature == Feature::alpha) e(k) = fold_angle(e(k));
  return e;
}

Eigen::MatrixXd interaction_full(const View& v, const FeatureSet& set) { return stack(v, set, false); }
Eigen::MatrixXd interaction_simplified(const View& v, const FeatureSet& set) { return stack(v, set, true); }

}  // namespace usvs::features
