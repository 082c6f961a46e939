// diff_drive_controller's own rostests (ros-controls/ros_controllers, diff_drive_controller/test)
// ported onto drive_node, as a user moving from it would judge the stack: forward, turn, the
// cmd_vel timeout, the velocity, acceleration and jerk limits (upstream's diffbot_limits.yaml in
// our names), odom tf on and off, a NaN command, two cmd_vel publishers, cmd_vel_out, the frames,
// open loop and the odometry's multipliers. Upstream's tolerances where they apply (1 cm, 2 cm/s,
// 0.03 rad). Each case starts its own drive_node with its parameters in front of the same
// plc_bridge and plc_emulator (tests/ros/diff_drive_port.test, in a private network namespace)
// and stops it; the bridge follows each new drive_node once the previous one is stale.
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_msgs/TFMessage.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "process.h"
#include "ros/stack_probe.h"

namespace {

using odd::test::Process;

// Upstream's tolerances (diff_drive_controller/test/test_common.h).
constexpr double EPS = 0.01;
constexpr double POSITION_TOLERANCE = 0.01;        // [m]
constexpr double VELOCITY_TOLERANCE = 0.02;        // [m/s]
constexpr double JERK_LINEAR_VELOCITY_TOLERANCE = 0.10;  // [m/s]
constexpr double ORIENTATION_TOLERANCE = 0.03;     // [rad]

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// One drive_node with its parameters: config/drive.yaml, then `overrides` (YAML), started as a
// user would (rosparam load, then the node); stopped by SIGINT when the object goes.
class DriveNode {
 public:
  explicit DriveNode(const std::string& overrides = "") {
    ros::param::del("/drive_node");
    const std::string file = "/tmp/odd_port_drive.yaml";
    std::string yaml = "params_file: " + std::string(ODD_SOURCE_DIR) +
                       "/config/params/moby.yaml\nstart_enabled: true\n" + overrides + "\n";
    std::ofstream(file) << yaml;
    const std::string load = "rosparam load " + std::string(ODD_SOURCE_DIR) +
                             "/config/drive.yaml /drive_node && rosparam load " + file +
                             " /drive_node";
    EXPECT_EQ(std::system(load.c_str()), 0);
    proc_ = std::make_unique<Process>(
        std::vector<std::string>{std::string(ODD_DEVEL_BIN) + "/drive_node", "__name:=drive_node"},
        "/tmp/odd_port_drive_node.log");
    odom_sub_ = nh_.subscribe("odom", 10, &DriveNode::onOdom, this);
    cmd_out_sub_ = nh_.subscribe("cmd_vel_out", 10, &DriveNode::onCmdOut, this);
    tf_sub_ = nh_.subscribe("tf", 100, &DriveNode::onTf, this);
    cmd_vel_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    up_ = odd_test::waitFor(20.0, [&] { return odom_count_ > 20 && cmd_vel_.getNumSubscribers() > 0; },
                            &mutex_);
    EXPECT_TRUE(up_) << "drive_node did not come up\n" << proc_->output();
    zero(1.0);  // upstream: zero everything before each test
  }
  ~DriveNode() {
    cmd_vel_.shutdown();
    proc_->signal(SIGINT, true);
    EXPECT_NE(proc_->wait(15.0), -1) << "drive_node did not stop";
    ros::WallDuration(0.3).sleep();  // past the bridge's command_timeout: the next one follows
  }
  bool up() const { return up_; }

  void publish(double vx, double wz, double seconds) { odd_test::publishTwist(cmd_vel_, vx, 0.0, wz, seconds); }
  void zero(double seconds) { publish(0.0, 0.0, seconds); }
  nav_msgs::Odometry odom() {
    std::lock_guard<std::mutex> l(mutex_);
    return odom_;
  }
  geometry_msgs::TwistStamped cmdOut(int* count) {
    std::lock_guard<std::mutex> l(mutex_);
    *count = cmd_out_count_;
    return cmd_out_;
  }
  /// Transforms odom -> base_link seen on /tf since `since`.
  int odomTfSince(const ros::Time& since) {
    std::lock_guard<std::mutex> l(mutex_);
    int n = 0;
    for (const ros::Time& t : odom_tf_) n += t >= since;
    return n;
  }
  std::string output() const { return proc_->output(); }
  ros::Publisher& cmdVel() { return cmd_vel_; }

