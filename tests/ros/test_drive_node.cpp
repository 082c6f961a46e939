// drive_node in the stack of sim.launch (plc_emulator + plc_bridge), driven as a user would:
// cmd_vel motions that end where odometry says and where the emulator's axes put the robot,
// chassis_state carrying its period's odometry, eq. 25 on the LCM command, the timeout's brake,
// NaN input dropped and counted, the odometry services, ~set_payload, a dynamic_reconfigure
// change, and a bad parameter refused by name. Runs under rostest (tests/ros/drive.test) inside
// a private network namespace.
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_srvs/Empty.h>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <algorithm>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/DriveConfig.h"
#include "offset_diff_drive/SetOdometry.h"
#include "offset_diff_drive/SetPayload.h"
#include "offset_diff_drive/kinematics.h"
#include "process.h"
#include "ros/stack_probe.h"

namespace {

using odd::Vec2;
using odd::Vector3;

constexpr double kOdomVsAxes = 0.002;      // [m] odometry against the emulator's integrated axes
constexpr double kHeadingVsAxes = 0.001;   // [rad]
constexpr double kOdomVsCommand = 0.03;    // [m] against the commanded motion (acceleration ramps)
constexpr double kHeadingVsCommand = 0.02; // [rad]
constexpr double kDirection = 0.5 * odd::kPi / 180;  // [rad] of the compensated command

std::int64_t monotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Pose {
  double x = 0, y = 0, theta = 0;
};

// What the test sees of the stack: ROS topics and the LCM link.
class Stack {
 public:
  Stack() {
    robot = odd::loadParams(std::string(ODD_SOURCE_DIR) + "/config/params/moby.yaml");
    cmd_vel = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    odom_sub = nh.subscribe("odom", 10, &Stack::onOdom, this);
    state_sub = nh.subscribe("chassis_state", 10, &Stack::onState, this);
    diag_sub = nh.subscribe("/diagnostics", 10, &Stack::onDiagnostics, this);
    lcm_.lcm().subscribe("ODD_AXIS_COMMAND", &Stack::onCommand, this);
    lcm_.lcm().subscribe("ODD_AXIS_FEEDBACK", &Stack::onFeedback, this);
    lcm_.start();
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    odom = *m;
    ++odom_count;
    recent_odom[m->header.stamp] = *m;
    if (recent_odom.size() > 50) recent_odom.erase(recent_odom.begin());
  }
  void onState(const offset_diff_drive::ChassisState::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    state = *m;
    const auto it = recent_odom.find(m->header.stamp);
    if (pairing && it != recent_odom.end()) paired.emplace_back(it->second, *m);
  }
  void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& s : m->status) {
      for (const auto& kv : s.values) diagnostics[s.name + "/" + kv.key] = kv.value;
      diagnostics[s.name] = s.message;
    }
  }
  /// A diagnostic's message or value ("" if none yet); the mutex is held.
  std::string diagnostic(const std::string& key) const {
    const auto it = diagnostics.find(key);
    return it == diagnostics.end() ? "" : it->second;
  }
  void onCommand(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::axis_command_t* m) {
    std::lock_guard<std::mutex> l(mutex);
    commands.push_back(*m);
  }
  void onFeedback(const lcm::ReceiveBuffer*, const std::string&,
                  const odd_lcm::axis_feedback_t* m) {
    std::lock_guard<std::mutex> l(mutex);
    if (integrating) integrate(*m);
    last_feedback = *m;
  }

  // The pose the emulator's axes put the robot at, integrated here independently of drive_node
  // (midpoint rule on eq. 9 over each feedback interval) from the pose at start().
  void integrate(const odd_lcm::axis_feedback_t& m) {
    const double dl = m.position[0] - axes[0], dr = m.position[1] - axes[1];
    const double ds = robot.R * (dl + dr) / 2, dtc = robot.R * (dr - dl) / robot.d2;
    w += ds * odd::unit(theta_c + dtc / 2);
    theta_c += dtc;
    axes = {m.position[0], m.position[1], m.position[2]};
  }
  Pose fromAxes() {
    std::lock_guard<std::mutex> l(mutex);
    const Vec2 p = w + robot.d1 * odd::unit(theta_c);
    return {p.x(), p.y(), theta_c + axes[2]};
  }
  Pose odomPose() {
    std::lock_guard<std::mutex> l(mutex);
    const auto& q = odom.pose.pose.orientation;
    return {odom.pose.pose.position.x, odom.pose.pose.position.y,
            2 * std::atan2(q.z, q.w)};
  }
  void startIntegrating() {
    const Pose p = odomPose();
    std::lock_guard<std::mutex> l(mutex);
    axes = {last_feedback.position[0], last_feedback.position[1], last_feedback.position[2]};
    theta_c = p.theta - axes[2];
    w = Vec2(p.x, p.y) - robot.d1 * odd::unit(theta_c);
    integrating = true;
  }

  /// Publishes (vx, vy, wz) in base_link at 50 Hz for `seconds`, then zero for `rest` seconds
  /// (rest = 0: nothing more, as an operator whose joystick node died).
  void drive(double vx, double vy, double wz, double seconds, double rest = 1.0) {
    odd_test::publishTwist(cmd_vel, vx, vy, wz, seconds);
    odd_test::publishTwist(cmd_vel, 0.0, 0.0, 0.0, rest);
  }

  /// pred locks the mutex itself.
  bool waitFor(double seconds, const std::function<bool()>& pred) {
    return odd_test::waitFor(seconds, pred);
  }

  ros::NodeHandle nh;
  odd::RobotParams robot;
  ros::Publisher cmd_vel;
  ros::Subscriber odom_sub, state_sub, diag_sub;
  std::mutex mutex;
  nav_msgs::Odometry odom;
  int odom_count = 0;
  offset_diff_drive::ChassisState state;
  std::map<ros::Time, nav_msgs::Odometry> recent_odom;  // by stamp, the last 50
  bool pairing = false;  // while true, each chassis_state with the odom of its stamp into paired
  std::vector<std::pair<nav_msgs::Odometry, offset_diff_drive::ChassisState>> paired;
  std::map<std::string, std::string> diagnostics;
  std::vector<odd_lcm::axis_command_t> commands;
  odd_lcm::axis_feedback_t last_feedback{};
  bool integrating = false;
  std::array<double, 3> axes{};
  Vec2 w = Vec2::Zero();
  double theta_c = 0;

 private:
  odd_test::LcmThread lcm_;  // last: it stops before the state its handlers write
};

