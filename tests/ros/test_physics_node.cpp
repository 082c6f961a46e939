// physics_node as the PLC of sim.launch (plc:=physics), through the real plc_bridge and
// drive_node: the bridge runs with no fault and no invalid frame; a commanded rate shows in the
// PLC's feedback and in ground_truth/odom, which agrees with drive_node's odometry; the contacts
// carry the robot's weight; the services (pause, resume, reset_pose, apply_force,
// add_friction_patch) do what they say and refuse bad input; /diagnostics reports real time. A
// second physics_node alone (namespace alone) passes the PLC-side cases plc_emulator passes
// (tests/plc_conformance.h) and counts them by reason. A bad parameter stops the node, named.
// Runs under rostest (tests/ros/physics.test) inside a private network namespace.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <map>
#include <mutex>
#include <set>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "offset_diff_drive/AddFrictionPatch.h"
#include "offset_diff_drive/ApplyForce.h"
#include "offset_diff_drive/Contacts.h"
#include "offset_diff_drive/ResetPose.h"
#include "offset_diff_drive/angles.h"
#include "offset_diff_drive/params.h"
#include "plc_conformance.h"
#include "process.h"
#include "ros/stack_probe.h"

namespace {

constexpr double kRateTolerance = 0.05;     // [rad/s] the PLC's PI loops against the command
constexpr double kSpeedTolerance = 0.01;    // [m/s] ground truth against cmd_vel
constexpr double kOdomVsTruth = 0.02;       // [m] drive_node's odometry against ground truth
constexpr double kWeightTolerance = 0.01;   // [-] of m g carried by the three contacts
constexpr double kPoseTolerance = 1e-3;     // [m] after reset_pose
constexpr double kGravity = 9.81;           // [m/s^2]
enum BridgeState { kRunning = 1, kFault = 3, kPlcFault = 5 };

double yawOf(const geometry_msgs::Quaternion& q) {
  return 2 * std::atan2(q.z, q.w);
}

class Stack {
 public:
  Stack() {
    robot = odd::loadParams(std::string(ODD_SOURCE_DIR) + "/config/params/moby.yaml");
    cmd_vel = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    subs.push_back(nh.subscribe("ground_truth/odom", 10, &Stack::onTruth, this));
    subs.push_back(nh.subscribe("odom", 10, &Stack::onOdom, this));
    subs.push_back(nh.subscribe("ground_truth/contacts", 10, &Stack::onContacts, this));
    subs.push_back(nh.subscribe("/diagnostics", 50, &Stack::onDiagnostics, this));
    lcm_.lcm().subscribe("ODD_AXIS_COMMAND", &Stack::onCommand, this);
    lcm_.lcm().subscribe("ODD_AXIS_FEEDBACK", &Stack::onFeedback, this);
    lcm_.lcm().subscribe("ODD_BRIDGE_STATUS", &Stack::onStatus, this);
    lcm_.start();
  }
  void onTruth(const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    truth = *m;
    ++truths;
  }
  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    odom = *m;
  }
  void onContacts(const offset_diff_drive::Contacts::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    contacts = *m;
  }
  void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex);
    for (const auto& s : m->status) {
      // Keyed by the node's port (the hardware id), so that the two stand-ins stay apart.
      const std::string who = s.hardware_id + "/" + s.name.substr(s.name.find(": ") + 2);
      for (const auto& kv : s.values) diagnostics[who + "/" + kv.key] = kv.value;
      diagnostics[who] = s.message;
      levels[who] = s.level;
    }
  }
  void onCommand(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::axis_command_t* m) {
    std::lock_guard<std::mutex> l(mutex);
    command = *m;
  }
  void onFeedback(const lcm::ReceiveBuffer*, const std::string&,
                  const odd_lcm::axis_feedback_t* m) {
    std::lock_guard<std::mutex> l(mutex);
    feedback = *m;
  }
  void onStatus(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::bridge_status_t* m) {
    std::lock_guard<std::mutex> l(mutex);
    status = *m;
    states_seen.insert(m->state);
  }

  void drive(double vx, double vy, double wz, double seconds) {
    odd_test::publishTwist(cmd_vel, vx, vy, wz, seconds);
  }
  /// pred runs with the mutex held.
  bool waitFor(double seconds, const std::function<bool()>& pred) {
    return odd_test::waitFor(seconds, pred, &mutex);
  }
  /// Waits for the next ground truth and returns it.
  nav_msgs::Odometry nextTruth() {
    int n = 0;
    {
      std::lock_guard<std::mutex> l(mutex);
      n = truths;
    }
    waitFor(2.0, [&] { return truths > n; });
    std::lock_guard<std::mutex> l(mutex);
    return truth;
  }
  std::string diag(const std::string& key) {
    std::lock_guard<std::mutex> l(mutex);
    return diagnostics.count(key) ? diagnostics[key] : "";
  }
  template <typename Srv>
  Srv call(const std::string& name, Srv srv) {
    EXPECT_TRUE(ros::service::waitForService(name, ros::Duration(10.0))) << name;
    EXPECT_TRUE(ros::service::call(name, srv)) << name;
    return srv;
  }

  ros::NodeHandle nh;
  odd::RobotParams robot;
  ros::Publisher cmd_vel;
  std::vector<ros::Subscriber> subs;
  std::mutex mutex;
  nav_msgs::Odometry truth, odom;
  int truths = 0;
  offset_diff_drive::Contacts contacts;
  std::map<std::string, std::string> diagnostics;
  std::map<std::string, int> levels;
  odd_lcm::axis_command_t command{};
  odd_lcm::axis_feedback_t feedback{};
  odd_lcm::bridge_status_t status{};
  std::set<int> states_seen;

 private:
  odd_test::LcmThread lcm_;  // last: it stops before the state its handlers write
};