 private:
  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    odom_ = *m;
    ++odom_count_;
  }
  void onCmdOut(const geometry_msgs::TwistStamped::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    cmd_out_ = *m;
    ++cmd_out_count_;
  }
  void onTf(const tf2_msgs::TFMessage::ConstPtr& m) {
    std::lock_guard<std::mutex> l(mutex_);
    for (const auto& t : m->transforms) {
      if (t.child_frame_id == "base_link" && t.header.frame_id == "odom") {
        odom_tf_.push_back(ros::Time::now());
      }
    }
  }

  ros::NodeHandle nh_;
  std::unique_ptr<Process> proc_;
  ros::Subscriber odom_sub_, cmd_out_sub_, tf_sub_;
  ros::Publisher cmd_vel_;
  std::mutex mutex_;
  nav_msgs::Odometry odom_;
  int odom_count_ = 0, cmd_out_count_ = 0;
  geometry_msgs::TwistStamped cmd_out_;
  std::vector<ros::Time> odom_tf_;
  bool up_ = false;
};

double distance(const nav_msgs::Odometry& a, const nav_msgs::Odometry& b) {
  return std::hypot(b.pose.pose.position.x - a.pose.pose.position.x,
                    b.pose.pose.position.y - a.pose.pose.position.y);
}

// testForward: 0.1 m/s for a while; the distance by odometry is speed x time, the heading stays.
TEST(DiffDrivePort, Forward) {
  DriveNode d;
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(0.1, 0.0, 4.0);
  const nav_msgs::Odometry new_odom = d.odom();
  const double elapsed = (new_odom.header.stamp - old_odom.header.stamp).toSec();
  // Minus the acceleration ramp: 20 rad/s^2 on wheels of 0.1 m is 2 m/s^2, 0.05 s to 0.1 m/s.
  const double expected = 0.1 * elapsed - 0.1 * 0.05 / 2;
  EXPECT_NEAR(distance(old_odom, new_odom), expected, POSITION_TOLERANCE);
  EXPECT_LT(std::abs(yawOf(new_odom.pose.pose.orientation) - yawOf(old_odom.pose.pose.orientation)), EPS);
  EXPECT_NEAR(new_odom.twist.twist.linear.x, 0.1, EPS);
  EXPECT_LT(std::abs(new_odom.twist.twist.linear.y), EPS);
  EXPECT_LT(std::abs(new_odom.twist.twist.angular.z), EPS);
}

// testTurn: angular.z = pi/10. Here the platform turns on its axis (the platform joint): the
// position stays, the yaw grows at the command.
TEST(DiffDrivePort, Turn) {
  DriveNode d;
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(0.0, M_PI / 10.0, 4.0);
  const nav_msgs::Odometry new_odom = d.odom();
  EXPECT_LT(distance(old_odom, new_odom), EPS);
  const double elapsed = (new_odom.header.stamp - old_odom.header.stamp).toSec();
  // The platform's ramp: 10 rad/s^2 to 0.314 rad/s takes 31 ms.
  const double expected = M_PI / 10.0 * elapsed - M_PI / 10.0 * 0.0314 / 2;
  EXPECT_NEAR(yawOf(new_odom.pose.pose.orientation) - yawOf(old_odom.pose.pose.orientation),
              expected, ORIENTATION_TOLERANCE);
  EXPECT_NEAR(new_odom.twist.twist.angular.z, M_PI / 10.0, EPS);
}

// testTimeout: after cmd_vel_timeout without a command the robot has stopped.
TEST(DiffDrivePort, Timeout) {
  DriveNode d("cmd_vel_timeout: 0.5");
  ASSERT_TRUE(d.up());
  d.publish(0.1, 0.0, 1.0);
  ros::WallDuration(0.5 + 0.3).sleep();  // the timeout, then the ramp down
  const nav_msgs::Odometry a = d.odom();
  EXPECT_LT(std::abs(a.twist.twist.linear.x), EPS);
  ros::WallDuration(0.5).sleep();
  EXPECT_LT(distance(a, d.odom()), 1e-3);
}

// Upstream's limits test, diffbot_limits.yaml in drive_node's names: linear x between -0.5 and
// 1.0 m/s, accelerations -0.5 / 1.0 m/s^2 (one bound both ways here: 1.0), jerk 5 m/s^3;
// angular z 2 rad/s, 2 rad/s^2, jerk 10 rad/s^3.
const char* kLimits =
    "body_forward_speed_max: 1.0\nbody_backward_speed_max: 0.5\nbody_accel_max: 1.0\n"
    "body_turn_rate_max: 2.0\nbody_angular_accel_max: 2.0\n";