Stack* g_stack = nullptr;

class DriveNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const bool up = s.waitFor(30.0, [&] {
      std::lock_guard<std::mutex> l(s.mutex);
      return s.odom_count > 10 && s.last_feedback.utime > 0 &&
             s.diagnostic("drive_node: bridge").rfind("running", 0) == 0;
    });
    std::lock_guard<std::mutex> l(s.mutex);
    ASSERT_TRUE(up) << "the stack did not come up (bridge: "
                    << s.diagnostic("drive_node: bridge") << "; feedback missed periods "
                    << s.diagnostic("drive_node: bridge/feedback missed periods")
                    << ", PLC status " << s.diagnostic("drive_node: bridge/PLC status") << ")";
  }
  // A motion from the current pose, checked against the emulator's axes and the command.
  void checkMotion(const char* what, double vx, double vy, double wz, double seconds) {
    const Pose start = s.odomPose();
    s.startIntegrating();
    s.drive(vx, vy, wz, seconds);
    ros::WallDuration(0.3).sleep();  // stopped: odometry and axes at the same instant
    const Pose odom = s.odomPose(), axes = s.fromAxes();
    // The commanded motion: the base_link velocity turning with theta_p, integrated finely.
    Pose cmd = start;
    const int n = 10000;
    for (int i = 0; i < n; ++i) {
      const double dt = seconds / n;
      const Vec2 v = odd::rotate(Vec2(vx, vy), cmd.theta + 0.5 * wz * dt);
      cmd.x += v.x() * dt;
      cmd.y += v.y() * dt;
      cmd.theta += wz * dt;
    }
    std::printf("%s: odom (%.4f, %.4f, %.4f), axes (%.4f, %.4f, %.4f), command (%.4f, %.4f, %.4f)\n",
                what, odom.x, odom.y, odom.theta, axes.x, axes.y, axes.theta, cmd.x, cmd.y,
                cmd.theta);
    EXPECT_NEAR(odom.x, axes.x, kOdomVsAxes) << what;
    EXPECT_NEAR(odom.y, axes.y, kOdomVsAxes) << what;
    EXPECT_NEAR(odd::wrapAngle(odom.theta - axes.theta), 0.0, kHeadingVsAxes) << what;
    EXPECT_NEAR(odom.x, cmd.x, kOdomVsCommand) << what;
    EXPECT_NEAR(odom.y, cmd.y, kOdomVsCommand) << what;
    EXPECT_NEAR(odd::wrapAngle(odom.theta - cmd.theta), 0.0, kHeadingVsCommand) << what;
    std::lock_guard<std::mutex> l(s.mutex);
    s.integrating = false;
  }
  Stack& s = *g_stack;
};