Stack* g_stack = nullptr;
int g_linked_port = 0, g_alone_port = 0;

std::string linked(const std::string& task) {
  return "physics_node: simulated PLC at 127.0.0.1:" + std::to_string(g_linked_port) + "/" + task;
}
std::string alone(const std::string& task) {
  return "physics_node: simulated PLC at 127.0.0.1:" + std::to_string(g_alone_port) + "/" + task;
}

class PhysicsNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(s.waitFor(30.0, [&] {
      return s.status.state == kRunning && s.truths > 10 && s.feedback.utime > 0;
    })) << "the stack did not come up (bridge state " << int(s.status.state) << ": "
        << s.status.reason << ")";
  }
  Stack& s = *g_stack;
};

TEST_F(PhysicsNodeTest, TheBridgeRunsWithNoFaultAndNoInvalidFrame) {
  s.drive(0.0, 0.0, 0.0, 2.0);
  std::lock_guard<std::mutex> l(s.mutex);
  const odd_lcm::bridge_status_t& b = s.status;
  EXPECT_EQ(b.state, kRunning) << b.reason;
  EXPECT_EQ(s.states_seen.count(kFault) + s.states_seen.count(kPlcFault), 0u);
  EXPECT_EQ(b.feedback_foreign + b.feedback_short + b.feedback_long + b.feedback_bad_magic +
                b.feedback_bad_version + b.feedback_bad_length + b.feedback_bad_crc +
                b.feedback_bad_value + b.feedback_old_session + b.feedback_duplicate +
                b.feedback_out_of_order,
            0);
  EXPECT_EQ(b.plc_sessions, 1);
  EXPECT_GT(b.feedback_received, 250);
  EXPECT_TRUE(s.feedback.caster_valid);  // the simulated caster encoder
  EXPECT_TRUE(std::isfinite(s.feedback.caster_angle));
}

