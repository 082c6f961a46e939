// The physics stand-in's settings as plain data (src/core/physics_settings.cpp): each refusal
// names its field, and the friction at a point is the first patch there or the defaults.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "offset_diff_drive/physics_settings.h"
#include "test_fixtures.h"

namespace odd {
namespace {

// The default settings with one edit are refused, naming `named`.
void expectRefused(const std::function<void(PhysicsSettings&)>& edit, const std::string& named) {
  PhysicsSettings s;
  edit(s);
  test::expectRefusedNaming([&] { s.validate(); }, named);
}

TEST(PhysicsSettings, TheDefaultsPass) {
  EXPECT_NO_THROW(PhysicsSettings{}.validate());
}

TEST(PhysicsSettings, EachBadValueIsRefusedByName) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectRefused([](PhysicsSettings& s) { s.step = 0.0; }, "step");
  expectRefused([&](PhysicsSettings& s) { s.step = nan; }, "step");
  expectRefused([](PhysicsSettings& s) { s.contact_stiffness = -1.0; }, "contact_stiffness");
  expectRefused([](PhysicsSettings& s) { s.contact_damping = 0.0; }, "contact_damping");
  expectRefused([](PhysicsSettings& s) { s.tyre_slip = 0.0; }, "tyre_slip");
  expectRefused([](PhysicsSettings& s) { s.max_speed = -2.0; }, "max_speed");
  expectRefused([&](PhysicsSettings& s) { s.mu_rolling = nan; }, "mu_rolling");
  expectRefused([](PhysicsSettings& s) { s.mu_lateral = std::numeric_limits<double>::infinity(); },
                "mu_lateral");
  expectRefused(
      [](PhysicsSettings& s) {
        s.patches.push_back({0.0, 1.0, 0.0, 1.0, 0.5, 0.5});
        s.patches.push_back({2.0, 1.0, 0.0, 1.0, 0.5, 0.5});  // x_min > x_max
      },
      "physics patch 1");
  expectRefused(
      [](PhysicsSettings& s) {
        s.patches.push_back({0.0, 1.0, 0.0, 1.0, -0.1, 0.5});
      },
      "mu_rolling");
  expectRefused(
      [](PhysicsSettings& s) {
        s.patches.push_back({0.0, 1.0, 0.0, 1.0, 0.5, -0.1});
      },
      "mu_lateral");
}

TEST(PhysicsSettings, NegativeDefaultsAreTheParameterSetsMu) {
  RobotParams p;
  p.mu = 0.65;
  PhysicsSettings s;
  double rolling = 0, lateral = 0;
  s.frictionAt(p, 3.0, -4.0, &rolling, &lateral);
  EXPECT_DOUBLE_EQ(rolling, 0.65);
  EXPECT_DOUBLE_EQ(lateral, 0.65);
  s.mu_rolling = 0.3;  // one set, the other still the parameter set's
  s.frictionAt(p, 3.0, -4.0, &rolling, &lateral);
  EXPECT_DOUBLE_EQ(rolling, 0.3);
  EXPECT_DOUBLE_EQ(lateral, 0.65);
}

TEST(PhysicsSettings, TheFirstPatchThatHoldsThePointWinsEdgesIncluded) {
  RobotParams p;
  PhysicsSettings s;
  s.patches.push_back({0.0, 2.0, 0.0, 1.0, 0.2, 0.25});
  s.patches.push_back({1.0, 3.0, 0.0, 1.0, 0.4, 0.45});  // overlaps the first on x in [1, 2]
  double rolling = 0, lateral = 0;
  s.frictionAt(p, 1.5, 0.5, &rolling, &lateral);
  EXPECT_DOUBLE_EQ(rolling, 0.2);
  EXPECT_DOUBLE_EQ(lateral, 0.25);
  s.frictionAt(p, 3.0, 1.0, &rolling, &lateral);  // the second's corner
  EXPECT_DOUBLE_EQ(rolling, 0.4);
  EXPECT_DOUBLE_EQ(lateral, 0.45);
  s.frictionAt(p, 3.0 + 1e-9, 1.0, &rolling, &lateral);  // just outside both
  EXPECT_DOUBLE_EQ(rolling, p.mu);
  EXPECT_DOUBLE_EQ(lateral, p.mu);
}

}  // namespace
}  // namespace odd
