// planner_node as a move_base user drives it, through sim.launch with physics_node (the robot in
// ODE): actionlib's SimpleActionClient on 'move_base' (move_base_msgs/MoveBaseAction), as
// task-level code uses move_base. Eight goals on a 2 m ring around the robot, each from a reset
// pose, reached in pull; a goal in 'map' (a static map -> odom); a cancel that brakes; a new
// goal and a 2D Nav Goal preempting the action; an unknown frame aborting with the reason; a
// refused path preempting the action, saying why; feedback at its rate; a three-pose path ending
// within the tolerance; a global planner's plan (positions only) driven; a goal with a zero
// quaternion aborted, as move_base does.
#include <actionlib/client/simple_action_client.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Empty.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <vector>

#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/PlannerStatus.h"
#include "offset_diff_drive/ResetPose.h"
#include "ros/stack_probe.h"

namespace {

using Client = actionlib::SimpleActionClient<move_base_msgs::MoveBaseAction>;
using GoalState = actionlib::SimpleClientGoalState;
using offset_diff_drive::ChassisState;
using offset_diff_drive::PlannerStatus;

constexpr double kXyTolerance = 0.1;   // [m] config/planner.yaml
constexpr double kYawTolerance = 0.1;  // [rad]
constexpr double kMoving = 0.02;       // [m/s] slower is not counted as motion
constexpr double kFeedbackRate = 10;   // [Hz] config/planner.yaml

geometry_msgs::Quaternion yaw(double a) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(a / 2);
  q.w = std::cos(a / 2);
  return q;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

move_base_msgs::MoveBaseGoal goalAt(double x, double y, double theta, const char* frame) {
  move_base_msgs::MoveBaseGoal g;
  g.target_pose.header.frame_id = frame;
  g.target_pose.header.stamp = ros::Time::now();
  g.target_pose.pose.position.x = x;
  g.target_pose.pose.position.y = y;
  g.target_pose.pose.orientation = yaw(theta);
  return g;
}

geometry_msgs::Pose poseAt(double x, double y, const geometry_msgs::Quaternion& q) {
  geometry_msgs::Pose p;
  p.position.x = x;
  p.position.y = y;
  p.orientation = q;
  return p;
}

// What the test watches: the odometry, chassis_state (the measured region, gamma_err) and the
// planner's status, and what a motion since mark() looked like.
class Stack : public ::testing::Test {
 protected:
  void SetUp() override {
    odom_sub_ = nh_.subscribe<nav_msgs::Odometry>("odom", 50, [this](const auto& m) {
      std::lock_guard<std::mutex> l(m_);
      odom_ = *m;
      ++odoms_;
    });
    state_sub_ = nh_.subscribe<ChassisState>("chassis_state", 50, [this](const auto& m) {
      std::lock_guard<std::mutex> l(m_);
      if (m->speed_measured > kMoving) {
        ++moving_;
        pulling_ += m->region_measured == ChassisState::REGION_PULL;
        if (m->compensation == ChassisState::COMPENSATION_APPLIED) {
          gamma_err_max_ = std::max(gamma_err_max_, std::abs(m->gamma_err));
        }
      }
    });
    status_sub_ = nh_.subscribe<PlannerStatus>("planner_node/status", 10, [this](const auto& m) {
      std::lock_guard<std::mutex> l(m_);
      status_ = *m;
    });
    ASSERT_TRUE(wait(30, [&] { return odoms_ > 20 && !status_.strategy.empty(); }))
        << "no odometry or planner status";
    ASSERT_TRUE(client_.waitForServer(ros::Duration(20))) << "no move_base action server";
  }

