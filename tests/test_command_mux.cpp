// drive_node's command multiplexer (src/drive/command_mux.cpp): cmd_vel, then the setpoint,
// then nothing, by their timeouts; a setpoint in base_link turned by the platform's heading; the
// cmd_vel turn-rate estimate, where a step in the direction is not a turn; bad settings named.
#include <gtest/gtest.h>

#include <cmath>

#include "offset_diff_drive/drive/command_mux.h"
#include "test_fixtures.h"

namespace odd::drive {
namespace {

TEST(CommandMux, CmdVelWinsWhileFreshThenTheSetpointThenNothing) {
  MuxSettings s;
  s.cmd_vel_timeout = 0.5;
  s.setpoint_timeout = 0.1;
  CommandMux mux(s);
  EXPECT_EQ(mux.select(0.0, 0.0).source, Source::kNone);
  TaskCommand sp;
  sp.v = Vec2(0.3, 0.0);
  sp.omega = 0.1;
  mux.setSetpoint(0.0, sp, /*in_odom=*/true);
  EXPECT_EQ(mux.select(0.05, 0.0).source, Source::kSetpoint);
  mux.setCmdVel(0.05, Vector3(0.0, 0.2, 0.0));  // an operator takes over
  mux.setSetpoint(0.06, sp, true);
  const CommandMux::Selected both = mux.select(0.07, kPi / 2);
  EXPECT_EQ(both.source, Source::kCmdVel);
  // cmd_vel is in base_link: +y of a platform facing +y is -x in odom.
  EXPECT_NEAR(both.command.v.x(), -0.2, 1e-12);
  EXPECT_NEAR(both.command.v.y(), 0.0, 1e-12);
  mux.setSetpoint(0.5, sp, true);
  EXPECT_EQ(mux.select(0.55, 0.0).source, Source::kCmdVel);  // 0.5 s old: still fresh
  const CommandMux::Selected later = mux.select(0.56, 0.0);
  EXPECT_EQ(later.source, Source::kSetpoint);
  EXPECT_TRUE(later.cmd_vel_timed_out);
  const CommandMux::Selected none = mux.select(0.7, 0.0);
  EXPECT_EQ(none.source, Source::kNone);
  EXPECT_TRUE(none.setpoint_timed_out);
  EXPECT_EQ(none.command.v, Vec2::Zero());
}

TEST(CommandMux, ATimeoutOfZeroNeverExpires) {
  MuxSettings s;
  s.cmd_vel_timeout = 0.0;
  CommandMux mux(s);
  mux.setCmdVel(0.0, Vector3(0.1, 0.0, 0.0));
  EXPECT_EQ(mux.select(3600.0, 0.0).source, Source::kCmdVel);
  EXPECT_FALSE(mux.select(3600.0, 0.0).cmd_vel_timed_out);
}

TEST(CommandMux, ASetpointInBaseLinkIsTurnedByThePlatformHeading) {
  CommandMux mux(MuxSettings{});
  TaskCommand sp;
  sp.v = Vec2(1.0, 0.0);
  mux.setSetpoint(0.0, sp, /*in_odom=*/false);
  const Vec2 v = mux.select(0.0, 0.3).command.v;
  EXPECT_NEAR(v.x(), std::cos(0.3), 1e-12);
  EXPECT_NEAR(v.y(), std::sin(0.3), 1e-12);
}

// The omega of a cmd_vel is angular.z plus the rate of its direction in base_link.
TEST(CommandMux, TheCmdVelTurnRateIsAngularZPlusTheDirectionsRate) {
  MuxSettings s;
  s.omega_filter = 0.1;
  CommandMux mux(s);
  const double direction_rate = 0.5, wz = 0.2;  // [rad/s]
  for (int i = 0; i <= 100; ++i) {              // 2 s at 50 Hz
    const double t = 0.02 * i;
    mux.setCmdVel(
        t, Vector3(0.4 * std::cos(direction_rate * t), 0.4 * std::sin(direction_rate * t), wz));
  }
  EXPECT_NEAR(mux.select(2.0, 0.0).command.omega, wz + direction_rate, 1e-6);
  // Stopped: no direction, no rate.
  mux.setCmdVel(2.02, Vector3(0.0, 0.0, wz));
  EXPECT_NEAR(mux.select(2.02, 0.0).command.omega, wz, 1e-12);
  EXPECT_THROW(mux.setCmdVel(2.04, Vector3(std::nan(""), 0.0, 0.0)), std::invalid_argument);
}

// A step in the commanded direction (the experiments' hits: 84 deg at once) is not a turn; a
// change just under omega_step still is.
TEST(CommandMux, AStepInTheDirectionIsNotATurn) {
  MuxSettings s;
  s.omega_filter = 0.1;
  s.omega_step = 0.5;
  const double wz = 0.2;
  CommandMux mux(s);
  mux.setCmdVel(0.0, Vector3(-0.05, 0.0, wz));
  mux.setCmdVel(0.004, Vector3(-0.05, 0.5, wz));  // the hit: direction 180 -> 95.7 deg
  EXPECT_NEAR(mux.select(0.004, 0.0).command.omega, wz, 1e-12);
  mux.setCmdVel(0.008, Vector3(-0.05, 0.5, wz));
  EXPECT_NEAR(mux.select(0.008, 0.0).command.omega, wz, 1e-12);
  mux.setCmdVel(0.012, Vector3(-0.05, 0.0, wz));  // and back
  EXPECT_NEAR(mux.select(0.012, 0.0).command.omega, wz, 1e-12);
  // 0.49 rad in one 4 ms period is taken as a turn (the filter's first step of 122.5 rad/s).
  CommandMux turn(s);
  turn.setCmdVel(0.0, Vector3(1.0, 0.0, 0.0));
  turn.setCmdVel(0.004, Vector3(std::cos(0.49), std::sin(0.49), 0.0));
  const double a = 1.0 - std::exp(-0.004 / 0.1);
  EXPECT_NEAR(turn.select(0.004, 0.0).command.omega, a * 0.49 / 0.004, 1e-9);
}

TEST(CommandMux, BadSettingsAreRefusedByName) {
  MuxSettings s;
  s.cmd_vel_timeout = -1.0;
  try {
    CommandMux mux(s);
    FAIL() << "accepted a negative timeout";
  } catch (const config::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cmd_vel_timeout"), std::string::npos) << e.what();
  }
  s = MuxSettings{};
  s.omega_filter = std::nan("");
  EXPECT_THROW(CommandMux{s}, config::Error);
  s = MuxSettings{};
  s.omega_step = 0.0;
  EXPECT_THROW(CommandMux{s}, config::Error);
}

}  // namespace
}  // namespace odd::drive
