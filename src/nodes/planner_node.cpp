// planner_node: a 2D Nav Goal (move_base_simple/goal) or a reference path (path) and odometry in;
// a setpoint every 4 ms out to drive_node, the planned path (latched) and a status. The logic
// is odd::Planner (ROS-free, tested with gtest); this is glue.
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>

#include <cmath>
#include <cstdio>
#include <mutex>

#include "../common/clock.h"
#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/PlannerStatus.h"
#include "offset_diff_drive/Setpoint.h"
#include "offset_diff_drive/planner.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "ros_params.h"

namespace {

double monotonic() {
  return odd::clocks::monotonicNs() * 1e-9;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

class PlannerNode {
 public:
  PlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : node_(odd::nodes::loadParameters(pnh, odd::settings::plannerNodeSchema())),
        robot_(odd::nodes::robotParams(node_.params_file)),
        settings_(odd::settings::plannerSettings(node_, robot_)),
        planner_(robot_, settings_),
        odom_frame_(node_.odom_frame) {
    setpoint_pub_ = nh.advertise<offset_diff_drive::Setpoint>("setpoint", 10);
    path_pub_ = nh.advertise<nav_msgs::Path>("planned_path", 1, /*latch=*/true);
    status_pub_ = pnh.advertise<offset_diff_drive::PlannerStatus>("status", 10, /*latch=*/true);
    odom_sub_ = nh.subscribe("odom", 10, &PlannerNode::onOdom, this,
                             ros::TransportHints().tcpNoDelay());
    state_sub_ = nh.subscribe("chassis_state", 10, &PlannerNode::onChassisState, this);
    goal_sub_ = nh.subscribe("move_base_simple/goal", 1, &PlannerNode::onGoal, this);
    path_sub_ = nh.subscribe("path", 1, &PlannerNode::onPath, this);
    timer_ = nh.createTimer(ros::Duration(settings_.limits.dt), &PlannerNode::onTimer, this);
    status_timer_ = nh.createTimer(ros::Duration(0.5), [this](const ros::TimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      publishStatus();
    });
    publishStatus();
    ROS_INFO("planner_node: strategy %s, %s, v_max %.2f m/s, a_max %.2f m/s^2",
             odd::toString(settings_.strategy),
             settings_.drive == odd::Drive::kPull ? "pull" : "push", settings_.limits.v_max,
             settings_.limits.a_max);
  }

 private:
  // The configuration the strategies need: the pose from odom (its twist is in base_link) and
  // the platform joint phi from chassis_state, so that theta_c = theta_p - phi.
  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    q_.q[odd::kX] = m->pose.pose.position.x;
    q_.q[odd::kY] = m->pose.pose.position.y;
    q_.q[odd::kThetaP] = yawOf(m->pose.pose.orientation);
    v_ = odd::rotate(odd::Vec2(m->twist.twist.linear.x, m->twist.twist.linear.y),
                     q_.q[odd::kThetaP]);
    odom_t_ = monotonic();
    have_odom_ = true;
  }

  void onChassisState(const offset_diff_drive::ChassisState::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    q_.q[odd::kPhi] = m->phi;
    have_phi_ = true;
  }

  bool ready(const char* what) {
    if (have_odom_ && have_phi_ && monotonic() - odom_t_ <= settings_.odom_timeout) return true;
    ROS_WARN("planner_node: %s refused: no fresh odometry on 'odom' and 'chassis_state'", what);
    return false;
  }

  void onGoal(const geometry_msgs::PoseStamped::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!m->header.frame_id.empty() && m->header.frame_id != odom_frame_) {
      ROS_WARN("planner_node: goal refused: frame '%s' is not '%s'", m->header.frame_id.c_str(),
               odom_frame_.c_str());
      return;
    }
    if (!ready("goal")) return;
    const odd::Pose2 goal{m->pose.position.x, m->pose.position.y, yawOf(m->pose.orientation)};
    if (planner_.setGoal(monotonic(), q_, goal)) {
      ROS_INFO("planner_node: goal (%.2f, %.2f, %.0f deg): %s", goal[0], goal[1],
               odd::rad2deg(goal[2]), planner_.status().reason.c_str());
    } else {
      ROS_WARN("planner_node: goal refused: %s", planner_.status().reason.c_str());
    }
    publishStatus();
  }

