// The registration front door (registration.hpp, case_file.hpp): presets, one status policy,
// the fit measure against closed forms, pieces, starts that miss, and the example case run
// through the library alone against the command line.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "usvs/core/errors.hpp"
#include "usvs/core/shapes.hpp"
#include "usvs/imaging/probe_images.hpp"
#include "usvs/io/volume_io.hpp"
#include "usvs/phantoms/phantoms.hpp"
#include "usvs/registration/case_file.hpp"
#include "usvs/registration/registration.hpp"

using namespace usvs;

namespace {
core::Pose pose(double tx, double ty, double tz, double rx, double ry, double rz) {
  return core::pose_from_vector((core::Vector6d() << tx, ty, tz, rx, ry, rz).finished());
}

core::Loop circle(double cx, double cy, double r, int n, bool ccw = true) {
  core::Loop l;
  for (int k = 0; k < n; ++k) {
    const double t = (ccw ? 1 : -1) * 2 * M_PI * k / n;
    l.points.emplace_back(cx + r * std::cos(t), cy + r * std::sin(t));
  }
  return l;
}

registration::Acquired exact_sections(slicing::PlaneSlicer& s, const core::Pose& P) {
  registration::Acquired a;
  a.exact = true;
  a.sections.resize(3);
  for (int i = 0; i < 3; ++i) s.slice(P * features::probe_T_plane(i), a.sections[i]);
  return a;
}
}  // namespace

TEST(Presets, DefaultIsTheRecommendedMethodAndNamesAreKnown) {
  const registration::Settings d{}, full = registration::preset("vvs-full"), vvs = registration::preset("vvs");
  for (const auto* s : {&d, &full, &vvs}) {
    EXPECT_EQ(s->method, registration::Method::vvs);
    EXPECT_EQ(s->servo.features, servo::FeatureChoice::extended);
    EXPECT_EQ(s->servo.matrix, servo::MatrixKind::full);
    EXPECT_EQ(s->servo.restarts, 64);
    EXPECT_EQ(s->servo.search_samples, 1000);
  }
  const auto paper = registration::preset("vvs-paper");
  EXPECT_EQ(paper.servo.features, servo::FeatureChoice::paper);
  EXPECT_EQ(paper.servo.restarts, 0);
  EXPECT_EQ(registration::preset("vvs-simplified").servo.matrix, servo::MatrixKind::simplified);
  EXPECT_EQ(registration::preset("single").servo.probe, features::ProbeKind::single);
  EXPECT_EQ(registration::preset("icp").method, registration::Method::icp);
  EXPECT_EQ(registration::preset("icp-plane").method, registration::Method::icp_plane);
  for (const auto& n : registration::preset_names()) EXPECT_NO_THROW((void)registration::preset(n)) << n;
  EXPECT_THROW((void)registration::preset("bogus"), core::InputError);
}

// Two discs of radius r whose centres are d apart: Dice is the lens area (closed form) over the
// disc area; the largest contour distance is d (a point of one circle to the other circle, at
// most d away, reached on the line of centres). Polygons of 4000 sides: area error ~ 4e-7.
TEST(Fit, TwoOffsetDiscsMatchTheClosedForms) {
  const double r = 10, d = 3;
  core::Section A, B;
  A.loops.push_back(circle(0, 0, r, 4000));
  B.loops.push_back(circle(d, 0, r, 4000));
  const registration::PlaneFit f = registration::plane_fit(A, B, 0.05);
  const double lens = 2 * r * r * std::acos(d / (2 * r)) - d / 2 * std::sqrt(4 * r * r - d * d);
  EXPECT_NEAR(f.area_common_mm2, lens, 1e-3 * lens);
  EXPECT_NEAR(f.dice, lens / (M_PI * r * r), 1e-3);
  EXPECT_NEAR(f.max_mm, d, 1e-3);
  EXPECT_GT(f.mean_mm, 0.5 * d * 2 / M_PI);  // the mean of |d cos t| over the circle is 2d/pi, less near the lens
  EXPECT_LT(f.mean_mm, d);
  // The same section against itself: zero distances, Dice 1.
  const registration::PlaneFit g = registration::plane_fit(A, A);
  EXPECT_NEAR(g.dice, 1, 1e-9);
  EXPECT_LT(g.max_mm, 1e-9);
}

