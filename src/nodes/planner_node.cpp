// planner_node: goals (the move_base action, RViz's 2D Nav Goal on move_base_simple/goal) or a
// reference path (path), in any frame tf turns into odom, and the odometry (drive_node's
// chassis_state) in; a setpoint every 4 ms out to drive_node, the planned path (latched) and a
// status. As in move_base, a goal on move_base_simple/goal goes through the action server, so it
// preempts an action goal and move_base/cancel stops it; ~cancel (std_msgs/Empty) stops whatever
// is driven. The logic is odd::Planner (ROS-free, tested with gtest); this is glue.
#include <actionlib/client/simple_action_client.h>
#include <actionlib/server/simple_action_server.h>
#include <geometry_msgs/PoseStamped.h>
#include <move_base_msgs/MoveBaseAction.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "../common/clock.h"
#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/PlannerStatus.h"
#include "offset_diff_drive/Setpoint.h"
#include "offset_diff_drive/planner.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "ros_params.h"

namespace {

using MoveBase = move_base_msgs::MoveBaseAction;
using State = odd::PlannerStatus::State;

double monotonic() {
  return odd::common::monotonicNs() * 1e-9;
}

odd::PlanarHeading headingOf(const geometry_msgs::Quaternion& q) {
  return odd::planarHeading(q.x, q.y, q.z, q.w);
}

// A goal's or a path pose's position in odom_frame, and its heading: judged on the orientation
// as sent (move_base's checks; the identity a global planner leaves), its yaw in odom_frame.
struct PoseInOdom {
  odd::Vec2 position;
  odd::PlanarHeading heading;
};

class PlannerNode {
 public:
  PlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : node_(odd::nodes::loadParameters(pnh, odd::settings::plannerNodeSchema())),
        robot_(odd::nodes::robotParams(node_.params_file)),
        settings_(odd::settings::plannerSettings(node_, robot_)),
        planner_(robot_, settings_),
        odom_frame_(node_.odom_frame),
        tf_listener_(tf_buffer_),
        server_(nh, "move_base", false),
        self_(nh, "move_base", false) {
    setpoint_pub_ = nh.advertise<offset_diff_drive::Setpoint>("setpoint", 10);
    path_pub_ = nh.advertise<nav_msgs::Path>("planned_path", 1, /*latch=*/true);
    status_pub_ = pnh.advertise<offset_diff_drive::PlannerStatus>("status", 10, /*latch=*/true);
    // The robot's state from drive_node's chassis_state alone: its pose, platform joint and
    // velocity from one period's odometry (odom would be a second link at publish_rate, its pose
    // arriving in a message apart from the joint read here).
    state_sub_ = nh.subscribe("chassis_state", 10, &PlannerNode::onChassisState, this,
                              ros::TransportHints().tcpNoDelay());
    goal_sub_ = nh.subscribe("move_base_simple/goal", 1, &PlannerNode::onSimpleGoal, this);
    path_sub_ = nh.subscribe("path", 1, &PlannerNode::onPath, this);
    cancel_sub_ = pnh.subscribe("cancel", 1, &PlannerNode::onCancel, this);
    server_.registerGoalCallback([this] { onActionGoal(); });
    server_.registerPreemptCallback([this] { onActionPreempt(); });
    server_.start();
    timer_ = nh.createTimer(ros::Duration(settings_.limits.dt), &PlannerNode::onTimer, this);
    status_timer_ = nh.createTimer(ros::Duration(0.5), [this](const ros::TimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      publishStatus();
    });
    feedback_timer_ = nh.createTimer(ros::Duration(1.0 / node_.feedback_rate),
                                     &PlannerNode::onFeedbackTimer, this);
    publishStatus();
    publishPath();
    ROS_INFO(
        "planner_node: strategy %s, %s, v_max %.2f m/s, a_max %.2f m/s^2, arcs of radius "
        ">= %.2f m (gamma_goal within %.0f deg); goals on move_base (action) and "
        "move_base_simple/goal, paths on path (nav_msgs/Path), in any frame tf turns into "
        "'%s'",
        odd::toString(settings_.strategy), odd::toString(settings_.drive), settings_.limits.v_max,
        settings_.limits.a_max, settings_.minRadius(robot_.d1),
        odd::rad2deg(settings_.gamma_offset_max), odom_frame_.c_str());
  }