  bool wait(double seconds, const std::function<bool()>& pred) {
    return odd_test::waitFor(seconds, pred, &m_);
  }
  double speed() {
    std::lock_guard<std::mutex> l(m_);
    return std::hypot(odom_.twist.twist.linear.x, odom_.twist.twist.linear.y);
  }
  nav_msgs::Odometry odom() {
    std::lock_guard<std::mutex> l(m_);
    return odom_;
  }
  void mark() {
    std::lock_guard<std::mutex> l(m_);
    moving_ = pulling_ = 0;
    gamma_err_max_ = 0;
  }
  double pullFraction() {
    std::lock_guard<std::mutex> l(m_);
    return moving_ ? static_cast<double>(pulling_) / moving_ : 1.0;
  }

  // The robot at rest at the origin with its chassis along +x (pulling is along -x), the
  // odometry there too: physics_node's reset_pose, then drive_node's reset_odometry.
  void resetPose() {
    ASSERT_TRUE(wait(10, [&] {
      return std::hypot(odom_.twist.twist.linear.x, odom_.twist.twist.linear.y) < 0.005;
    })) << "the robot does not come to rest";
    offset_diff_drive::ResetPose r;
    r.request.beta = -M_PI / 2;
    ASSERT_TRUE(ros::service::call("/physics_node/reset_pose", r)) << "reset_pose";
    ASSERT_TRUE(r.response.success) << r.response.message;
    ros::WallDuration(0.5).sleep();
    std_srvs::Empty o;
    ASSERT_TRUE(ros::service::call("/drive_node/reset_odometry", o)) << "reset_odometry";
    ASSERT_TRUE(wait(5, [&] {
      return std::hypot(odom_.pose.pose.position.x, odom_.pose.pose.position.y) < 1e-3 &&
             std::abs(yawOf(odom_.pose.pose.orientation)) < 1e-3;
    })) << "the odometry is not at the origin";
  }

  // Sends a path in odom and expects it driven to its last pose within the tolerance, in pull.
  void drivePath(const std::vector<geometry_msgs::Pose>& poses, double seconds) {
    ros::Publisher path_pub = nh_.advertise<nav_msgs::Path>("path", 1, true);
    ASSERT_TRUE(wait(5, [&] { return path_pub.getNumSubscribers() > 0; }));
    nav_msgs::Path path;
    path.header.frame_id = "odom";
    path.header.stamp = ros::Time::now();
    for (const geometry_msgs::Pose& pose : poses) {
      geometry_msgs::PoseStamped p;
      p.header = path.header;
      p.pose = pose;
      path.poses.push_back(p);
    }
    mark();
    path_pub.publish(path);
    ASSERT_TRUE(wait(5, [&] { return status_.state == PlannerStatus::DRIVING; })) << status_.reason;
    ASSERT_TRUE(wait(seconds, [&] { return status_.state != PlannerStatus::DRIVING; }));
    EXPECT_EQ(status_.state, PlannerStatus::ARRIVED) << status_.reason;
    const nav_msgs::Odometry o = odom();
    EXPECT_LT(std::hypot(o.pose.pose.position.x - poses.back().position.x,
                         o.pose.pose.position.y - poses.back().position.y),
              kXyTolerance);
    EXPECT_GE(pullFraction(), 0.9);
  }