// A ring (outer loop with a hole) against the full disc: Dice 2 (R^2 - h^2) / (2 R^2 - h^2).
TEST(Fit, HolesCountInTheRegions) {
  core::Section ring, disc;
  ring.loops.push_back(circle(0, 0, 10, 2000));
  ring.loops.push_back(circle(0, 0, 5, 2000, false));
  disc.loops.push_back(circle(0, 0, 10, 2000));
  const registration::PlaneFit f = registration::plane_fit(ring, disc);
  EXPECT_NEAR(f.dice, 2 * 75.0 / 175.0, 1e-3);
  EXPECT_NEAR(f.max_mm, 5, 1e-3);  // the hole's rim is 5 mm from the disc's rim, the nearest contour
}

// Pieces: a large disc with a small hole, a speck, a piece of 30 %: the speck and the hole go
// below 2 %, the piece stays; with 1 (largest only) the piece goes too.
TEST(Pieces, DropsSmallPiecesAndHolesAndReportsThem) {
  std::vector<core::Loop> loops = {circle(0, 0, 10, 400), circle(3, 0, 1, 100, false), circle(30, 0, 1, 100),
                                   circle(0, 30, 10 * std::sqrt(0.3), 400)};
  imaging::Dropped d;
  const core::Section s = imaging::keep_pieces(loops, 0.02, &d);
  EXPECT_EQ(s.loops.size(), 2u);
  EXPECT_EQ(d.pieces, 1);
  EXPECT_NEAR(d.area_mm2, M_PI, 1e-3 * M_PI);
  EXPECT_EQ(d.holes, 1);
  EXPECT_NEAR(d.hole_area_mm2, M_PI, 1e-3 * M_PI);
  const core::Section t = imaging::keep_pieces(loops, 0.0, &d);  // 0: everything
  EXPECT_EQ(t.loops.size(), 4u);
  EXPECT_EQ(d.pieces + d.holes, 0);
  const core::Section u = imaging::keep_pieces(loops, 1.0, &d);  // the largest only (its hole is 1 %: dropped)
  EXPECT_EQ(u.loops.size(), 1u);
  EXPECT_EQ(d.pieces, 2);
}

// One status policy: on a body of revolution every method reports the roll as unobservable.
TEST(Status, ABodyOfRevolutionIsUnobservableForEveryMethod) {
  registration::Preop preop;
  preop.mesh = phantoms::egg(16);
  registration::Registration reg(preop);
  ASSERT_TRUE(reg.symmetry_axis().has_value());
  const core::Pose truth = pose(1, 2, -1, 20, 30, 40), init = truth * pose(2, -1, 1, 4, -3, 5);
  const registration::Acquired in = exact_sections(reg.slicer(), truth);
  for (const char* m : {"vvs-full", "vvs-paper", "icp"}) {
    const registration::Result r = reg.run(in, init, registration::preset(m));
    EXPECT_EQ(r.status, registration::Status::unobservable) << m << ": " << registration::to_string(r.status);
    const registration::Evaluation e = registration::evaluate(r, init, truth);
    ASSERT_TRUE(e.final_modulo_roll.has_value());
    const double tol = std::string(m) == "icp" ? 0.5 : 0.1;  // ICP matches points sampled 0.5 mm apart
    EXPECT_LT(e.final_modulo_roll->t_mm, tol) << m;
    EXPECT_LT(e.final_modulo_roll->r_deg, tol) << m;
  }
}

// VVS's poses, the history included, carry the turn about the axis that T_reg has: the last
// iteration is T_reg (what the CSV and the plot show is what the summary reports).
TEST(Status, TheHistoryEndsAtTReg) {
  registration::Preop preop;
  preop.mesh = phantoms::egg(16);
  registration::Registration reg(preop);
  const core::Pose truth = pose(1, 2, -1, 20, 30, 40), init = truth * pose(3, -2, 1, 10, -8, 12);
  const registration::Result r = reg.run(exact_sections(reg.slicer(), truth), init);
  ASSERT_FALSE(r.history.empty());
  const core::PoseError e = core::pose_error(r.history.back().pose, r.preop_T_probe);
  EXPECT_LT(e.t_mm, 1e-9);
  EXPECT_LT(e.r_deg, 1e-9);
}

// A start where US1 misses the object (the probe moved 22 mm along its x: US0 and US2 still
// cut it): the search about the start runs instead of a refusal, and finds the pose.
TEST(Starts, APlaneThatMissesAtTheStartStartsTheSearch) {
  registration::Preop preop;
  preop.mesh = core::blob(12, 0.3, 16);
  registration::Registration reg(preop);
  const core::Pose truth = pose(0.5, -0.5, 0.3, 10, 20, 30), init = truth * pose(22, 0, 0, 0, 0, 0);
  const registration::Result r = reg.run(exact_sections(reg.slicer(), truth), init);
  EXPECT_EQ(r.start_missed, 1);
  EXPECT_EQ(r.status, registration::Status::converged) << registration::to_string(r.status);
  const core::PoseError e = registration::evaluate(r, init, truth).final;
  EXPECT_LT(e.t_mm, 0.01);
  EXPECT_LT(e.r_deg, 0.01);
  // The paper's law has no search: it says where it ended, never converged.
  const registration::Result p = reg.run(exact_sections(reg.slicer(), truth), init, registration::preset("vvs-paper"));
  EXPECT_EQ(p.status, registration::Status::lost_section);
}