 private:
  // The configuration the strategies need (the pose in odom and the platform joint phi, so that
  // theta_c = theta_p - phi) and the velocity in odom, all from one period's odometry.
  void onChassisState(const offset_diff_drive::ChassisState::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    q_.q[odd::kX] = m->position.x;
    q_.q[odd::kY] = m->position.y;
    q_.q[odd::kThetaP] = m->theta_p;
    q_.q[odd::kPhi] = m->phi;
    v_ = odd::Vec2(m->measured.linear.x, m->measured.linear.y);
    odom_t_ = monotonic();
    have_odom_ = true;
    // The payload the drive assumes (~set_payload): the next plan is timed with it.
    try {
      if (planner_.followPayload(m->payload_mass, m->payload.x, m->payload.y, m->payload.z)) {
        ROS_INFO(
            "planner_node: payload %.3g kg at (%.3g, %.3g) m, %.3g m high, from "
            "chassis_state: the next plan is %s",
            m->payload_mass, m->payload.x, m->payload.y, m->payload.z,
            settings_.dynamics.enabled ? "timed with it (dynamic_limits)"
                                       : "not affected (dynamic_limits is off)");
      }
    } catch (const odd::config::Error& e) {
      ROS_WARN_THROTTLE(10.0, "planner_node: chassis_state's payload ignored: %s", e.what());
    }
  }

  // Why a goal cannot start now, or nothing.
  std::optional<std::string> notReady() const {
    if (!have_odom_) return "no odometry yet on 'chassis_state'";
    if (monotonic() - odom_t_ > settings_.odom_timeout) {
      return "the odometry on 'chassis_state' is stale";
    }
    return std::nullopt;
  }

  // A pose in odom_frame, or why not: a goal in another frame is turned by tf's latest
  // transform, without waiting (the 4 ms setpoints run on this thread; the listener fills the
  // buffer on its own), so a frame tf has not heard of is refused at once.
  std::optional<PoseInOdom> inOdom(const geometry_msgs::PoseStamped& in, std::string* why) {
    geometry_msgs::PoseStamped out = in;
    if (!in.header.frame_id.empty() && in.header.frame_id != odom_frame_) {
      // BufferCore's underscored calls are the only way tf2 has to ask for a frame and to
      // list them; its lookup's own words name neither what it has nor what to do.
      if (!tf_buffer_._frameExists(in.header.frame_id)) {
        *why = "tf has no frame '" + in.header.frame_id + "' (" + knownFrames() +
               "): send it in '" + odom_frame_ + "' or a frame tf has";
        return std::nullopt;
      }
      try {
        const geometry_msgs::TransformStamped tf =
            tf_buffer_.lookupTransform(odom_frame_, in.header.frame_id, ros::Time(0));
        tf2::doTransform(in, out, tf);
      } catch (const tf2::TransformException& e) {
        *why = "no transform from '" + in.header.frame_id + "' to '" + odom_frame_ + "': " +
               e.what();
        return std::nullopt;
      }
    }
    PoseInOdom p{odd::Vec2(out.pose.position.x, out.pose.position.y),
                 headingOf(in.pose.orientation)};
    p.heading.yaw = headingOf(out.pose.orientation).yaw;
    return p;
  }

  // The frames tf has, for a message: "it has a, b and c", the first few of many.
  std::string knownFrames() const {
    std::vector<std::string> frames;
    tf_buffer_._getFrameStrings(frames);
    if (frames.empty()) return "it has none yet";
    std::sort(frames.begin(), frames.end());
    constexpr size_t kShown = 6;
    std::string list;
    const size_t shown = std::min(frames.size(), kShown);
    for (size_t k = 0; k < shown; ++k) {
      list += (k == 0 ? "" : k + 1 == shown && frames.size() <= kShown ? " and " : ", ");
      list += "'" + frames[k] + "'";
    }
    if (frames.size() > kShown) list += " and " + std::to_string(frames.size() - kShown) + " more";
    return "it has " + list;
  }