  ros::NodeHandle nh_;
  Client client_{"move_base", true};
  std::mutex m_;
  nav_msgs::Odometry odom_;
  int odoms_ = 0;
  int moving_ = 0, pulling_ = 0;
  double gamma_err_max_ = 0;
  PlannerStatus status_;
  ros::Subscriber odom_sub_, state_sub_, status_sub_;
};

TEST_F(Stack, EveryGoalOnARingIsReachedInPull) {
  std::vector<std::string> lines;
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("bearing " + std::to_string(45 * k) + " deg");
    resetPose();
    mark();
    const double bearing = 45.0 * k * M_PI / 180.0;
    const double gx = 2 * std::cos(bearing), gy = 2 * std::sin(bearing);
    const ros::WallTime t0 = ros::WallTime::now();
    client_.sendGoal(goalAt(gx, gy, bearing, "odom"));
    ASSERT_TRUE(client_.waitForResult(ros::Duration(60))) << "no result in 60 s";
    const double seconds = (ros::WallTime::now() - t0).toSec();
    EXPECT_EQ(client_.getState(), GoalState::SUCCEEDED) << client_.getState().getText();
    ros::WallDuration(0.2).sleep();
    const nav_msgs::Odometry o = odom();
    const double off = std::hypot(o.pose.pose.position.x - gx, o.pose.pose.position.y - gy);
    const double yaw_off = std::remainder(yawOf(o.pose.pose.orientation) - bearing, 2 * M_PI);
    EXPECT_LT(off, kXyTolerance);
    EXPECT_LT(std::abs(yaw_off), kYawTolerance);
    EXPECT_GE(pullFraction(), 0.9);
    char line[200];
    std::snprintf(line, sizeof line,
                  "goal at %3d deg: %5.1f s, %5.1f %% of the motion in pull, |gamma_err| <= "
                  "%4.1f deg, %.3f m and %.3f rad off",
                  45 * k, seconds, 100 * pullFraction(), gamma_err_max_ * 180 / M_PI, off,
                  yaw_off);
    lines.push_back(line);
  }
  for (const std::string& l : lines) std::printf("  %s\n", l.c_str());
}

TEST_F(Stack, AGoalInMapIsTurnedIntoOdom) {
  resetPose();
  // map -> odom: 1 m along x, 0.5 m along y, turned by 0.3 rad.
  tf2_ros::StaticTransformBroadcaster broadcaster;
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = "map";
  t.child_frame_id = "odom";
  t.transform.translation.x = 1.0;
  t.transform.translation.y = 0.5;
  t.transform.rotation = yaw(0.3);
  broadcaster.sendTransform(t);
  ros::WallDuration(0.5).sleep();
  // The goal (-0.5, 0.2) in map is R(-0.3) ((-0.5, 0.2) - (1, 0.5)) in odom.
  const double mx = -0.5 - 1.0, my = 0.2 - 0.5;
  const double ox = std::cos(0.3) * mx + std::sin(0.3) * my;
  const double oy = -std::sin(0.3) * mx + std::cos(0.3) * my;
  client_.sendGoal(goalAt(-0.5, 0.2, 0.3 + 0.2, "map"));
  ASSERT_TRUE(client_.waitForResult(ros::Duration(60)));
  EXPECT_EQ(client_.getState(), GoalState::SUCCEEDED) << client_.getState().getText();
  ros::WallDuration(0.2).sleep();
  const nav_msgs::Odometry o = odom();
  EXPECT_LT(std::hypot(o.pose.pose.position.x - ox, o.pose.pose.position.y - oy), kXyTolerance);
  EXPECT_LT(std::abs(std::remainder(yawOf(o.pose.pose.orientation) - 0.2, 2 * M_PI)),
            kYawTolerance);
}

TEST_F(Stack, AnUnknownFrameAbortsWithTheReason) {
  client_.sendGoal(goalAt(1, 0, 0, "nowhere"));
  ASSERT_TRUE(client_.waitForResult(ros::Duration(10)));
  EXPECT_EQ(client_.getState(), GoalState::ABORTED);
  // In words a new user can act on (it was tf's own: '"nowhere" passed to lookupTransform
  // argument source_frame does not exist'), in the action's text and the status alike.
  EXPECT_NE(client_.getState().getText().find("goal refused: tf has no frame 'nowhere' (it has "),
            std::string::npos)
      << client_.getState().getText();
  EXPECT_NE(client_.getState().getText().find("(it has 'base_link'"), std::string::npos)
      << client_.getState().getText();
  ASSERT_TRUE(wait(2, [&] { return status_.state == PlannerStatus::FAILED; })) << status_.reason;
  EXPECT_NE(status_.reason.find("nowhere"), std::string::npos) << status_.reason;
}