// Intraoperative images of the egg (a CT-like volume in another frame) that carry a spurious
// ball the preoperative mesh lacks, in US0 only: the features cannot all match, and whatever
// the servo ends with, the fit says the contours disagree; with the pieces rule "largest",
// the ball is dropped (and reported) and the registration is right up to the roll.
TEST(Fit, ASpuriousPieceInTheImagesIsNotAMatch) {
  const core::Pose B = pose(3, -2, 1.5, 4, -6, 12), Q = pose(2, -1, 1, 30, 40, 20);
  core::Volume v = phantoms::egg_volume(phantoms::Modality::ct, B, 7);
  const Eigen::Vector3d ball = Q * Eigen::Vector3d(4, 12, 0);  // in US0, beside the egg's section
  ASSERT_FALSE(phantoms::inside_egg(B.inverse() * ball));
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i)
        if ((v.to_world(Eigen::Vector3d(i, j, k)) - ball).norm() < 3.0) v.at(i, j, k) = 120;
  registration::Intraop q;
  q.volume = v;
  q.intraop_T_probe = Q;
  q.geometry.pixel_mm = 0.45;
  q.segment.iso = phantoms::egg_volume_iso(phantoms::Modality::ct);
  registration::Preop preop;
  preop.mesh = phantoms::egg(24);
  registration::Registration reg(preop);
  const core::Pose truth = B.inverse() * Q, init = truth * pose(3, -2, 2, 6, -5, 4).inverse();

  const registration::Result r = reg.run(q, init);
  EXPECT_EQ(r.intraop.dropped[0].pieces, 0);  // the ball is about 20 % of the egg's section
  EXPECT_NE(r.status, registration::Status::converged);
  EXPECT_NE(r.status, registration::Status::unobservable) << registration::to_string(r.status);
  EXPECT_TRUE(r.fit.gated);
  EXPECT_FALSE(r.fit.within);
  EXPECT_GT(r.fit.planes[0].max_mm, 2.0);

  q.segment.min_area_fraction = 1;  // the largest piece only
  const registration::Result s = reg.run(q, init);
  EXPECT_EQ(s.intraop.dropped[0].pieces, 1);
  EXPECT_NEAR(s.intraop.dropped[0].area_mm2, M_PI * 9, 0.25 * M_PI * 9);  // the ball's section, as segmented
  EXPECT_EQ(s.status, registration::Status::unobservable) << registration::to_string(s.status);
  EXPECT_TRUE(s.fit.within);
  const registration::Evaluation e = registration::evaluate(s, init, truth);
  EXPECT_LT(e.final_modulo_roll->t_mm, 1.0);
  EXPECT_LT(e.final_modulo_roll->r_deg, 2.0);
}

// examples/us-us/pose1.json through the library alone: the case read, the preoperative volume
// meshed, the images sampled and segmented, VVS from the case's start: T_reg and status as
// `usvs register examples/us-us/pose1.json --json` prints them, and right up to the roll.
TEST(CaseFile, ReproducesTheExampleAsTheCommandLine) {
  const std::string path = std::string(USVS_SOURCE_DIR) + "/examples/us-us/pose1.json";
  const registration::Case c = registration::read_case(path);
  ASSERT_TRUE(c.truth.has_value());
  registration::Registration reg(c.preop);
  const registration::Result r = reg.run(c.intraop, c.init, registration::preset("vvs"));
  // Never converged: the egg's roll is unobservable, and the images' contour distances leave
  // a pose uncertainty above the tolerance (poor_fit; docs/registration.md).
  EXPECT_TRUE(r.status == registration::Status::unobservable || r.status == registration::Status::poor_fit);
  const std::string status = registration::to_string(r.status);
  const registration::Evaluation e = registration::evaluate(r, c.init, *c.truth);
  EXPECT_LT(e.final_modulo_roll->t_mm, 1.0);
  EXPECT_LT(e.final_modulo_roll->r_deg, 1.0);

  const nlohmann::json doc = nlohmann::json::parse(registration::register_case_json(path, "vvs"));
  const core::Vector6d v = core::pose_to_vector(r.preop_T_probe);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(doc["T_reg"][i].get<double>(), v(i));
  EXPECT_EQ(doc["status"], status);
#ifdef USVS_BINARY
  const std::string out = testing::TempDir() + "/front_door_pose1.json";
  const std::string cmd = std::string(USVS_BINARY) + " register '" + path + "' --json > '" + out + "' 2>/dev/null";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 1);  // not converged
  std::ifstream in(out);
  const nlohmann::json cli = nlohmann::json::parse(in);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(cli["T_reg"][i].get<double>(), v(i));
  EXPECT_EQ(cli["status"], status);
  std::remove(out.c_str());