TEST_F(PhysicsNodeTest, ACommandedRateShowsInTheFeedbackAndInTheGroundTruth) {
  const nav_msgs::Odometry t0 = s.nextTruth();
  nav_msgs::Odometry o0;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    o0 = s.odom;
  }
  s.drive(0.2, 0.0, 0.0, 4.0);  // along the platform's x
  {
    std::lock_guard<std::mutex> l(s.mutex);
    std::printf("command (%.4f, %.4f, %.4f) rad/s, feedback (%.4f, %.4f, %.4f) rad/s\n",
                s.command.wheel_left, s.command.wheel_right, s.command.platform,
                s.feedback.velocity[0], s.feedback.velocity[1], s.feedback.velocity[2]);
    EXPECT_NEAR(s.feedback.velocity[0], s.command.wheel_left, kRateTolerance);
    EXPECT_NEAR(s.feedback.velocity[1], s.command.wheel_right, kRateTolerance);
    EXPECT_NEAR(s.feedback.velocity[2], s.command.platform, kRateTolerance);
    EXPECT_GT(std::abs(s.command.wheel_left) + std::abs(s.command.wheel_right), 0.5);
  }
  const nav_msgs::Odometry t1 = s.nextTruth();
  const double speed = std::hypot(t1.twist.twist.linear.x, t1.twist.twist.linear.y);
  std::printf("ground truth: %.4f m/s in (%.4f, %.4f), turning %.4f rad/s\n", speed,
              t1.twist.twist.linear.x, t1.twist.twist.linear.y, t1.twist.twist.angular.z);
  EXPECT_NEAR(t1.twist.twist.linear.x, 0.2, kSpeedTolerance);
  EXPECT_NEAR(t1.twist.twist.linear.y, 0.0, kSpeedTolerance);
  EXPECT_EQ(t1.header.frame_id, "world");
  EXPECT_EQ(t1.child_frame_id, "ground_truth/base_link");
  s.drive(0.0, 0.0, 0.0, 1.0);
  // drive_node's odometry (odom starts at the start pose) against the ground truth.
  const nav_msgs::Odometry t2 = s.nextTruth();
  nav_msgs::Odometry o2;
  {
    std::lock_guard<std::mutex> l(s.mutex);
    o2 = s.odom;
  }
  const double truth_moved = std::hypot(t2.pose.pose.position.x - t0.pose.pose.position.x,
                                        t2.pose.pose.position.y - t0.pose.pose.position.y);
  const double odom_moved = std::hypot(o2.pose.pose.position.x - o0.pose.pose.position.x,
                                       o2.pose.pose.position.y - o0.pose.pose.position.y);
  std::printf("moved: ground truth %.4f m, odometry %.4f m\n", truth_moved, odom_moved);
  EXPECT_NEAR(truth_moved, 0.8, 0.05);  // 4 s at 0.2 m/s, less the ramps
  EXPECT_NEAR(odom_moved, truth_moved, kOdomVsTruth);
}

TEST_F(PhysicsNodeTest, TheContactsCarryTheRobotsWeight) {
  s.drive(0.0, 0.0, 0.0, 0.5);
  std::lock_guard<std::mutex> l(s.mutex);
  ASSERT_EQ(s.contacts.contacts.size(), 3u);
  double load = 0;
  for (const auto& c : s.contacts.contacts) {
    EXPECT_FALSE(c.lifted) << c.name;
    load += c.normal_force;
  }
  const odd::RobotParams& p = s.robot;
  const double weight = kGravity * (p.m_b + 2 * p.m_w + p.m_p + p.payload_mass + p.m_cf + p.m_cw);
  EXPECT_NEAR(load / weight, 1.0, kWeightTolerance) << load << " N of " << weight << " N";
  EXPECT_EQ(s.contacts.contacts[2].name, "caster_wheel");
}

TEST_F(PhysicsNodeTest, PausedTheRobotStandsStillAndResumedItMoves) {
  ASSERT_TRUE(s.call("/physics_node/pause", std_srvs::Trigger()).response.success);
  s.drive(0.2, 0.0, 0.0, 0.5);
  const nav_msgs::Odometry a = s.nextTruth();
  s.drive(0.2, 0.0, 0.0, 1.0);
  const nav_msgs::Odometry b = s.nextTruth();
  EXPECT_EQ(a.pose.pose.position.x, b.pose.pose.position.x);
  EXPECT_EQ(s.diag(linked("pacing")), "paused");
  {
    std::lock_guard<std::mutex> l(s.mutex);
    EXPECT_EQ(s.status.state, kRunning);  // the PLC answers all the same
  }
  ASSERT_TRUE(s.call("/physics_node/resume", std_srvs::Trigger()).response.success);
  s.drive(0.2, 0.0, 0.0, 1.0);
  const nav_msgs::Odometry c = s.nextTruth();
  EXPECT_GT(std::hypot(c.pose.pose.position.x - b.pose.pose.position.x,
                       c.pose.pose.position.y - b.pose.pose.position.y),
            0.05);
  s.drive(0.0, 0.0, 0.0, 1.0);
}