// A path refused while an action goal is driven stops it: PREEMPTED, saying the path was
// refused and why (it said only "preempted by a path"), and the status carries nothing of the
// goal (its distance_to_goal and replans were the goal's).
TEST_F(Stack, ARefusedPathPreemptsTheActionSayingWhy) {
  client_.sendGoal(goalAt(-2, 0, 0, "odom"));
  ASSERT_TRUE(wait(5, [&] { return status_.state == PlannerStatus::DRIVING; })) << status_.reason;
  ASSERT_TRUE(wait(5, [&] { return status_.distance_to_goal > 0.1 && status_.replans > 0; }));
  ros::Publisher path_pub = nh_.advertise<nav_msgs::Path>("path", 1, true);
  ASSERT_TRUE(wait(5, [&] { return path_pub.getNumSubscribers() > 0; }));
  nav_msgs::Path path;  // 3 m along x, the second pose facing back
  path.header.frame_id = "odom";
  for (const double x : {0.0, 3.0}) {
    geometry_msgs::PoseStamped p;
    p.pose.position.x = x;
    p.pose.orientation.z = x > 0 ? 1.0 : 0.0;
    p.pose.orientation.w = x > 0 ? 0.0 : 1.0;
    path.poses.push_back(p);
  }
  path_pub.publish(path);
  ASSERT_TRUE(client_.waitForResult(ros::Duration(5)));
  EXPECT_EQ(client_.getState(), GoalState::PREEMPTED);
  const std::string text = client_.getState().getText();
  EXPECT_NE(text.find("preempted by a path on 'path', path refused: no biarc joins pose 0"),
            std::string::npos)
      << text;
  ASSERT_TRUE(wait(2, [&] { return status_.state == PlannerStatus::FAILED; })) << status_.reason;
  EXPECT_EQ(status_.reason.rfind("path refused: ", 0), 0u) << status_.reason;
  EXPECT_EQ(status_.distance_to_goal, 0.0);
  EXPECT_EQ(status_.replans, 0);
}

TEST_F(Stack, CancelBrakesToAStopAndFeedbackComesAtItsRate) {
  resetPose();
  int feedbacks = 0;
  std::mutex fm;
  client_.sendGoal(goalAt(-5, 0, 0, "odom"), Client::SimpleDoneCallback(),
                   Client::SimpleActiveCallback(),
                   [&](const move_base_msgs::MoveBaseFeedbackConstPtr& f) {
                     std::lock_guard<std::mutex> l(fm);
                     ++feedbacks;
                     EXPECT_EQ(f->base_position.header.frame_id, "odom");
                   });
  ASSERT_TRUE(wait(10, [&] {
    return std::hypot(odom_.twist.twist.linear.x, odom_.twist.twist.linear.y) > 0.2;
  })) << "not cruising";
  // Feedback over 2 s, counted (not timed one by one: the VM is noisy).
  int before;
  {
    std::lock_guard<std::mutex> l(fm);
    before = feedbacks;
  }
  ros::WallDuration(2.0).sleep();
  int counted;
  {
    std::lock_guard<std::mutex> l(fm);
    counted = feedbacks - before;
  }
  EXPECT_GE(counted, 0.6 * 2 * kFeedbackRate);
  EXPECT_LE(counted, 1.4 * 2 * kFeedbackRate);
  const double cruising = speed();
  client_.cancelGoal();
  ASSERT_TRUE(client_.waitForResult(ros::Duration(5)));
  EXPECT_EQ(client_.getState(), GoalState::PREEMPTED);
  EXPECT_NE(client_.getState().getText().find("cancelled"), std::string::npos)
      << client_.getState().getText();
  // Braking, not coasting on: at rest within a second or two, and stays there.
  EXPECT_TRUE(wait(3, [&] {
    return std::hypot(odom_.twist.twist.linear.x, odom_.twist.twist.linear.y) < 0.01;
  })) << "still at " << speed() << " m/s (cruising at " << cruising << ")";
  ros::WallDuration(1.0).sleep();
  EXPECT_LT(speed(), 0.01);
  EXPECT_EQ(status_.state, PlannerStatus::CANCELLED);
}