  void onPath(const nav_msgs::Path::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!m->header.frame_id.empty() && m->header.frame_id != odom_frame_) {
      ROS_WARN("planner_node: path refused: frame '%s' is not '%s'", m->header.frame_id.c_str(),
               odom_frame_.c_str());
      return;
    }
    if (!ready("path")) return;
    std::vector<odd::Pose2> poses;
    for (const auto& p : m->poses) {
      poses.push_back({p.pose.position.x, p.pose.position.y, yawOf(p.pose.orientation)});
    }
    if (!planner_.setPath(monotonic(), q_, poses)) {
      ROS_WARN("planner_node: path refused: %s", planner_.status().reason.c_str());
    }
    publishStatus();
  }

  void onTimer(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto before = planner_.status().state;
    const odd::Setpoint sp = planner_.next(monotonic(), q_, odom_t_, v_);
    if (before == odd::PlannerStatus::State::kDriving || sp.v.norm() > 0 || sp.wp != 0) {
      offset_diff_drive::Setpoint m;
      m.header.stamp = ros::Time::now();
      m.header.frame_id = odom_frame_;
      m.x_dot = sp.v.x();
      m.y_dot = sp.v.y();
      m.theta_p_dot = sp.wp;
      m.omega = sp.omega;
      setpoint_pub_.publish(m);
    }
    if (planner_.status().state != before) {
      const auto& st = planner_.status();
      if (st.state == odd::PlannerStatus::State::kFailed) {
        ROS_WARN("planner_node: %s", st.reason.c_str());
      } else {
        ROS_INFO("planner_node: %s", st.reason.c_str());
      }
      publishStatus();
    }
    if (planner_.takePlanChanged()) publishPath();
  }

  void publishPath() {
    nav_msgs::Path path;
    path.header.stamp = ros::Time::now();
    path.header.frame_id = odom_frame_;
    for (const odd::Vec2& p : planner_.plannedPath()) {
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      ps.pose.position.x = p.x();
      ps.pose.position.y = p.y();
      ps.pose.orientation.w = 1.0;
      path.poses.push_back(ps);
    }
    path_pub_.publish(path);
  }

  void publishStatus() {
    const odd::PlannerStatus& st = planner_.status();
    offset_diff_drive::PlannerStatus m;
    m.header.stamp = ros::Time::now();
    m.state = static_cast<std::uint8_t>(st.state);
    m.reason = st.reason;
    m.strategy = odd::toString(settings_.strategy);
    m.distance_to_goal = st.distance_to_goal;
    m.path_error = st.path_error;
    m.yaw_error = st.yaw_error;
    m.replans = st.replans;
    status_pub_.publish(m);
  }

  odd::settings::PlannerNode node_;
  odd::RobotParams robot_;
  odd::PlannerSettings settings_;
  std::mutex mutex_;
  odd::Planner planner_;
  std::string odom_frame_;
  odd::Configuration q_;
  odd::Vec2 v_ = odd::Vec2::Zero();
  double odom_t_ = -1e9;
  bool have_odom_ = false, have_phi_ = false;
  ros::Publisher setpoint_pub_, path_pub_, status_pub_;
  ros::Subscriber odom_sub_, state_sub_, goal_sub_, path_sub_;
  ros::Timer timer_, status_timer_;
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  ros::init(argc, argv, "planner_node");
  ros::NodeHandle nh, pnh("~");
  int code = 0;
  const auto node = odd::nodes::makeNode<PlannerNode>("planner_node", nh, pnh, &code);
  if (!node) return code;
  ros::AsyncSpinner spinner(1);
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