TEST_F(DriveNodeTest, MotionsEndWhereOdometryAndTheEmulatorsAxesSay) {
  checkMotion("forward 1 m", 0.2, 0.0, 0.0, 5.0);
  checkMotion("strafe 1 m", 0.0, 0.2, 0.0, 5.0);
  checkMotion("platform turn 90 deg", 0.0, 0.0, 0.5, odd::kPi);
  checkMotion("combined", 0.15, 0.1, 0.3, 4.0);
}

// planner_node reads the odometry from chassis_state alone: each one carries the pose of the odom
// published in the same period (the same stamp) and the odometry's velocity in odom.
TEST_F(DriveNodeTest, ChassisStateCarriesItsPeriodsOdometry) {
  {
    std::lock_guard<std::mutex> l(s.mutex);
    s.pairing = true;
  }
  s.drive(0.15, 0.1, 0.3, 3.0, 0.2);
  std::lock_guard<std::mutex> l(s.mutex);
  s.pairing = false;
  ASSERT_GT(s.paired.size(), 100u) << "odom and chassis_state of the same period, at 50 Hz";
  double moving = 0;
  for (const auto& [o, c] : s.paired) {
    const auto& q = o.pose.pose.orientation;
    const double yaw = 2 * std::atan2(q.z, q.w);
    EXPECT_EQ(c.position.x, o.pose.pose.position.x);
    EXPECT_EQ(c.position.y, o.pose.pose.position.y);
    EXPECT_NEAR(odd::wrapAngle(c.theta_p - yaw), 0.0, 1e-12);
    EXPECT_TRUE(c.theta_p > -odd::kPi && c.theta_p <= odd::kPi) << c.theta_p;
    // odom's twist is the window's mean of each interval's in base_link, turned at its
    // mid-heading; chassis_state's the window's mean velocity in odom. Turned here at the end's
    // heading, odom's lags by the heading's change over half the window: 0.3 rad/s x 20 ms x
    // 0.18 m/s = 1.1e-3 m/s; 1e-2 allows a feedback stall of 300 ms in the window. In base_link,
    // or turned the wrong way, it would be off by up to 0.18 m/s x 2 sin(0.45) = 0.16 m/s.
    const Vec2 v = odd::rotate(Vec2(o.twist.twist.linear.x, o.twist.twist.linear.y), yaw);
    EXPECT_NEAR(c.measured.linear.x, v.x(), 1e-2);
    EXPECT_NEAR(c.measured.linear.y, v.y(), 1e-2);
    EXPECT_NEAR(c.measured.angular.z, o.twist.twist.angular.z, 1e-9);
    EXPECT_NEAR(std::hypot(c.measured.linear.x, c.measured.linear.y), c.speed_measured, 1e-12);
    moving = std::max(moving, c.speed_measured);
  }
  EXPECT_GT(moving, 0.15) << "the pairs cover the motion";
}