TEST_F(Stack, ANewGoalAndANavGoalPreemptTheActionAndCancelStopsThem) {
  resetPose();
  client_.sendGoal(goalAt(-4, 0, 0, "odom"));
  ASSERT_TRUE(wait(5, [&] { return status_.state == PlannerStatus::DRIVING; }));
  // A second action client's goal preempts the first.
  Client other("move_base", true);
  ASSERT_TRUE(other.waitForServer(ros::Duration(5)));
  other.sendGoal(goalAt(-3, -1, 0, "odom"));
  ASSERT_TRUE(client_.waitForResult(ros::Duration(5)));
  EXPECT_EQ(client_.getState(), GoalState::PREEMPTED);
  // A 2D Nav Goal (RViz's move_base_simple/goal) preempts the action goal, as in move_base.
  ros::Publisher nav = nh_.advertise<geometry_msgs::PoseStamped>("move_base_simple/goal", 1, true);
  ASSERT_TRUE(wait(5, [&] { return nav.getNumSubscribers() > 0; }));
  geometry_msgs::PoseStamped g = goalAt(-3, 1, 0, "odom").target_pose;
  nav.publish(g);
  ASSERT_TRUE(other.waitForResult(ros::Duration(5)));
  EXPECT_EQ(other.getState(), GoalState::PREEMPTED);
  ASSERT_TRUE(wait(5, [&] { return status_.state == PlannerStatus::DRIVING; }));
  // ~cancel, a plain topic for RViz users, stops it.
  ros::Publisher cancel = nh_.advertise<std_msgs::Empty>("planner_node/cancel", 1, true);
  ASSERT_TRUE(wait(5, [&] { return cancel.getNumSubscribers() > 0; }));
  cancel.publish(std_msgs::Empty());
  ASSERT_TRUE(wait(5, [&] { return status_.state == PlannerStatus::CANCELLED; })) << status_.reason;
  EXPECT_TRUE(wait(3, [&] {
    return std::hypot(odom_.twist.twist.linear.x, odom_.twist.twist.linear.y) < 0.01;
  }));
}

TEST_F(Stack, AThreePosePathEndsWithinTheTolerance) {
  resetPose();
  // Along the pull direction.
  drivePath({poseAt(0, 0, yaw(M_PI)), poseAt(-1, 0, yaw(M_PI)), poseAt(-2, 0, yaw(M_PI))}, 40);
}

// A global planner's plan as navfn and global_planner leave it: a point every 5 cm with the
// identity orientation, the goal's pose last (2.5 cm on, facing elsewhere). It runs across the
// robot's drive direction (north; pulling is along -x), which every such plan not running along
// +x was refused for ("no G1 connection").
TEST_F(Stack, AGlobalPlannersPlanWithoutTangentsIsDriven) {
  resetPose();
  std::vector<geometry_msgs::Pose> plan;
  for (int k = 0; k <= 80; ++k) plan.push_back(poseAt(0, 0.05 * k, yaw(0)));
  plan.push_back(poseAt(0.02, 4.015, yaw(2.0)));
  drivePath(plan, 60);
}

// As move_base, a goal whose orientation is no heading (a zero quaternion, a message's default)
// is aborted, with the reason.
TEST_F(Stack, AGoalWithAZeroQuaternionAbortsWithTheReason) {
  move_base_msgs::MoveBaseGoal g = goalAt(1, 0, 0, "odom");
  g.target_pose.pose.orientation = geometry_msgs::Quaternion();
  client_.sendGoal(g);
  ASSERT_TRUE(client_.waitForResult(ros::Duration(10)));
  EXPECT_EQ(client_.getState(), GoalState::ABORTED);
  EXPECT_NE(client_.getState().getText().find("zero quaternion"), std::string::npos)
      << client_.getState().getText();
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "test_move_base");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  return RUN_ALL_TESTS();
}
