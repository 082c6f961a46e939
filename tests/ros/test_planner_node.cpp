// planner_node in the stack of sim.launch: a 2D Nav Goal (as RViz sends it) is driven to with
// the strategy of the .test file (planner_a.test, planner_b.test), arrival is reported, the
// robot is where the goal says by odometry, and the planned path is published; the robot is read
// from chassis_state alone.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "offset_diff_drive/PlannerStatus.h"
#include "ros/stack_probe.h"

namespace {

constexpr double kGoalTolerance = 0.1;  // [m] planner.yaml's xy_tolerance
constexpr double kYawTolerance = 0.1;   // [rad]

TEST(PlannerNode, DrivesToANavGoalAndReportsArrival) {
  ros::NodeHandle nh, pnh("~");
  std::string strategy;
  pnh.param<std::string>("strategy", strategy, "A");
  std::mutex m;
  offset_diff_drive::PlannerStatus status;
  nav_msgs::Odometry odom;
  size_t path_poses = 0;
  int odoms = 0;
  auto s1 = nh.subscribe<offset_diff_drive::PlannerStatus>(
      "planner_node/status", 10, [&](const offset_diff_drive::PlannerStatus::ConstPtr& s) {
        std::lock_guard<std::mutex> l(m);
        status = *s;
      });
  auto s2 = nh.subscribe<nav_msgs::Odometry>("odom", 10, [&](const nav_msgs::Odometry::ConstPtr& o) {
    std::lock_guard<std::mutex> l(m);
    odom = *o;
    ++odoms;
  });
  auto s3 = nh.subscribe<nav_msgs::Path>("planned_path", 1, [&](const nav_msgs::Path::ConstPtr& p) {
    std::lock_guard<std::mutex> l(m);
    path_poses = std::max(path_poses, p->poses.size());  // cleared again on arrival
  });
  std::string bridge;  // drive_node's view of the link, for a failure's message
  auto s4 = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& d) {
        std::lock_guard<std::mutex> l(m);
        for (const auto& st : d->status) {
          if (st.name == "drive_node: bridge") bridge = st.message;
        }
      });
  auto goal_pub = nh.advertise<geometry_msgs::PoseStamped>("move_base_simple/goal", 1, true);
  auto wait = [&](double seconds, const std::function<bool()>& pred) {
    return odd_test::waitFor(seconds, pred, &m);
  };
  ASSERT_TRUE(wait(30, [&] { return odoms > 50 && !status.strategy.empty(); }))
      << "no odometry or planner status";
  EXPECT_EQ(status.strategy, strategy);
  // The chassis starts at theta_c = 0: pulling is along -x. A goal ahead and to the side, with
  // the platform to be turned by 0.5 rad on the way.
  geometry_msgs::PoseStamped goal;
  goal.header.frame_id = "odom";
  goal.header.stamp = ros::Time::now();
  goal.pose.position.x = -2.5;
  goal.pose.position.y = 0.6;
  const double yaw = 0.5;
  goal.pose.orientation.z = std::sin(yaw / 2);
  goal.pose.orientation.w = std::cos(yaw / 2);
  goal_pub.publish(goal);
  ASSERT_TRUE(wait(5, [&] { return status.state == offset_diff_drive::PlannerStatus::DRIVING; }))
      << status.reason;
  const bool done =
      wait(60, [&] { return status.state != offset_diff_drive::PlannerStatus::DRIVING; });
  ros::WallDuration(0.3).sleep();
  std::lock_guard<std::mutex> l(m);
  EXPECT_TRUE(done) << "still driving after 60 s (" << status.reason << ") at odom ("
                    << odom.pose.pose.position.x << ", " << odom.pose.pose.position.y
                    << "); bridge: " << bridge;
  EXPECT_EQ(status.state, offset_diff_drive::PlannerStatus::ARRIVED) << status.reason;
  const double dx = odom.pose.pose.position.x - goal.pose.position.x;
  const double dy = odom.pose.pose.position.y - goal.pose.position.y;
  const auto& q = odom.pose.pose.orientation;
  const double theta = 2 * std::atan2(q.z, q.w);
  std::printf("strategy %s: arrived %.3f m from the goal, yaw %.3f rad off, %d replans: %s\n",
              strategy.c_str(), std::hypot(dx, dy), theta - yaw, status.replans,
              status.reason.c_str());
  EXPECT_LT(std::hypot(dx, dy), kGoalTolerance);
  EXPECT_LT(std::abs(std::remainder(theta - yaw, 2 * M_PI)), kYawTolerance);
  EXPECT_GT(path_poses, 10u);
}

// The nodes a topic's subscribers are, by the master (getSystemState).
std::vector<std::string> subscribersOf(const std::string& topic) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  std::vector<std::string> nodes;
  if (!ros::master::execute("getSystemState", args, result, payload, true)) return nodes;
  XmlRpc::XmlRpcValue& subscribed = payload[1];
  for (int i = 0; i < subscribed.size(); ++i) {
    if (static_cast<std::string>(subscribed[i][0]) != topic) continue;
    for (int j = 0; j < subscribed[i][1].size(); ++j) nodes.push_back(subscribed[i][1][j]);
  }
  return nodes;
}

// planner_node reads the robot from chassis_state alone (docs/ros.md, planner_node): odom as well
// would be one more link out of drive_node's 250 Hz loop.
TEST(PlannerNode, ReadsTheRobotFromChassisStateAlone) {
  ASSERT_TRUE(odd_test::waitFor(30, [] {
    const auto s = subscribersOf("/chassis_state");
    return std::find(s.begin(), s.end(), "/planner_node") != s.end();
  })) << "planner_node does not subscribe to chassis_state";
  const auto odom = subscribersOf("/odom");
  EXPECT_EQ(std::find(odom.begin(), odom.end(), "/planner_node"), odom.end())
      << "planner_node subscribes to odom";
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_planner_node");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