TEST_F(PhysicsNodeTest, AResetPutsTheRobotAtThePose) {
  offset_diff_drive::ResetPose r;
  r.request.x = 1.5;
  r.request.y = -0.5;
  r.request.theta_p = 0.3;
  r.request.theta_c = 0.3;
  r.request.beta = -odd::kPi / 2;
  ASSERT_TRUE(s.call("/physics_node/reset_pose", r).response.success);
  s.drive(0.0, 0.0, 0.0, 0.3);
  const nav_msgs::Odometry t = s.nextTruth();
  EXPECT_NEAR(t.pose.pose.position.x, 1.5, kPoseTolerance);
  EXPECT_NEAR(t.pose.pose.position.y, -0.5, kPoseTolerance);
  EXPECT_NEAR(yawOf(t.pose.pose.orientation), 0.3, 1e-3);
  r.request.x = std::nan("");
  EXPECT_FALSE(s.call("/physics_node/reset_pose", r).response.success);
}

TEST_F(PhysicsNodeTest, AForceOnTheFloorsFrictionPushesTheRobotAside) {
  s.drive(0.0, 0.0, 0.0, 0.5);
  // A slippery patch under the robot, then a shove across the wheels.
  const nav_msgs::Odometry t0 = s.nextTruth();
  offset_diff_drive::AddFrictionPatch patch;
  patch.request.x_min = t0.pose.pose.position.x - 2;
  patch.request.x_max = t0.pose.pose.position.x + 2;
  patch.request.y_min = t0.pose.pose.position.y - 2;
  patch.request.y_max = t0.pose.pose.position.y + 2;
  patch.request.mu_rolling = 0.05;
  patch.request.mu_lateral = 0.05;
  ASSERT_TRUE(s.call("/physics_node/add_friction_patch", patch).response.success);
  s.drive(0.0, 0.0, 0.0, 0.2);
  {
    std::lock_guard<std::mutex> l(s.mutex);
    ASSERT_EQ(s.contacts.contacts.size(), 3u);
    EXPECT_DOUBLE_EQ(s.contacts.contacts[0].mu_lateral, 0.05);
  }
  offset_diff_drive::ApplyForce f;
  f.request.body = "platform";
  f.request.force.y = 400.0;  // [N], above the 0.05 x ~1300 N the patch holds
  f.request.duration = 0.3;
  ASSERT_TRUE(s.call("/physics_node/apply_force", f).response.success);
  s.drive(0.0, 0.0, 0.0, 1.5);
  const nav_msgs::Odometry t1 = s.nextTruth();
  const double moved = std::hypot(t1.pose.pose.position.x - t0.pose.pose.position.x,
                                  t1.pose.pose.position.y - t0.pose.pose.position.y);
  std::printf("a 400 N shove for 0.3 s on mu 0.05: moved %.3f m\n", moved);
  EXPECT_GT(moved, 0.05);
  f.request.body = "turret";
  EXPECT_FALSE(s.call("/physics_node/apply_force", f).response.success);
  f.request.body = "platform";
  f.request.duration = -1;
  EXPECT_FALSE(s.call("/physics_node/apply_force", f).response.success);
  patch.request.x_min = patch.request.x_max + 1;
  EXPECT_FALSE(s.call("/physics_node/add_friction_patch", patch).response.success);
  // Friction back for the tests after this one.
  patch.request.x_min = patch.request.x_max - 4;
  patch.request.mu_rolling = patch.request.mu_lateral = 0.8;
  ASSERT_TRUE(s.call("/physics_node/add_friction_patch", patch).response.success);
}