#endif
}

TEST(CaseFile, FaultsNameTheFile) {
  const std::string dir = testing::TempDir();
  auto expect_fault = [&](const std::string& name, const std::string& text, const std::string& needle) {
    const std::string p = dir + "/" + name;
    std::ofstream(p) << text;
    try {
      (void)registration::read_case(p);
      ADD_FAILURE() << name << ": no error";
    } catch (const core::InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("case '" + p + "': ", 0), 0u) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
    std::remove(p.c_str());
  };
  expect_fault("huge_number.json", R"({"preop": {"mesh": "x.ply"}, "init": [-1e400, 0, 0, 0, 0, 0]})", "JSON");
  expect_fault("not_object.json", "[1, 2]", "object");
  expect_fault("bad_pieces.json", R"({"preop": {"mesh": "x.ply"}, "init": [0,0,0,0,0,0]})", "x.ply");
  const std::string mesh = std::string(USVS_SOURCE_DIR) + "/meshes/egg.ply";
  const std::string vol = std::string(USVS_SOURCE_DIR) + "/volumes/egg_us_intraop.mha";
  expect_fault("tiny_pixel.json",
               R"({"preop": {"mesh": ")" + mesh + R"("}, "init": [0,0,0,0,0,0], "intraop": {"volume": ")" + vol +
                   R"(", "iso": 100, "probe_pose": [0,0,0,0,0,0], "pixel_mm": 1e-300}})",
               "pixel_mm");
  expect_fault("dev_zero.json", R"({"preop": {"mesh": ")" + mesh + R"("}, "init": "/dev/zero"})", "not a regular file");
}

TEST(PreopVolume, LabelAndPiecesAsUsvsMesh) {
  // A labelled volume: label 2 is a ball of radius 9 mm and a ball of radius 2 mm (1 % of its
  // volume, below the default 5 %), label 1 a third ball that the label leaves out.
  core::Volume v;
  v.size = Eigen::Vector3i(60, 44, 44);
  v.spacing = Eigen::Vector3d::Constant(0.5);
  v.origin = Eigen::Vector3d(-15, -11, -11);
  v.data.assign(std::size_t(v.size.prod()), 0.0f);
  const Eigen::Vector3d big(-4, 0, 0), small(9, 0, 0), other(9, 0, 7);
  for (int k = 0; k < v.size.z(); ++k)
    for (int j = 0; j < v.size.y(); ++j)
      for (int i = 0; i < v.size.x(); ++i) {
        const Eigen::Vector3d p = v.to_world(Eigen::Vector3d(i, j, k));
        v.at(i, j, k) = (p - big).norm() < 9 || (p - small).norm() < 2 ? 2.0f : (p - other).norm() < 3 ? 1.0f : 0.0f;
      }
  const double ball9 = 4.0 / 3 * M_PI * 9 * 9 * 9, ball2 = 4.0 / 3 * M_PI * 2 * 2 * 2;
  registration::Preop preop;
  preop.volume = registration::PreopVolume{v, 0, false, 1.0, 2.0};
  {
    const registration::Registration reg(preop);
    const segmentation::PiecesReport& pr = reg.preop_pieces();
    EXPECT_EQ(pr.pieces, 2u);
    EXPECT_EQ(pr.kept, 1u);
    EXPECT_EQ(pr.dropped, 1u);
    EXPECT_NEAR(pr.dropped_mm3 / ball2, 1, 0.3);
    EXPECT_NEAR(reg.mesh().signed_volume() / ball9, 1, 0.05);
    EXPECT_LT((reg.mesh().bbox_max() - (big + Eigen::Vector3d::Constant(9))).cwiseAbs().maxCoeff(), 0.5);
  }
  preop.volume->pieces = segmentation::KeepPieces::all();
  {
    const registration::Registration reg(preop);
    EXPECT_EQ(reg.preop_pieces().kept, 2u);
    EXPECT_NEAR(reg.mesh().signed_volume() / (ball9 + ball2), 1, 0.05);
  }

  // The same through a case file: "label" and "pieces", and their faults.
  const std::string dir = testing::TempDir(), vol = dir + "/labels.mha", path = dir + "/labels.json";
  io::save_volume(vol, v);
  auto write_case = [&](const std::string& preop_fields) {
    std::ofstream(path) << R"({"preop": {"volume": ")" + vol + R"(", )" + preop_fields + R"(}, "intraop": {"mesh": ")" +
                               USVS_SOURCE_DIR + R"(/meshes/egg.ply", "probe_pose": [0,0,0,0,0,0]}, "init": [0,0,0,0,0,0]})";
  };
  write_case(R"("label": 2, "pieces": "largest")");
  registration::Case c = registration::read_case(path);
  ASSERT_TRUE(c.preop.volume.has_value());
  EXPECT_EQ(c.preop.volume->label, std::optional<double>(2.0));
  EXPECT_EQ(c.preop.volume->pieces.mode, segmentation::KeepPieces::Mode::largest);
  write_case(R"("label": 2)");
  EXPECT_EQ(registration::read_case(path).preop.volume->pieces.fraction, segmentation::KeepPieces{}.fraction);
  for (const std::string bad : {R"("label": 2, "iso": 1)", R"("pieces": "some", "iso": 1)", R"("label": 2, "below": true)", R"("facet_size": 1)"}) {
    write_case(bad);
    EXPECT_THROW((void)registration::read_case(path), core::InputError) << bad;
  }
  std::remove(path.c_str());
  std::remove(vol.c_str());
}