// Eq. 25 on the LCM command: a pull command 10 deg off pure pull comes out turned by
// -k gamma_err = -20 deg (the default band is +-25 deg about pure pull, k = 2).
TEST_F(DriveNodeTest, APullCommandWithAHeadingErrorIsCorrectedAsEq25Says) {
  ros::WallDuration(0.5).sleep();
  double theta_c, theta_p;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    theta_c = s.state.theta_c;
    s.commands.clear();
  }
  theta_p = s.odomPose().theta;
  const double err = odd::deg2rad(10.0);
  const double world = theta_c + odd::kPi + err;  // the commanded direction in odom
  const Vec2 v = 0.1 * odd::unit(world - theta_p);    // in base_link
  geometry_msgs::Twist t;
  t.linear.x = v.x();
  t.linear.y = v.y();
  s.cmd_vel.publish(t);
  odd_lcm::axis_command_t first{};
  ASSERT_TRUE(s.waitFor(2.0, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    for (const auto& c : s.commands) {
      if (std::abs(c.wheel_left) + std::abs(c.wheel_right) > 1e-6) {
        first = c;
        return true;
      }
    }
    return false;
  }));
  const Vector3 out =
      odd::jacobian(s.robot, theta_c) * Vector3(first.wheel_left, first.wheel_right, first.platform);
  const double direction = std::atan2(out.y(), out.x());
  EXPECT_NEAR(odd::wrapAngle(direction - (world - 2 * err)), 0.0, kDirection)
      << "commanded " << odd::rad2deg(direction) << " deg, eq. 25 says "
      << odd::rad2deg(world - 2 * err);
  ros::WallDuration(0.1).sleep();
  {
    std::lock_guard<std::mutex> l(s.mutex);
    EXPECT_EQ(s.state.compensation, offset_diff_drive::ChassisState::COMPENSATION_APPLIED);
    EXPECT_NEAR(s.state.gamma_err, err, 0.02);
  }
  s.drive(0, 0, 0, 0.0, 0.5);
}

// A cmd_vel stream lost while asking for motion brakes on its timeout and stays a warning; one
// ended by a zero cmd_vel (a teleop let go) is idle, OK (it stayed a warning once at rest).
TEST_F(DriveNodeTest, TheTimeoutBrakesToZero) {
  s.drive(0.2, 0.0, 0.0, 1.0, 0.0);  // then silence
  const std::int64_t last = monotonicNs();
  ros::WallDuration(1.2).sleep();
  EXPECT_TRUE(s.waitFor(2.5, [&] {  // the diagnostics come once a second
    std::lock_guard<std::mutex> l(s.mutex);
    return s.diagnostics["drive_node: command"] ==
           "cmd_vel stopped while asking for motion: braked to zero";
  })) << s.diagnostics["drive_node: command"];
  std::int64_t zero_at = -1;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    for (const auto& c : s.commands) {
      if (c.monotonic_ns > last && zero_at < 0 && c.wheel_left == 0 && c.wheel_right == 0) {
        zero_at = c.monotonic_ns;
      }
    }
  }
  ASSERT_GT(zero_at, 0) << "the commands never reached zero";
  const double brake = (zero_at - last) * 1e-9;
  std::printf("last cmd_vel -> zero command: %.3f s (timeout 0.5 s, then 0.1 s of ramp)\n", brake);
  EXPECT_GT(brake, 0.45);
  EXPECT_LT(brake, 0.75);
  s.drive(0.0, 0.0, 0.0, 0.3, 0.0);  // a zero cmd_vel, then silence
  EXPECT_TRUE(s.waitFor(3.5, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.diagnostics["drive_node: command"] ==
           "idle: no fresh cmd_vel or setpoint, commanding zero";
  })) << s.diagnostics["drive_node: command"];
}

TEST_F(DriveNodeTest, NonFiniteCmdVelIsDroppedAndCounted) {
  geometry_msgs::Twist t;
  t.linear.x = std::nan("");
  for (int i = 0; i < 3; ++i) s.cmd_vel.publish(t);
  ASSERT_TRUE(s.waitFor(3.0, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.diagnostics["drive_node: command/cmd_vel rejected (non-finite)"] == "3";
  })) << s.diagnostics["drive_node: command/cmd_vel rejected (non-finite)"];
  std::lock_guard<std::mutex> l(s.mutex);
  for (const auto& c : s.commands) {
    EXPECT_TRUE(std::isfinite(c.wheel_left) && std::isfinite(c.wheel_right) &&
                std::isfinite(c.platform));
  }
}