TEST_F(PhysicsNodeTest, DiagnosticsReportRealTimeAndTheProtocolsCounters) {
  s.drive(0.0, 0.0, 0.0, 2.5);  // a full diagnostics window
  const double rtf = std::atof(s.diag(linked("pacing/real-time factor")).c_str());
  std::printf("physics_node: real-time factor %.4f, lateness p99 %s us, step p99 %s us\n", rtf,
              s.diag(linked("pacing/lateness p99 [us]")).c_str(),
              s.diag(linked("pacing/step time p99 [us]")).c_str());
  // Never ahead of the wall clock; behind it only by steps skipped in a stall of this VM
  // (physics_node gives them up beyond max_lag rather than racing, and counts them).
  const long skipped = std::atol(s.diag(linked("pacing/steps skipped")).c_str());
  EXPECT_LT(rtf, 1.05);
  EXPECT_GT(rtf, skipped > 0 ? 0.8 : 0.95) << skipped << " steps skipped since the start";
  EXPECT_GT(std::atol(s.diag(linked("PLC protocol/accepted")).c_str()), 500);
  EXPECT_EQ(s.diag(linked("PLC protocol/bad_crc")), "0");
  EXPECT_EQ(s.diag(linked("model")), "running");
}

// The same cases as plc_emulator's (tests/test_bridge_link.cpp), against the stand-in alone.
TEST(PhysicsNodeAlone, AnswersValidFramesOnlyAndCountsTheRestByReason) {
  Stack& s = *g_stack;
  ASSERT_TRUE(odd::test::waitForPlc(g_alone_port, 20.0));
  odd::test::checkAnswersValidFramesOnly({g_alone_port, 0.0});
  ros::WallDuration(2.5).sleep();  // its next diagnostics
  for (const char* reason : {"short", "long", "bad_magic", "bad_version", "bad_length", "bad_crc",
                             "bad_value", "duplicate", "out_of_order", "old_session"}) {
    EXPECT_GE(std::atol(s.diag(alone(std::string("PLC protocol/") + reason)).c_str()), 1)
        << reason;
  }
  EXPECT_EQ(s.diag(alone("PLC protocol/foreign")), "0");
}

TEST(PhysicsNodeAlone, FollowsAndTimesOutAsThePlcDoes) {
  ASSERT_TRUE(odd::test::waitForPlc(g_alone_port, 20.0));
  odd::test::checkFollowsAndTimesOut({g_alone_port, kRateTolerance});
}

TEST(PhysicsNodeAlone, EnablesOnlyOnItsOwnSession) {
  odd::test::checkEnablesOnlyOnItsOwnSession({g_alone_port, kRateTolerance});
}

TEST(PhysicsNodeAlone, ABadParameterStopsTheNodeNamingIt) {
  auto run = [](std::vector<std::string> args) {
    odd::test::Process p(args, "/tmp/odd_bad_physics_node.log");
    const int code = p.wait(20.0);
    return std::make_pair(code, p.output());
  };
  const std::string params =
      "_params_file:=" + std::string(ODD_SOURCE_DIR) + "/config/params/moby.yaml";
  auto [code, out] = run({PHYSICS_NODE_BIN, "__name:=bad_physics", params,
                          "_contact_stiffness:=-1.0", "_port:=31699"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("contact_stiffness"), std::string::npos) << out;
  std::tie(code, out) = run({PHYSICS_NODE_BIN, "__name:=bad_physics2", "_port:=31699"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("params_file"), std::string::npos) << out;
  std::tie(code, out) = run({PHYSICS_NODE_BIN, "__name:=bad_physics3", params,
                             "_port:=" + std::to_string(g_alone_port)});  // taken
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("port"), std::string::npos) << out;
  std::tie(code, out) =
      run({PHYSICS_NODE_BIN, "__name:=bad_physics4", params, "_drop_fraction:=2.0"});
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("drop_fraction"), std::string::npos) << out;
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_physics_node");
  ros::NodeHandle pnh("~");
  pnh.param("linked_port", g_linked_port, 31601);
  pnh.param("alone_port", g_alone_port, 31611);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  Stack stack;
  g_stack = &stack;
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  return r;
}