// pose_uncertainty is a first-order worst case over contour displacements of a given RMS: the
// pose that the servo actually finds when one plane's contour is shifted by sigma along x or
// y, or turned about its centroid by sigma / (RMS radius) (normal displacements of RMS at
// most sigma), moves by no more than it, and for one of them by a sizeable part of it (the
// bound is not vacuous).
TEST(Fit, PoseUncertaintyBoundsTheMoveOfAMovedContour) {
  registration::Preop preop;
  preop.mesh = core::blob(12, 0.3, 16);
  registration::Registration reg(preop);
  const core::Pose truth = pose(0.5, -0.5, 0.3, 10, 20, 30);
  features::View at;
  features::observe(reg.slicer(), features::ProbeKind::multi, truth, at, true);
  const double sigma = 0.05;
  for (int i = 0; i < 3; ++i) {
    const registration::Acquired exact = exact_sections(reg.slicer(), truth);
    std::array<double, 3> s{};
    s[std::size_t(i)] = sigma;
    const registration::PoseUncertainty u =
        registration::pose_uncertainty(at, truth, exact.sections, s, features::paper_features(features::ProbeKind::multi));
    double largest = 0;
    for (int field = 0; field < 3; ++field) {
      registration::Acquired a = exact;
      std::vector<Eigen::Vector2d> all;
      for (const auto& loop : a.sections[std::size_t(i)].loops) all.insert(all.end(), loop.points.begin(), loop.points.end());
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (const auto& p : all) c += p;
      c /= double(all.size());
      double r2 = 0;
      for (const auto& p : all) r2 += (p - c).squaredNorm();
      const double theta = sigma / std::sqrt(r2 / double(all.size()));
      const Eigen::Rotation2Dd turn(theta);
      for (auto& loop : a.sections[std::size_t(i)].loops)
        for (auto& p : loop.points)
          p = field == 0 ? Eigen::Vector2d(p + Eigen::Vector2d(sigma, 0))
              : field == 1 ? Eigen::Vector2d(p + Eigen::Vector2d(0, sigma))
                           : Eigen::Vector2d(c + turn * (p - c));
      const registration::Result r = reg.run(a, truth, registration::preset("vvs-paper"));
      const core::PoseError e = core::pose_error(r.preop_T_probe, truth);
      const std::string what = std::string(features::plane_name(i)) + " field " + std::to_string(field) + ": " + std::to_string(e.t_mm) +
                               " mm " + std::to_string(e.r_deg) + " deg against " + std::to_string(u.t_mm) + " mm " +
                               std::to_string(u.r_deg) + " deg";
      EXPECT_LE(e.t_mm, 1.05 * u.t_mm) << what;
      EXPECT_LE(e.r_deg, 1.05 * u.r_deg) << what;
      largest = std::max({largest, e.t_mm / u.t_mm, e.r_deg / u.r_deg});
    }
    EXPECT_GT(largest, 0.1) << features::plane_name(i);
  }
}