TEST(DiffDrivePort, LinearJerkLimits) {
  DriveNode d(std::string(kLimits) + "body_jerk_max: 5.0\nbody_angular_jerk_max: 10.0");
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(10.0, 0.0, 0.5);
  const nav_msgs::Odometry new_odom = d.odom();
  // Upstream expects 0.37 m/s: the acceleration rises at 5 m/s^3 to 1 m/s^2 in 0.2 s (0.1 m/s),
  // then 0.3 s at 1 m/s^2, 0.4 m/s, less the odometry's lag.
  std::printf("jerk-limited speed after 0.5 s: %.3f m/s (upstream 0.37)\n",
              new_odom.twist.twist.linear.x);
  EXPECT_NEAR(new_odom.twist.twist.linear.x, 0.37, JERK_LINEAR_VELOCITY_TOLERANCE);
  EXPECT_LT(std::abs(new_odom.twist.twist.angular.z - old_odom.twist.twist.angular.z), EPS);
  d.zero(1.5);
}

TEST(DiffDrivePort, LinearAccelerationAndVelocityLimits) {
  DriveNode d(kLimits);
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(10.0, 0.0, 0.5);
  nav_msgs::Odometry new_odom = d.odom();
  // 1.0 m/s^2 x 0.5 s
  EXPECT_LT(std::abs(new_odom.twist.twist.linear.x - old_odom.twist.twist.linear.x),
            0.5 + VELOCITY_TOLERANCE);
  EXPECT_GT(new_odom.twist.twist.linear.x, 0.4);
  d.publish(10.0, 0.0, 2.0);
  new_odom = d.odom();
  EXPECT_NEAR(new_odom.twist.twist.linear.x, 1.0, VELOCITY_TOLERANCE);  // the limit
  d.zero(2.0);
  d.publish(-10.0, 0.0, 2.0);
  EXPECT_NEAR(d.odom().twist.twist.linear.x, -0.5, VELOCITY_TOLERANCE);  // backwards: 0.5
  d.zero(1.5);
}

TEST(DiffDrivePort, AngularAccelerationAndVelocityLimits) {
  DriveNode d(kLimits);
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(0.0, 10.0, 0.5);
  nav_msgs::Odometry new_odom = d.odom();
  // 2.0 rad/s^2 x 0.5 s
  EXPECT_LT(std::abs(new_odom.twist.twist.angular.z - old_odom.twist.twist.angular.z),
            1.0 + VELOCITY_TOLERANCE);
  EXPECT_GT(new_odom.twist.twist.angular.z, 0.8);
  EXPECT_LT(std::abs(new_odom.twist.twist.linear.x), EPS);
  d.publish(0.0, 10.0, 1.5);
  EXPECT_NEAR(d.odom().twist.twist.angular.z, 2.0, VELOCITY_TOLERANCE);
  d.zero(1.5);
}

// testOdomTf / enable_odom_tf false: the transform comes exactly when asked for.
TEST(DiffDrivePort, OdomTfOnAndOff) {
  {
    DriveNode d("enable_odom_tf: false");
    ASSERT_TRUE(d.up());
    const ros::Time since = ros::Time::now();
    ros::WallDuration(1.0).sleep();
    EXPECT_EQ(d.odomTfSince(since), 0);
  }
  DriveNode d;
  ASSERT_TRUE(d.up());
  const ros::Time since = ros::Time::now();
  ros::WallDuration(1.0).sleep();
  EXPECT_GT(d.odomTfSince(since), 40);  // at publish_rate, 50 Hz
}

// testNaN: a NaN command is dropped; the odometry stays finite and the robot where it was.
TEST(DiffDrivePort, NaN) {
  DriveNode d;
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
            1.0);
  const nav_msgs::Odometry new_odom = d.odom();
  EXPECT_TRUE(std::isfinite(new_odom.pose.pose.position.x));
  EXPECT_TRUE(std::isfinite(new_odom.twist.twist.linear.x));
  EXPECT_LT(distance(old_odom, new_odom), POSITION_TOLERANCE);
  EXPECT_NE(d.output().find("dropped a non-finite cmd_vel"), std::string::npos) << d.output();
}