TEST_F(DriveNodeTest, TheOdometryServicesMoveThePoseWithoutAJump) {
  offset_diff_drive::SetOdometry set;
  set.request.x = 1.5;
  set.request.y = -2.0;
  set.request.theta = 0.25;
  ASSERT_TRUE(ros::service::call("drive_node/set_odometry", set));
  EXPECT_TRUE(set.response.success);
  ros::WallDuration(0.2).sleep();
  Pose p = s.odomPose();
  EXPECT_NEAR(p.x, 1.5, 1e-9);
  EXPECT_NEAR(p.y, -2.0, 1e-9);
  EXPECT_NEAR(p.theta, 0.25, 1e-9);
  s.drive(0.2, 0.0, 0.0, 1.0, 0.5);
  p = s.odomPose();
  EXPECT_NEAR(std::hypot(p.x - 1.5, p.y + 2.0), 0.2, kOdomVsCommand);  // 1 s at 0.2 m/s
  std_srvs::Empty reset;
  ASSERT_TRUE(ros::service::call("drive_node/reset_odometry", reset));
  ros::WallDuration(0.2).sleep();
  p = s.odomPose();
  EXPECT_EQ(p.x, 0.0);
  EXPECT_EQ(p.theta, 0.0);
}

// ~set_payload: a value the parameter set refuses is refused by name, the old payload kept; a
// good one reaches chassis_state at once, with the margins it makes and the demand predicted.
TEST_F(DriveNodeTest, SetPayloadIsCheckedAndChassisStateFollowsIt) {
  ASSERT_TRUE(s.waitFor(5, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.state.header.stamp.toSec() > 0;
  }));
  const double margin_before = [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    EXPECT_EQ(s.state.payload_mass, s.robot.payload_mass);
    EXPECT_FALSE(s.state.dynamic_limits);  // config/drive.yaml: off
    EXPECT_TRUE(std::isfinite(s.state.tipover_margin_dynamic));
    return s.state.tipover_margin;
  }();
  offset_diff_drive::SetPayload bad;
  bad.request.mass = -5.0;
  bad.request.height = 0.5;
  ASSERT_TRUE(ros::service::call("drive_node/set_payload", bad));
  EXPECT_FALSE(bad.response.success);
  // Named as the request has it, and the parameter set's key beside it.
  EXPECT_NE(bad.response.message.find("'mass' (payload_mass) = -5: must be"), std::string::npos)
      << bad.response.message;
  bad.request.mass = 10.0;
  bad.request.height = std::nan("");
  ASSERT_TRUE(ros::service::call("drive_node/set_payload", bad));
  EXPECT_FALSE(bad.response.success);
  EXPECT_NE(bad.response.message.find("'height' (h_payload) = .nan: must be"), std::string::npos)
      << bad.response.message;

  offset_diff_drive::SetPayload good;
  good.request.mass = 100.0;
  good.request.x = 0.12;
  good.request.height = 0.5;
  ASSERT_TRUE(ros::service::call("drive_node/set_payload", good));
  EXPECT_TRUE(good.response.success) << good.response.message;
  // The message that first shows the payload may carry the prediction of a period stepped just
  // before the service call; within a period or two, and the robot at rest, the dynamic margin
  // is the static one of the new payload.
  EXPECT_TRUE(s.waitFor(3, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.state.payload_mass == 100.0 && s.state.payload.x == 0.12 &&
           s.state.payload.z == 0.5 &&
           std::abs(s.state.tipover_margin_dynamic - s.state.tipover_margin) < 1e-6;
  })) << "the dynamic margin at rest is the static one: " << s.state.tipover_margin_dynamic
      << " against " << s.state.tipover_margin;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    EXPECT_NE(s.state.tipover_margin, margin_before);
  }
  EXPECT_TRUE(s.waitFor(2.5, [&] {  // the diagnostics come once a second
    std::lock_guard<std::mutex> l(s.mutex);
    return s.diagnostic("drive_node: dynamics/dynamic limiter") == "off";
  }));
  offset_diff_drive::SetPayload back;  // the parameter set's, for the other cases
  back.request.mass = s.robot.payload_mass;
  back.request.x = s.robot.payload_x;
  back.request.y = s.robot.payload_y;
  back.request.height = s.robot.h_payload;
  ASSERT_TRUE(ros::service::call("drive_node/set_payload", back));
  EXPECT_TRUE(back.response.success) << back.response.message;
}

