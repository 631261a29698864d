// registration::settings_for: a preset with the changes `usvs register`'s flags ask for
// (docs/cli.md), checked against the presets themselves and the rules of the flags.
#include <gtest/gtest.h>

#include <string>

#include "usvs/core/errors.hpp"
#include "usvs/registration/registration.hpp"

using namespace usvs;
using registration::SettingsChanges;
using registration::settings_for;

namespace {
void expect_same_servo(const servo::ServoOptions& a, const servo::ServoOptions& b) {
  EXPECT_EQ(a.probe, b.probe);
  EXPECT_EQ(a.matrix, b.matrix);
  EXPECT_EQ(a.features, b.features);
  EXPECT_EQ(a.gain, b.gain);
  EXPECT_EQ(a.max_iterations, b.max_iterations);
  EXPECT_EQ(a.restarts, b.restarts);
  EXPECT_EQ(a.search_samples, b.search_samples);
  EXPECT_EQ(a.search_mm, b.search_mm);
  EXPECT_EQ(a.search_deg, b.search_deg);
  EXPECT_EQ(a.restart_mm, b.restart_mm);
  EXPECT_EQ(a.restart_deg, b.restart_deg);
}

std::string error_of(std::string_view method, const SettingsChanges& c) {
  try {
    (void)settings_for(method, c);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// No change: the preset itself, for every name.
TEST(SettingsFor, NoChangeIsThePreset) {
  for (const auto& name : registration::preset_names()) {
    SCOPED_TRACE(name);
    const registration::Settings p = registration::preset(name), s = settings_for(name, {});
    EXPECT_EQ(s.method, p.method);
    expect_same_servo(s.servo, p.servo);
    EXPECT_EQ(s.icp.max_iterations, p.icp.max_iterations);
    EXPECT_EQ(s.icp.point_to_plane, p.icp.point_to_plane);
    EXPECT_FALSE(s.invariant_tolerance.has_value());
    EXPECT_FALSE(s.residual_tolerance.has_value());
  }
}

// Each change lands in its field and nowhere else.
TEST(SettingsFor, ChangesApplyWhereGiven) {
  SettingsChanges c;
  c.gain = 0.5;
  c.max_iterations = 40;
  c.restarts = 3;
  c.search_samples = 20;
  c.search_mm = 5;
  c.search_deg = 15;
  c.restart_mm = 2;
  c.restart_deg = 7;
  c.invariant_tolerance = 1e-3;
  c.residual_tolerance = 2e-3;
  const registration::Settings s = settings_for("vvs-paper", c);
  servo::ServoOptions expected = registration::preset("vvs-paper").servo;
  expected.gain = 0.5;
  expected.max_iterations = 40;
  expected.restarts = 3;
  expected.search_samples = 20;
  expected.search_mm = 5;
  expected.search_deg = 15;
  expected.restart_mm = 2;
  expected.restart_deg = 7;
  expect_same_servo(s.servo, expected);
  EXPECT_EQ(s.invariant_tolerance, 1e-3);
  EXPECT_EQ(s.residual_tolerance, 2e-3);

  // ICP takes the iteration limit only.
  const registration::Settings i = settings_for("icp-plane", c);
  EXPECT_EQ(i.method, registration::Method::icp_plane);
  EXPECT_EQ(i.icp.max_iterations, 40);
  expect_same_servo(i.servo, registration::preset("icp-plane").servo);
}

// --matrix picks the features that go with it unless --features is given.
TEST(SettingsFor, MatrixBringsItsFeatures) {
  SettingsChanges c;
  c.matrix = "simplified";
  EXPECT_EQ(settings_for("vvs", c).servo.features, servo::FeatureChoice::paper);
  EXPECT_EQ(settings_for("vvs", c).servo.matrix, servo::MatrixKind::simplified);
  c.matrix = "full";
  EXPECT_EQ(settings_for("vvs-simplified", c).servo.features, servo::FeatureChoice::extended);
  c.features = "paper";
  EXPECT_EQ(settings_for("vvs-simplified", c).servo.features, servo::FeatureChoice::paper);
  EXPECT_EQ(settings_for("vvs-simplified", c).servo.matrix, servo::MatrixKind::full);
}

// Bad values and combinations: InputError with the flag's rule.
TEST(SettingsFor, BadChangesAreInputErrors) {
  auto with = [](auto set) {
    SettingsChanges c;
    set(c);
    return c;
  };
  EXPECT_EQ(error_of("newton", {}).rfind("unknown method 'newton'", 0), 0u);
  EXPECT_EQ(error_of("vvs", with([](SettingsChanges& c) { c.matrix = "diagonal"; })), "--matrix must be full or simplified");
  EXPECT_EQ(error_of("vvs", with([](SettingsChanges& c) { c.features = "all"; })), "--features must be paper or extended");
  EXPECT_EQ(error_of("vvs-simplified", with([](SettingsChanges& c) { c.features = "extended"; })),
            "--features extended needs --matrix full (the simplified matrix has no rows for the areas)");
  EXPECT_EQ(error_of("vvs", with([](SettingsChanges& c) { c.gain = 0; })), "--gain must be > 0 and --max-iter >= 0");
  EXPECT_EQ(error_of("vvs", with([](SettingsChanges& c) { c.max_iterations = -1; })), "--gain must be > 0 and --max-iter >= 0");
  EXPECT_EQ(error_of("icp", with([](SettingsChanges& c) { c.max_iterations = 0; })), "--max-iter must be >= 1 for ICP");
  for (auto set : {+[](SettingsChanges& c) { c.restarts = -1; }, +[](SettingsChanges& c) { c.search_samples = -2; },
                   +[](SettingsChanges& c) { c.search_mm = -1; }, +[](SettingsChanges& c) { c.restart_deg = -5; }})
    EXPECT_EQ(error_of("vvs", with(set)).find("must be >= 0"), error_of("vvs", with(set)).size() - 12);
}