  // Starts driving to a goal; false (and the reason in the status) when it cannot.
  bool startGoal(const geometry_msgs::PoseStamped& goal, const char* from) {
    std::string why;
    std::optional<odd::Pose2> g;
    if (const auto not_ready = notReady()) {
      why = *not_ready;
    } else if (const std::optional<PoseInOdom> p = inOdom(goal, &why)) {
      // As move_base: a goal's orientation must be a heading (no zero quaternion).
      if (const char* problem = odd::headingProblem(p->heading)) {
        why = problem;
      } else {
        g = odd::Pose2{p->position.x(), p->position.y(), p->heading.yaw};
      }
    }
    const bool ok = g && planner_.setGoal(monotonic(), q_, *g, v_);
    if (!ok) {
      if (g) why = planner_.status().reason;
      refuse("goal refused: " + why);  // a refused goal still ends the last one
      return false;
    }
    ROS_INFO("planner_node: goal (%.2f, %.2f, %.0f deg) in '%s' from %s: %s", (*g)[0], (*g)[1],
             odd::rad2deg((*g)[2]), odom_frame_.c_str(), from, planner_.status().reason.c_str());
    publishStatus();
    publishPath();
    return true;
  }

  // A goal or path refused, by this node or the planner: the status and the log say so, all in
  // the same words ("goal refused: ...", "path refused: ...").
  void refuse(const std::string& why) {
    planner_.refuse(why);
    ROS_WARN("planner_node: %s", why.c_str());
    publishStatus();
    publishPath();
  }

  // move_base_simple/goal goes through the action server, as in move_base: it preempts an
  // action goal, and move_base/cancel stops it.
  void onSimpleGoal(const geometry_msgs::PoseStamped::ConstPtr& m) {
    if (!self_.isServerConnected()) {  // the first moments after start: straight to the planner
      std::lock_guard<std::mutex> lock(mutex_);
      startGoal(*m, "move_base_simple/goal");
      return;
    }
    move_base_msgs::MoveBaseGoal goal;
    goal.target_pose = *m;
    simple_pending_ = true;
    self_.sendGoal(goal);
  }

  void onActionGoal() {
    std::lock_guard<std::mutex> lock(mutex_);
    const geometry_msgs::PoseStamped target = server_.acceptNewGoal()->target_pose;
    const char* from = simple_pending_ ? "move_base_simple/goal" : "the move_base action";
    simple_pending_ = false;
    if (!startGoal(target, from)) {
      server_.setAborted(result(), planner_.status().reason);
    }
  }

  // A cancel of the goal being driven (a new goal preempting it is taken by onActionGoal).
  void onActionPreempt() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (server_.isNewGoalAvailable()) return;
    cancel("cancelled on move_base/cancel: braking to a stop");
    if (server_.isActive()) server_.setPreempted(result(), planner_.status().reason);
  }

  void onCancel(const std_msgs::Empty::ConstPtr&) {
    std::lock_guard<std::mutex> lock(mutex_);
    cancel("cancelled on ~cancel: braking to a stop");
    if (server_.isActive()) server_.setPreempted(result(), planner_.status().reason);
  }

  void cancel(const std::string& why) {
    if (planner_.cancel(why)) {
      ROS_INFO("planner_node: %s", why.c_str());
      publishStatus();
      publishPath();
    }
  }

  void onPath(const nav_msgs::Path::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<odd::Vec2> positions;
    std::vector<odd::PlanarHeading> headings;
    std::string why;
    if (const auto not_ready = notReady()) why = *not_ready;
    for (const auto& p : m->poses) {
      if (!why.empty()) break;
      geometry_msgs::PoseStamped ps = p;
      if (ps.header.frame_id.empty()) ps.header.frame_id = m->header.frame_id;
      const std::optional<PoseInOdom> pose = inOdom(ps, &why);
      if (!pose) break;
      positions.push_back(pose->position);
      headings.push_back(pose->heading);
    }
    std::vector<double> tangents;  // none: a global planner's plan
    if (why.empty()) {
      if (const auto problem = odd::readPathPoses(positions, headings, &tangents)) why = *problem;
    }
    std::vector<odd::Pose2> poses;
    for (size_t k = 0; k < tangents.size(); ++k) {
      poses.push_back({positions[k].x(), positions[k].y(), tangents[k]});
    }
    const bool ok =
        why.empty() && (tangents.empty() ? planner_.setPlan(monotonic(), q_, positions, v_)
                                         : planner_.setPath(monotonic(), q_, poses, v_));
    if (!ok) {
      if (why.empty()) why = planner_.status().reason;
      refuse("path refused: " + why);
    } else {
      // As a goal is logged: what the path was read as, and what the planner does with it.
      ROS_INFO("planner_node: path of %zu poses in '%s' read as %s, to (%.2f, %.2f) in '%s': %s",
               positions.size(),
               m->header.frame_id.empty() ? odom_frame_.c_str() : m->header.frame_id.c_str(),
               tangents.empty() ? "a route (positions only: a global planner's plan)"
                                : "poses with their tangents",
               positions.back().x(), positions.back().y(), odom_frame_.c_str(),
               planner_.status().reason.c_str());
      publishStatus();
      publishPath();
    }
    // A path replaces an action goal, as a new goal would; one refused stops it all the same.
    if (server_.isActive()) {
      server_.setPreempted(result(),
                           ok ? "preempted by a path on 'path'"
                              : "preempted by a path on 'path', " + planner_.status().reason);
    }
  }