// dynamic_reconfigure through its service, as dynparam and rqt use it (dynamic_reconfigure's
// C++ Client reads an uninitialised bool of its own, which UBSan stops).
double reconfigured(const dynamic_reconfigure::Config& c, const std::string& name) {
  for (const auto& d : c.doubles) {
    if (d.name == name) return d.value;
  }
  ADD_FAILURE() << "no parameter " << name << " in the reconfigure answer";
  return std::nan("");
}

dynamic_reconfigure::Config setDouble(const std::string& name, double value) {
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter d;
  d.name = name;
  d.value = value;
  srv.request.config.doubles.push_back(d);
  EXPECT_TRUE(ros::service::call("drive_node/set_parameters", srv)) << name;
  return srv.response.config;
}

// A request the node refuses: the call fails (dynparam exits non-zero), nothing changes.
bool refused(const std::string& name, double value) {
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::DoubleParameter d;
  d.name = name;
  d.value = value;
  srv.request.config.doubles.push_back(d);
  return !ros::service::call("drive_node/set_parameters", srv);
}

TEST_F(DriveNodeTest, ADynamicReconfigureChangeTakesEffect) {
  ASSERT_TRUE(ros::service::waitForService("drive_node/set_parameters", ros::Duration(5)));
  double configured = 0;  // config/drive.yaml's, restored at the end
  ASSERT_TRUE(ros::param::get("drive_node/publish_rate", configured));
  EXPECT_DOUBLE_EQ(reconfigured(setDouble("publish_rate", 20.0), "publish_rate"), 20.0);
  ros::WallDuration(0.5).sleep();
  int before;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    before = s.odom_count;
  }
  ros::WallDuration(2.0).sleep();
  int after;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    after = s.odom_count;
  }
  const double rate = (after - before) / 2.0;
  std::printf("odom at publish_rate 20: %.1f Hz\n", rate);
  EXPECT_NEAR(rate, 20.0, 2.0);
  setDouble("publish_rate", configured);
}

// Issue 16: a value outside the schema's range was clamped by dynamic_reconfigure's server
// (cmd_vel_timeout 20 became 10), and one the parameter set forbids was refused only in the
// node's log. Now every request goes through the schema: in range it takes effect (20 s is
// 20 s), outside it or above the set's limits the call fails and the value stays.
TEST_F(DriveNodeTest, DynamicReconfigureRefusesWhatTheSchemaRefusesNeverClamps) {
  ASSERT_TRUE(ros::service::waitForService("drive_node/set_parameters", ros::Duration(5)));
  EXPECT_DOUBLE_EQ(reconfigured(setDouble("cmd_vel_timeout", 20.0), "cmd_vel_timeout"), 20.0);
  double held = 0;
  EXPECT_TRUE(ros::param::get("drive_node/cmd_vel_timeout", held));
  EXPECT_DOUBLE_EQ(held, 20.0);  // the parameter server says the same
  EXPECT_TRUE(refused("wheel_speed_max", s.robot.wheel_speed_max + 10));  // the set's 30
  EXPECT_TRUE(refused("cmd_vel_timeout", 3600.5));                       // [0, 3600]
  EXPECT_TRUE(refused("cmd_vel_timeout", -0.1));
  EXPECT_TRUE(refused("compensation_gain", 4.01));                       // [0, 4]
  EXPECT_TRUE(refused("publish_rate", 0.0));                             // [1, 250]
  EXPECT_TRUE(refused("wheel_accel_max", 0.0));                          // (0, 10000]
  EXPECT_TRUE(refused("period", 0.002));  // not reconfigurable at all
  const auto now = setDouble("wheel_accel_max", 20.0);  // an in-range one: the rest unchanged
  EXPECT_DOUBLE_EQ(reconfigured(now, "cmd_vel_timeout"), 20.0);
  EXPECT_DOUBLE_EQ(reconfigured(now, "wheel_speed_max"), s.robot.wheel_speed_max);
  EXPECT_DOUBLE_EQ(reconfigured(now, "compensation_gain"), 2.0);
  setDouble("cmd_vel_timeout", 0.5);
}