// breakWithMultiplePublishers: with allow_multiple_cmd_vel_publishers false, upstream's two
// publishers (1.0 and 2.0 m/s) leave the robot within 1 cm for a second.
TEST(DiffDrivePort, BreakWithMultiplePublishers) {
  DriveNode d("allow_multiple_cmd_vel_publishers: false");
  ASSERT_TRUE(d.up());
  Process other({"rostopic", "pub", "-r", "50", "/cmd_vel", "geometry_msgs/Twist",
                 "{linear: {x: 2.0}}"},
                "/tmp/odd_port_other_publisher.log");
  // rostopic takes a second or more to start: wait until its messages come.
  std::atomic<bool> heard{false};
  ros::NodeHandle nh;
  ros::Subscriber listen = nh.subscribe<geometry_msgs::Twist>(
      "cmd_vel", 10, [&](const geometry_msgs::Twist::ConstPtr& m) { heard = heard || m->linear.x == 2.0; });
  ASSERT_TRUE(odd_test::waitFor(20.0, [&] { return heard.load(); })) << "rostopic never published";
  ros::WallDuration(0.2).sleep();
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(1.0, 0.0, 1.0);
  const nav_msgs::Odometry new_odom = d.odom();
  EXPECT_NEAR(distance(old_odom, new_odom), 0.0, POSITION_TOLERANCE);
  EXPECT_NE(d.output().find("publish cmd_vel (allow_multiple_cmd_vel_publishers is false)"),
            std::string::npos)
      << d.output();
  other.signal(SIGINT, true);
  other.wait(10.0);
}

// testCmdVelOut: with publish_cmd the limited command comes out on cmd_vel_out, in base_link;
// without it the topic stays silent.
TEST(DiffDrivePort, CmdVelOut) {
  {
    DriveNode d(std::string(kLimits) + "publish_cmd: true");
    ASSERT_TRUE(d.up());
    d.publish(10.0, 0.0, 2.0);
    int n = 0;
    const geometry_msgs::TwistStamped out = d.cmdOut(&n);
    EXPECT_GT(n, 100);
    EXPECT_EQ(out.header.frame_id, "base_link");
    EXPECT_NEAR(out.twist.linear.x, 1.0, 1e-6);  // the limited command, not the 10 asked
    d.zero(1.5);
  }
  DriveNode d;
  ASSERT_TRUE(d.up());
  d.publish(0.1, 0.0, 0.5);
  int n = 0;
  d.cmdOut(&n);
  EXPECT_EQ(n, 0);
}

// testOdomFrame: the frames are the parameters'.
TEST(DiffDrivePort, OdomFrames) {
  DriveNode d("odom_frame: new_odom\nbase_frame: new_base_link");
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry o = d.odom();
  EXPECT_EQ(o.header.frame_id, "new_odom");
  EXPECT_EQ(o.child_frame_id, "new_base_link");
}

// open_loop: the odometry integrates the command, so it reads the commanded distance.
TEST(DiffDrivePort, OpenLoop) {
  DriveNode d("open_loop: true");
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(0.1, 0.0, 3.0);
  const nav_msgs::Odometry new_odom = d.odom();
  const double elapsed = (new_odom.header.stamp - old_odom.header.stamp).toSec();
  EXPECT_NEAR(distance(old_odom, new_odom), 0.1 * elapsed - 0.1 * 0.05 / 2, POSITION_TOLERANCE);
  EXPECT_NEAR(new_odom.twist.twist.linear.x, 0.1, EPS);
}

// diffbot_multipliers.yaml: the odometry's wheel radius 1.1 times the set's reads 1.1 times the
// distance the (uncalibrated) robot went; the command itself is not scaled.
TEST(DiffDrivePort, WheelRadiusMultiplier) {
  DriveNode d("wheel_radius_multiplier: 1.1");
  ASSERT_TRUE(d.up());
  const nav_msgs::Odometry old_odom = d.odom();
  d.publish(0.1, 0.0, 3.0);
  const nav_msgs::Odometry new_odom = d.odom();
  const double elapsed = (new_odom.header.stamp - old_odom.header.stamp).toSec();
  EXPECT_NEAR(distance(old_odom, new_odom), 1.1 * (0.1 * elapsed - 0.1 * 0.05 / 2),
              POSITION_TOLERANCE);
  EXPECT_NEAR(new_odom.twist.twist.linear.x, 0.11, EPS);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_diff_drive_port");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  return r;
}