  void onTimer(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    const odd::PlannerStatus before = planner_.status();
    const odd::Setpoint sp = planner_.next(monotonic(), q_, odom_t_, v_);
    if (before.state == State::kDriving || sp.v.norm() > 0 || sp.wp != 0) {
      offset_diff_drive::Setpoint m;
      m.header.stamp = ros::Time::now();
      m.header.frame_id = odom_frame_;
      m.x_dot = sp.v.x();
      m.y_dot = sp.v.y();
      m.theta_p_dot = sp.wp;
      m.omega = sp.omega;
      setpoint_pub_.publish(m);
    }
    const odd::PlannerStatus& st = planner_.status();
    if (st.drive_exits > before.drive_exits) {
      ROS_WARN(
          "planner_node: the chassis left the %s region (%.0f %% of the motion in it so "
          "far)",
          odd::toString(settings_.drive), 100 * st.drive_fraction);
    } else if (st.in_drive_region && !before.in_drive_region && st.state == State::kDriving) {
      ROS_INFO("planner_node: back in the %s region", odd::toString(settings_.drive));
    }
    if (st.state != before.state) {
      if (st.state == State::kFailed) {
        ROS_WARN("planner_node: %s", st.reason.c_str());
        if (server_.isActive()) server_.setAborted(result(), st.reason);
      } else {
        ROS_INFO("planner_node: %s", st.reason.c_str());
        if (st.state == State::kArrived && server_.isActive()) {
          server_.setSucceeded(result(), st.reason);
        }
      }
      publishStatus();
      publishPath();  // cleared: nothing is driven now
    }
    if (planner_.takePlanChanged()) publishPath();
  }

  void onFeedbackTimer(const ros::TimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!server_.isActive()) return;
    move_base_msgs::MoveBaseFeedback f;
    f.base_position.header.stamp = ros::Time::now();
    f.base_position.header.frame_id = odom_frame_;
    f.base_position.pose.position.x = q_.q[odd::kX];
    f.base_position.pose.position.y = q_.q[odd::kY];
    f.base_position.pose.orientation.z = std::sin(q_.q[odd::kThetaP] / 2);
    f.base_position.pose.orientation.w = std::cos(q_.q[odd::kThetaP] / 2);
    server_.publishFeedback(f);
  }

  static move_base_msgs::MoveBaseResult result() { return {}; }

  // The path being driven; an empty one once nothing is (so RViz clears it).
  void publishPath() {
    nav_msgs::Path path;
    path.header.stamp = ros::Time::now();
    path.header.frame_id = odom_frame_;
    if (planner_.status().state == State::kDriving) {
      for (const odd::Vec2& p : planner_.plannedPath()) {
        geometry_msgs::PoseStamped ps;
        ps.header = path.header;
        ps.pose.position.x = p.x();
        ps.pose.position.y = p.y();
        ps.pose.orientation.w = 1.0;
        path.poses.push_back(ps);
      }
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
    m.drive_fraction = st.drive_fraction;
    m.drive_exits = st.drive_exits;
    m.in_drive_region = st.in_drive_region;
    status_pub_.publish(m);
  }

  odd::settings::PlannerNode node_;
  odd::RobotParams robot_;
  odd::PlannerSettings settings_;
  std::mutex mutex_;
  odd::Planner planner_;
  std::string odom_frame_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_;
  actionlib::SimpleActionServer<MoveBase> server_;
  actionlib::SimpleActionClient<MoveBase> self_;  // move_base_simple/goal into server_
  bool simple_pending_ = false;
  odd::Configuration q_;
  odd::Vec2 v_ = odd::Vec2::Zero();
  double odom_t_ = -1e9;
  bool have_odom_ = false;
  ros::Publisher setpoint_pub_, path_pub_, status_pub_;
  ros::Subscriber state_sub_, goal_sub_, path_sub_, cancel_sub_;
  ros::Timer timer_, status_timer_, feedback_timer_;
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