// The dynamic limiter and its bounds change at run time as the kinematic limits do (a new user
// found `dynparam set /drive_node dynamic_limits true` refused): on, chassis_state and the
// diagnostics say so; a bound outside its range is refused like any other, one inside it is the
// drive's at once (the diagnostics tell the bounds in effect).
TEST_F(DriveNodeTest, TheDynamicLimiterAndItsBoundsChangeAtRunTime) {
  ASSERT_TRUE(ros::service::waitForService("drive_node/set_parameters", ros::Duration(5)));
  const auto setLimiter = [](bool on) {
    dynamic_reconfigure::Reconfigure srv;
    dynamic_reconfigure::BoolParameter b;
    b.name = "dynamic_limits";
    b.value = on;
    srv.request.config.bools.push_back(b);
    EXPECT_TRUE(ros::service::call("drive_node/set_parameters", srv));
    for (const auto& x : srv.response.config.bools) {
      if (x.name == "dynamic_limits") return static_cast<bool>(x.value);
    }
    ADD_FAILURE() << "no dynamic_limits in the reconfigure answer";
    return !on;
  };
  EXPECT_TRUE(setLimiter(true));
  EXPECT_TRUE(s.waitFor(2.5, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.state.dynamic_limits && s.diagnostic("drive_node: dynamics/dynamic limiter") == "on";
  }));
  EXPECT_TRUE(refused("dynamic_torque_fraction", 0.0));  // (0, 1]
  EXPECT_TRUE(refused("dynamic_traction_use_max", 1.01));
  EXPECT_TRUE(refused("dynamic_margin_min", 0.51));  // [0, 0.5] m
  EXPECT_DOUBLE_EQ(
      reconfigured(setDouble("dynamic_torque_fraction", 0.5), "dynamic_torque_fraction"), 0.5);
  double held = 0;
  EXPECT_TRUE(ros::param::get("drive_node/dynamic_torque_fraction", held));
  EXPECT_DOUBLE_EQ(held, 0.5);
  setDouble("dynamic_traction_use_max", 0.6);
  setDouble("dynamic_margin_min", 0.05);
  // The drive itself keeps them: its diagnostics tell the bounds in effect.
  EXPECT_TRUE(s.waitFor(2.5, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return s.diagnostic("drive_node: dynamics/torque bound [% of the limit]") == "50.0" &&
           s.diagnostic("drive_node: dynamics/traction use bound") == "0.600" &&
           s.diagnostic("drive_node: dynamics/dynamic margin bound [m]") == "0.050";
  }));
  setDouble("dynamic_torque_fraction", 0.9);  // config/drive.yaml's, for the other cases
  setDouble("dynamic_traction_use_max", 0.8);
  setDouble("dynamic_margin_min", 0.02);
  EXPECT_FALSE(setLimiter(false));
  EXPECT_TRUE(s.waitFor(2.5, [&] {
    std::lock_guard<std::mutex> l(s.mutex);
    return !s.state.dynamic_limits && s.diagnostic("drive_node: dynamics/dynamic limiter") == "off";
  }));
}

TEST_F(DriveNodeTest, ABadParameterMakesTheNodeExitNamingIt) {
  auto run = [](std::vector<std::string> args) {
    odd::test::Process p(args, "/tmp/odd_bad_drive_node.log");
    const int code = p.wait(20.0);
    return std::make_pair(code, p.output());
  };
  const std::string params = "_params_file:=" + std::string(ODD_SOURCE_DIR) +
                             "/config/params/moby.yaml";
  auto [code, out] = run({DRIVE_NODE_BIN, "__name:=bad_drive", params, "_compensation_gain:=-1.0"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("compensation_gain"), std::string::npos) << out;
  std::tie(code, out) = run({DRIVE_NODE_BIN, "__name:=bad_drive2"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("params_file"), std::string::npos) << out;
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_drive_node");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  Stack stack;
  g_stack = &stack;
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  return r;
}
