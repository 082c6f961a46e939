// drive_node: cmd_vel and the planner's setpoints in; every 4 ms period (one per feedback frame
// from plc_bridge, or every period by itself while feedback is absent; and at once on a new
// cmd_vel) an axis command out on LCM; from the PLC's feedback, at publish_rate counted in
// periods, odometry (odom, tf odom -> base_link), joint_states and chassis_state; /diagnostics.
// The logic is odd::drive::DriveController (ROS-free, tested with gtest); this is glue.
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_srvs/Empty.h>
#include <std_srvs/SetBool.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_broadcaster.h>

#include <pthread.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "../common/clock.h"
#include "../common/lcm_receiver.h"
#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "offset_diff_drive/ChassisState.h"
#include "offset_diff_drive/DriveConfig.h"
#include "offset_diff_drive/SetOdometry.h"
#include "offset_diff_drive/SetPayload.h"
#include "offset_diff_drive/Setpoint.h"
#include "offset_diff_drive/drive/drive_controller.h"
#include "offset_diff_drive/drive/feedback_pacing.h"
#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/regions.h"
#include "offset_diff_drive/robot_description.h"
#include "offset_diff_drive/settings/drive_node.h"
#include "offset_diff_drive/stability.h"
#include "reconfigure.h"
#include "ros_params.h"

namespace {

// ChassisState's constants are the core's enums, value for value.
using CS = offset_diff_drive::ChassisState;
static_assert(CS::REGION_PULL == static_cast<int>(odd::Region::kPull) &&
              CS::REGION_NEUTRAL == static_cast<int>(odd::Region::kNeutral) &&
              CS::REGION_PUSH == static_cast<int>(odd::Region::kPush));
static_assert(CS::COMPENSATION_APPLIED == static_cast<int>(odd::CompensationStatus::kApplied) &&
              CS::COMPENSATION_TURN_TOO_TIGHT ==
                  static_cast<int>(odd::CompensationStatus::kTurnTooTight) &&
              CS::COMPENSATION_DISABLED == static_cast<int>(odd::CompensationStatus::kDisabled) &&
              CS::COMPENSATION_STOPPED == static_cast<int>(odd::CompensationStatus::kStopped) &&
              CS::COMPENSATION_OUTSIDE_REGION ==
                  static_cast<int>(odd::CompensationStatus::kOutsideRegion));
static_assert(CS::LIMIT_NONE == static_cast<int>(odd::drive::Bound::kNone) &&
              CS::LIMIT_AXIS_SPEED == static_cast<int>(odd::drive::Bound::kAxisSpeed) &&
              CS::LIMIT_BODY_SPEED == static_cast<int>(odd::drive::Bound::kBodySpeed) &&
              CS::LIMIT_AXIS_ACCEL == static_cast<int>(odd::drive::Bound::kAxisAccel) &&
              CS::LIMIT_BODY_ACCEL == static_cast<int>(odd::drive::Bound::kBodyAccel) &&
              CS::LIMIT_AXIS_JERK == static_cast<int>(odd::drive::Bound::kAxisJerk) &&
              CS::LIMIT_BODY_JERK == static_cast<int>(odd::drive::Bound::kBodyJerk) &&
              CS::LIMIT_TORQUE == static_cast<int>(odd::drive::Bound::kTorque) &&
              CS::LIMIT_TRACTION == static_cast<int>(odd::drive::Bound::kTraction) &&
              CS::LIMIT_TIPOVER == static_cast<int>(odd::drive::Bound::kTipover));
static_assert(CS::SOURCE_NONE == static_cast<int>(odd::drive::Source::kNone) &&
              CS::SOURCE_CMD_VEL == static_cast<int>(odd::drive::Source::kCmdVel) &&
              CS::SOURCE_SETPOINT == static_cast<int>(odd::drive::Source::kSetpoint));

using odd::Vec2;
using odd::Vector3;
using odd::drive::DriveController;
using odd::drive::DriveSettings;
using odd::drive::DriveStep;
using odd::drive::Source;

using odd::common::monotonicNs;
using odd::common::wallUs;
double monotonic() {
  return monotonicNs() * 1e-9;
}

geometry_msgs::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

// Everything read from the parameter server, checked once (settings/drive_node.h's schema).
struct NodeParams {
  odd::settings::DriveNode node;
  odd::RobotParams robot;
  DriveSettings drive;
  double feedback_rate = 250.0;  // expected [Hz], for the diagnostics
};

NodeParams loadNodeParams(const ros::NodeHandle& pnh) {
  NodeParams n;
  n.node = odd::nodes::loadParameters(pnh, odd::settings::driveNodeSchema());
  n.robot = odd::nodes::robotParams(n.node.params_file);
  n.drive = odd::settings::driveSettings(n.node, n.robot);
  n.feedback_rate = 1.0 / n.drive.period;
  return n;
}

// Counts events and reports their rate over the diagnostics period.
struct RateCounter {
  std::int64_t total = 0, at_last = 0;
  double last_t = 0;
  void tick() { ++total; }
  double rate(double t) {
    const double r = last_t > 0 && t > last_t ? (total - at_last) / (t - last_t) : 0.0;
    at_last = total;
    last_t = t;
    return r;
  }
};

class DriveNode {
 public:
  DriveNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : np_(loadNodeParams(pnh)),
        core_(np_.robot, np_.drive),
        lcm_(np_.node.lcm_url),
        lcm_in_(np_.node.lcm_url, {np_.node.channel_feedback, np_.node.channel_status}),
        session_(odd::link::randomSession()),  // the LCM publisher's, new at every start
        updater_(nh, pnh, ros::this_node::getName()),
        reconfigure_(pnh, odd::settings::driveNodeSchema(),
                     odd::settings::driveReconfigurableKeys(), shown(np_.node, np_.drive),
                     [this](const odd::settings::DriveNode& n) { onReconfigure(n); }) {
    if (!lcm_.good()) throw odd::config::Error("cannot open LCM at '" + np_.node.lcm_url + "'");
    core_.setEnabled(np_.node.start_enabled);
    if (!lcm_in_.kernelFiltered()) {
      ROS_WARN(
          "drive_node: the kernel refused the LCM socket's channel filter: every datagram "
          "on the group wakes the periods' thread");
    }

    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    joint_pub_ = nh.advertise<sensor_msgs::JointState>("joint_states", 10);
    state_pub_ = nh.advertise<offset_diff_drive::ChassisState>("chassis_state", 10);
    if (np_.node.publish_cmd) {
      cmd_out_pub_ = nh.advertise<geometry_msgs::TwistStamped>("cmd_vel_out", 10);
    }
    cmd_vel_sub_ = nh.subscribe("cmd_vel", 10, &DriveNode::onCmdVel, this,
                                ros::TransportHints().tcpNoDelay());
    setpoint_sub_ = nh.subscribe("setpoint", 10, &DriveNode::onSetpoint, this,
                                 ros::TransportHints().tcpNoDelay());
    services_.push_back(pnh.advertiseService("reset_odometry", &DriveNode::onResetOdometry, this));
    services_.push_back(pnh.advertiseService("set_odometry", &DriveNode::onSetOdometry, this));
    services_.push_back(pnh.advertiseService("enable", &DriveNode::onEnable, this));
    services_.push_back(pnh.advertiseService("reset_fault", &DriveNode::onResetFault, this));
    services_.push_back(pnh.advertiseService("set_payload", &DriveNode::onSetPayload, this));

    updater_.setHardwareID("offset_diff_drive:" + np_.robot.name);
    updater_.add("rates", this, &DriveNode::diagRates);
    updater_.add("bridge", this, &DriveNode::diagBridge);
    updater_.add("command", this, &DriveNode::diagCommand);
    updater_.add("limits", this, &DriveNode::diagLimits);
    updater_.add("dynamics", this, &DriveNode::diagDynamics);
    updater_.add("compensation", this, &DriveNode::diagCompensation);
    updater_.add("odometry", this, &DriveNode::diagOdometry);

    // One diagnostics message per updater period (~diagnostic_period, 1 s): update() alone
    // would publish at the first call after the period, i.e. late by up to the timer's period.
    diag_timer_ = nh.createTimer(ros::Duration(updater_.getPeriod()), [this](const ros::TimerEvent&) {
      std::lock_guard<std::mutex> lock(mutex_);
      updater_.force_update();
    });
    lcm_thread_ = std::thread([this] { lcmLoop(); });
    ROS_INFO("drive_node: %s, d1 %.3f m; compensation %s (k %.1f); %s; LCM %s, session %lld",
             np_.robot.name.c_str(), np_.robot.d1, np_.drive.compensation.enabled ? "on" : "off",
             np_.drive.compensation.gain, np_.node.start_enabled ? "enabled" : "disabled until ~enable",
             np_.node.lcm_url.c_str(), static_cast<long long>(session_));
  }

  ~DriveNode() {
    running_ = false;
    if (lcm_thread_.joinable()) lcm_thread_.join();
  }

 private:
  // ---- inputs -------------------------------------------------------------------------------
  void onCmdVel(const geometry_msgs::Twist::ConstPtr& m) {
    const Vector3 tw(m->linear.x, m->linear.y, m->angular.z);
    std::lock_guard<std::mutex> lock(mutex_);
    if (!tw.allFinite()) {
      ++cmd_vel_rejected_;
      ROS_WARN_THROTTLE(1.0, "drive_node: dropped a non-finite cmd_vel (%lld so far)",
                        static_cast<long long>(cmd_vel_rejected_));
      return;
    }
    cmd_vel_rate_.tick();
    const double t = monotonic();
    // Two or more publishers (a teleop beside a script) take turns command by command: with
    // allow_multiple_cmd_vel_publishers false the drive brakes instead, and says so once.
    const bool several = !np_.node.allow_multiple_cmd_vel_publishers &&
                         cmd_vel_sub_.getNumPublishers() > 1;
    if (several != several_publishers_) {
      if (several) {
        ROS_WARN("drive_node: %u nodes publish cmd_vel (allow_multiple_cmd_vel_publishers is "
                 "false): braking until one is left", cmd_vel_sub_.getNumPublishers());
      } else {
        ROS_INFO("drive_node: one cmd_vel publisher again");
      }
      several_publishers_ = several;
    }
    cmd_vel_moving_ = !tw.isZero();
    core_.mux().setCmdVel(t, several ? Vector3::Zero() : tw);
    period(t);  // at once: the bridge then sends it with its next frame, not one period later
  }

  void onSetpoint(const offset_diff_drive::Setpoint::ConstPtr& m) {
    const bool in_odom = m->header.frame_id.empty() || m->header.frame_id == np_.node.odom_frame;
    odd::drive::TaskCommand sp;
    sp.v = Vec2(m->x_dot, m->y_dot);
    sp.wp = m->theta_p_dot;
    sp.omega = m->omega;
    std::lock_guard<std::mutex> lock(mutex_);
    const bool frame_ok = in_odom || m->header.frame_id == np_.node.base_frame;
    if (!frame_ok || !sp.v.allFinite() || !std::isfinite(sp.wp) || !std::isfinite(sp.omega)) {
      ++setpoint_rejected_;
      ROS_WARN_THROTTLE(1.0, "drive_node: dropped a setpoint (%s; %lld so far)",
                        frame_ok ? "non-finite" : "frame_id neither odom nor base_link",
                        static_cast<long long>(setpoint_rejected_));
      return;
    }
    setpoint_rate_.tick();
    core_.mux().setSetpoint(monotonic(), sp, in_odom);
  }

  void onFeedback(const odd_lcm::axis_feedback_t* m) {
    std::lock_guard<std::mutex> lock(mutex_);
    feedback_rate_.tick();
    last_feedback_ = monotonic();
    const std::optional<double> caster =
        m->caster_valid ? std::optional<double>(m->caster_angle) : std::nullopt;
    core_.setDriveFeedback(Vector3(m->torque[0], m->torque[1], m->torque[2]));
    const auto r = core_.odometry().update(
        m->plc_timestamp_ns * 1e-9, static_cast<std::uint32_t>(m->plc_session),
        Vector3(m->position[0], m->position[1], m->position[2]), caster);
    if (r == odd::drive::SampleResult::kSpike || r == odd::drive::SampleResult::kNonFinite) {
      ROS_WARN_THROTTLE(1.0, "drive_node: rejected an encoder sample (%s)",
                        r == odd::drive::SampleResult::kSpike ? "spike" : "non-finite");
    }
    period(last_feedback_);
  }

  void onBridgeStatus(const odd_lcm::bridge_status_t* m) {
    std::lock_guard<std::mutex> lock(mutex_);
    bridge_ = *m;
    bridge_seen_ = monotonic();
    if (m->state != last_bridge_state_) {  // log once per edge
      const char* state = odd::link::toString(static_cast<odd::link::BridgeState>(m->state));
      if (m->state == odd_lcm::bridge_status_t::STATE_FAULT ||
          m->state == odd_lcm::bridge_status_t::STATE_PLC_FAULT) {
        ROS_ERROR("drive_node: plc_bridge in state '%s': %s", state, m->reason.c_str());
      } else {
        ROS_INFO("drive_node: plc_bridge in state '%s': %s", state, m->reason.c_str());
      }
      last_bridge_state_ = m->state;
    }
  }

  // ---- the period ---------------------------------------------------------------------------
  // One step of the core and its axis command on LCM (mutex held).
  void period(double t) {
    const DriveStep d = core_.step(t);
    if (d.cmd_vel_timed_out != cmd_vel_timed_out_) {  // once per edge
      if (d.cmd_vel_timed_out) {
        ROS_INFO("drive_node: cmd_vel older than %.2f s: braking to zero",
                 core_.settings().mux.cmd_vel_timeout);
      } else {
        ROS_INFO("drive_node: cmd_vel back");
      }
      cmd_vel_timed_out_ = d.cmd_vel_timed_out;
    }
    if (d.setpoint_timed_out != setpoint_timed_out_) {
      if (d.setpoint_timed_out) {
        ROS_INFO("drive_node: setpoints older than %.2f s: braking to zero",
                 core_.settings().mux.setpoint_timeout);
      } else {
        ROS_INFO("drive_node: setpoints back");
      }
      setpoint_timed_out_ = d.setpoint_timed_out;
    }
    odd_lcm::axis_command_t c;
    c.utime = wallUs();
    c.monotonic_ns = monotonicNs();
    c.session = session_;
    c.sequence = ++sequence_;
    c.wheel_left = d.axis_rates[0];
    c.wheel_right = d.axis_rates[1];
    c.platform = d.axis_rates[2];
    c.flags = (d.enable ? odd_lcm::axis_command_t::FLAG_ENABLE : 0) |
              (d.reset ? odd_lcm::axis_command_t::FLAG_RESET : 0);
    lcm_.publish(np_.node.channel_command, &c);
    if (np_.node.publish_cmd) {  // the command as limited and compensated, in base_link
      geometry_msgs::TwistStamped out;
      out.header.stamp = ros::Time::now();
      out.header.frame_id = np_.node.base_frame;
      const Vec2 v = odd::rotate(Vec2(d.twist_out.x(), d.twist_out.y()), -core_.odometry().thetaP());
      out.twist.linear.x = v.x();
      out.twist.linear.y = v.y();
      out.twist.angular.z = d.twist_out.z();
      cmd_out_pub_.publish(out);
    }
    ++periods_;
    ++acting_[static_cast<int>(d.acting)];
    if (d.limited()) ++limited_periods_;
    if (d.comp.applied()) ++compensated_periods_;
    min_scale_ = std::min(min_scale_, d.limitScale());
    max_gamma_err_ = std::max(max_gamma_err_, d.comp.applied() ? std::abs(d.comp.gamma_err) : 0.0);
    noteDynamics(d);
  }

  // The predicted demand's extremes for the diagnostics; the dynamic limiter's edges (acting,
  // no longer acting) in the log: at most one line a second, and the state at the end of a
  // quieter second always told, so the last line is never stale.
  void noteDynamics(const DriveStep& d) {
    const odd::DynamicDemand& dd = d.dynamics.demand;
    const odd::RobotParams& p = core_.params();
    const odd::DynamicBounds& b = core_.settings().dynamics;
    torque_share_max_ =
        std::max(torque_share_max_,
                 dd.torque.cwiseAbs().cwiseQuotient(odd::motorTorqueLimits(p)).maxCoeff());
    if (std::isfinite(dd.traction_use_max)) {
      traction_use_max_ = std::max(traction_use_max_, dd.traction_use_max);
    }
    // Against the bound the limiter keeps (less than dynamic_margin_min where the robot has less
    // at rest), the dynamic margin and the one at rest after braking.
    const double bound = b.marginBound(p, core_.odometry().configuration());
    margin_excess_min_ = std::min({margin_excess_min_, dd.margin - bound,
                                   d.dynamics.stop_margin - bound});
    margin_min_ = std::min(margin_min_, dd.margin);
    if (d.dynamics.slowing) ++slowing_periods_;
    if (d.dynamics.ahead) ++ahead_periods_;
    const bool acting = d.dynamics.limited;
    const double now = monotonic();
    if (acting != logged_acting_ && now - logged_at_ >= 1.0) {
      logged_acting_ = acting;
      logged_at_ = now;
      if (acting) {
        ROS_INFO(
            "drive_node: the dynamic limiter acts (%s%s): predicted torques %.1f %.1f %.1f "
            "N m, traction use %.2f, margin %.3f m",
            odd::drive::toString(d.dynamics.acting),
            d.dynamics.ahead     ? ", slowing down: crossed within the look-ahead"
            : d.dynamics.slowing ? ", slowing down"
                                 : "",
            dd.torque[0], dd.torque[1], dd.torque[2], dd.traction_use_max, dd.margin);
      } else {
        ROS_INFO("drive_node: the dynamic limiter no longer acts");
      }
    }
  }

  // The LCM thread: feedback paces the periods; while none comes (the bridge or the PLC is
  // absent) it steps every period by itself (odd::drive::FeedbackPacing). It receives the
  // feedback and the bridge's status itself (odd::common::LcmReceiver): LCM's own receive
  // thread would wake for every datagram of the group, drive_node's commands too, and hand each
  // on through a pipe. Its periods also pace the outputs (odd::drive::OutputPacing), published
  // after the lock: the period's command is out before their serialisation, and roscpp's poll
  // thread writes them to the sockets.
  void lcmLoop() {
    // Named for top -H and make bench-ros, which tell its CPU from roscpp's threads.
    pthread_setname_np(pthread_self(), "drive_periods");
    const odd::drive::FeedbackPacing pacing(np_.drive.period);
    int wait_ms = 1;
    while (running_) {
      odd::common::LcmReceiver::Message m;
      const auto got = lcm_in_.receive(wait_ms, &m);
      const int error = errno;
      bool stepped = false;
      if (got == odd::common::LcmReceiver::Result::kFailed) {  // say so, do not spin
        ROS_ERROR_THROTTLE(5.0, "drive_node: LCM receive failed: %s", std::strerror(error));
        std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      } else if (got == odd::common::LcmReceiver::Result::kMessage) {
        stepped = handle(m);
      }
      std::optional<Outputs> out;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        lcm_counters_ = lcm_in_.counters();
        const double t = monotonic();
        if (pacing.due(t, last_feedback_, core_.last().t)) {
          core_.setDriveFeedback(Vector3::Zero());  // no torques measured now: none to predict
          period(t);
          stepped = true;
        }
        wait_ms = pacing.waitMs(t, last_feedback_, core_.last().t);
        if (stepped && output_pacing_.due()) out = outputs();
      }
      if (out) publish(*out);
    }
  }

  // A message on channel_feedback (0) or channel_status (1): decoded (LCM's type hash checked),
  // or counted and dropped. Returns whether a period ran (on feedback).
  bool handle(const odd::common::LcmReceiver::Message& m) {
    using odd::common::LcmReceiver;
    if (m.channel == 0) {
      odd_lcm::axis_feedback_t f{};
      if (LcmReceiver::decode(m, &f)) {
        onFeedback(&f);
        return true;
      }
    } else {
      odd_lcm::bridge_status_t b{};
      if (LcmReceiver::decode(m, &b)) {
        onBridgeStatus(&b);
        return false;
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ++lcm_undecodable_;
    ROS_WARN_THROTTLE(
        1.0, "drive_node: dropped a message on '%s' that is no %s (%lld so far)",
        m.channel == 0 ? np_.node.channel_feedback.c_str() : np_.node.channel_status.c_str(),
        m.channel == 0 ? "axis_feedback_t" : "bridge_status_t",
        static_cast<long long>(lcm_undecodable_));
    return false;
  }

  // ---- outputs ------------------------------------------------------------------------------
  struct Outputs {
    nav_msgs::Odometry o;
    geometry_msgs::TransformStamped tf;
    sensor_msgs::JointState js;
    offset_diff_drive::ChassisState state;
    bool send_tf = false;
  };

  // Built under the lock (mutex held), published after it.
  Outputs outputs() {
    Outputs out;
    nav_msgs::Odometry& o = out.o;
    geometry_msgs::TransformStamped& tf = out.tf;
    sensor_msgs::JointState& js = out.js;
    const ros::Time now = ros::Time::now();
    const odd::drive::Odometry& od = core_.odometry();
    const odd::Configuration& q = od.configuration();
    const Vector3 tw = od.twistBase();

    o.header.stamp = now;
    o.header.frame_id = np_.node.odom_frame;
    o.child_frame_id = np_.node.base_frame;
    o.pose.pose.position.x = q.q[odd::kX];
    o.pose.pose.position.y = q.q[odd::kY];
    o.pose.pose.orientation = yawQuaternion(q.q[odd::kThetaP]);
    o.twist.twist.linear.x = tw.x();
    o.twist.twist.linear.y = tw.y();
    o.twist.twist.angular.z = tw.z();
    for (int i = 0; i < 6; ++i) {
      o.pose.covariance[7 * i] = np_.node.pose_covariance_diagonal[i];
      o.twist.covariance[7 * i] = np_.node.twist_covariance_diagonal[i];
    }
    odom_rate_.tick();

    out.send_tf = enable_odom_tf_;
    tf.header = o.header;
    tf.child_frame_id = np_.node.base_frame;
    tf.transform.translation.x = q.q[odd::kX];
    tf.transform.translation.y = q.q[odd::kY];
    tf.transform.rotation = o.pose.pose.orientation;

    js.header.stamp = now;
    js.name = {odd::kLeftWheelJoint, odd::kRightWheelJoint, odd::kPlatformJoint,
               odd::kCasterSwivelJoint, odd::kCasterWheelJoint};
    js.position = {q.q[odd::kAlphaL], q.q[odd::kAlphaR], q.q[odd::kPhi], q.q[odd::kBeta],
                   q.q[odd::kAlphaC]};
    const Vector3& r = od.axisRates();
    js.velocity = {r[0], r[1], r[2], 0.0, 0.0};

    out.state = chassisState(now);
    return out;
  }

  void publish(const Outputs& out) {
    odom_pub_.publish(out.o);
    if (out.send_tf) tf_.sendTransform(out.tf);
    joint_pub_.publish(out.js);
    state_pub_.publish(out.state);
  }

  offset_diff_drive::ChassisState chassisState(const ros::Time& now) const {
    using offset_diff_drive::ChassisState;
    const DriveStep& d = core_.last();
    const odd::drive::Odometry& od = core_.odometry();
    const odd::Configuration& q = od.configuration();
    ChassisState s;
    s.header.stamp = now;
    s.header.frame_id = np_.node.base_frame;
    s.position.x = q.q[odd::kX];
    s.position.y = q.q[odd::kY];
    s.theta_p = odd::wrapAngle(q.q[odd::kThetaP]);
    s.measured.linear.x = od.velocity().x();
    s.measured.linear.y = od.velocity().y();
    s.measured.angular.z = od.platformRate();
    s.phi = q.q[odd::kPhi];
    s.chassis_yaw = odd::wrapAngle(-q.q[odd::kPhi]);
    s.theta_c = odd::wrapAngle(q.thetaC());
    s.beta = q.beta();
    s.beta_measured = od.casterMeasured();
    s.gamma_in = d.comp.gamma_in;
    s.gamma_goal = d.comp.gamma_goal;
    s.gamma_err = d.comp.gamma_err;
    const Vec2 out(d.twist_out.x(), d.twist_out.y());
    const auto g_out = odd::velocityAngle(q.thetaC(), out, 1e-4);
    const auto g_meas = odd::velocityAngle(q.thetaC(), od.velocity(), 1e-4);
    // gamma of what is commanded, after the limits too (the acceleration limit may turn it).
    s.gamma_out = g_out.value_or(d.comp.gamma_out);
    s.gamma_measured = g_meas.value_or(odd::kPi);
    s.region = static_cast<std::int8_t>(g_out ? odd::classify(*g_out) : odd::Region::kNeutral);
    s.region_measured =
        static_cast<std::int8_t>(g_meas ? odd::classify(*g_meas) : odd::Region::kNeutral);
    s.compensation = static_cast<std::uint8_t>(d.comp.status);
    s.source = static_cast<std::uint8_t>(d.source);
    s.speed = out.norm();
    s.speed_measured = od.velocity().norm();
    s.input.linear.x = d.input.v.x();
    s.input.linear.y = d.input.v.y();
    s.input.angular.z = d.input.wp;
    s.output.linear.x = out.x();
    s.output.linear.y = out.y();
    s.output.angular.z = d.twist_out.z();
    s.limit_scale = d.limitScale();
    s.direction_kept = d.accel.direction_kept;
    s.limit = static_cast<std::uint8_t>(d.acting);
    for (int i = 0; i < 3; ++i) {
      s.axis_rates_commanded[i] = d.axis_rates[i];
      s.axis_rates_measured[i] = od.axisRates()[i];
    }
    const odd::RobotParams& robot = core_.params();  // with the payload of ~set_payload
    s.tipover_margin = odd::tipoverMargin(robot, q);
    const odd::DynamicDemand& dd = d.dynamics.demand;
    s.dynamic_limits = core_.settings().dynamics.enabled;
    s.dynamic_slowing = d.dynamics.slowing;
    for (int i = 0; i < 3; ++i) {
      s.torque_predicted[i] = dd.torque[i];
      s.traction_use_predicted[i] = dd.traction_use[i];
    }
    s.tipover_margin_dynamic = dd.margin;
    s.tipover_margin_at_stop = d.dynamics.stop_margin;
    s.zmp.x = dd.zmp_base.x();  // in base_link at the step's configuration
    s.zmp.y = dd.zmp_base.y();
    s.payload_mass = robot.payload_mass;
    s.payload.x = robot.payload_x;
    s.payload.y = robot.payload_y;
    s.payload.z = robot.h_payload;
    s.enabled = core_.enabled();
    s.bridge_state =
        monotonic() - bridge_seen_ < 3.0 ? bridge_.state : std::int8_t{ChassisState::BRIDGE_NO_STATUS};
    return s;
  }

  // ---- services -----------------------------------------------------------------------------
  bool onResetOdometry(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    std::lock_guard<std::mutex> lock(mutex_);
    core_.odometry().reset();
    ROS_INFO("drive_node: odometry reset to the origin");
    return true;
  }
  bool onSetOdometry(offset_diff_drive::SetOdometry::Request& req,
                     offset_diff_drive::SetOdometry::Response& res) {
    if (!(std::isfinite(req.x) && std::isfinite(req.y) && std::isfinite(req.theta))) {
      res.success = false;
      res.message = "x, y and theta must be finite";
      return true;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    core_.odometry().set(req.x, req.y, req.theta);
    res.success = true;
    res.message = "odometry set";
    return true;
  }
  bool onEnable(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    // Enabling needs a link that can drive: a live plc_bridge with a PLC answering and no
    // fault. Refused, the drive stays as it was: a robot must not start moving later, when a
    // PLC turns up, because of a request made without one. Disabling always succeeds.
    if (req.data) {
      using odd_lcm::bridge_status_t;
      std::string why;
      if (monotonic() - bridge_seen_ > 3.0) {
        why = "no status from plc_bridge for 3 s (is it running, on this LCM URL?)";
      } else if (bridge_.plc_session == 0) {
        why = "plc_bridge has no answer from the PLC yet (" + bridge_.reason + ")";
      } else if (bridge_.state == bridge_status_t::STATE_FAULT ||
                 bridge_.state == bridge_status_t::STATE_PLC_FAULT) {
        why = std::string("plc_bridge is in state '") +
              odd::link::toString(static_cast<odd::link::BridgeState>(bridge_.state)) + "' (" +
              bridge_.reason + "): call ~reset_fault first";
      }
      if (!why.empty()) {
        res.success = false;
        res.message = "not enabled: " + why;
        ROS_WARN("drive_node: %s", res.message.c_str());
        return true;
      }
    }
    core_.setEnabled(req.data);
    res.success = true;
    res.message = req.data ? "enabled" : "disabled: ramping to zero";
    ROS_INFO("drive_node: %s", res.message.c_str());
    return true;
  }
  bool onSetPayload(offset_diff_drive::SetPayload::Request& req,
                    offset_diff_drive::SetPayload::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    try {
      core_.setPayload(req.mass, req.x, req.y, req.height);
    } catch (const odd::config::Error& e) {
      res.success = false;
      // The parameter set's checks name its keys; the caller sent the request's fields.
      std::string why = e.what();
      for (const auto& [key, field] : {std::pair{"'payload_mass'", "'mass' (payload_mass)"},
                                       {"'payload_x'", "'x' (payload_x)"},
                                       {"'payload_y'", "'y' (payload_y)"},
                                       {"'h_payload'", "'height' (h_payload)"}}) {
        if (const auto at = why.find(key); at != std::string::npos) {
          why.replace(at, std::strlen(key), field);
        }
      }
      res.message = "payload refused: " + why;
      ROS_WARN("drive_node: %s", res.message.c_str());
      return true;
    }
    res.success = true;
    char text[160];
    std::snprintf(text, sizeof text, "payload %.3g kg at (%.3g, %.3g) m, %.3g m high", req.mass,
                  req.x, req.y, req.height);
    res.message = text;
    ROS_INFO("drive_node: %s", text);
    return true;
  }
  bool onResetFault(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    std::lock_guard<std::mutex> lock(mutex_);
    core_.requestReset();
    res.success = true;
    res.message = "reset sent to plc_bridge (it clears a latched fault once feedback is back)";
    return true;
  }

  // ---- dynamic_reconfigure ------------------------------------------------------------------
  // The settings as dynamic_reconfigure shows them: the speed limits in effect (the parameter
  // set's where none was given).
  static odd::settings::DriveNode shown(odd::settings::DriveNode n, const DriveSettings& d) {
    n.wheel_speed_max = d.wheel_speed_max;
    n.platform_speed_max = d.platform_speed_max;
    return n;
  }

  // A request that passed the schema (reconfigure.h); config::Error refuses it, changing nothing.
  void onReconfigure(const odd::settings::DriveNode& n) {
    std::lock_guard<std::mutex> lock(mutex_);
    const odd::DynamicBounds before = core_.settings().dynamics;
    core_.reconfigure(odd::settings::driveSettings(n, np_.robot));
    const odd::DynamicBounds& after = core_.settings().dynamics;
    if (after.enabled != before.enabled) {
      ROS_INFO("drive_node: the dynamic limiter is %s", after.enabled ? "on" : "off");
    }
    if (after.enabled != before.enabled || after.torque_fraction != before.torque_fraction ||
        after.traction_use != before.traction_use || after.margin != before.margin) {
      resetDynamicsExtremes();
    }
    np_.node = n;
    enable_odom_tf_ = n.enable_odom_tf;
    if (n.publish_rate != publish_rate_) {
      publish_rate_ = n.publish_rate;
      output_pacing_.setRate(publish_rate_);
    }
    ROS_INFO("drive_node: reconfigured");
  }

  // ---- diagnostics (called with the mutex held) ---------------------------------------------
  using Status = diagnostic_updater::DiagnosticStatusWrapper;
  void diagRates(Status& st) {
    const double t = monotonic();
    const double fb = feedback_rate_.rate(t), odom = odom_rate_.rate(t);
    st.add("cmd_vel in [Hz]", cmd_vel_rate_.rate(t));
    st.add("setpoint in [Hz]", setpoint_rate_.rate(t));
    st.add("feedback in [Hz]", fb);
    st.add("odom out [Hz]", odom);
    st.add("LCM messages undecodable", lcm_undecodable_);
    st.add("LCM datagrams dropped (fragments, malformed)",
           lcm_counters_.fragments + lcm_counters_.malformed);
    st.add("LCM channel filter", lcm_in_.kernelFiltered() ? "kernel" : "user space");
    if (fb < 0.5 * np_.feedback_rate) {
      st.summary(Status::ERROR, "no feedback from plc_bridge at the period's rate");
    } else if (const double rate = std::min(publish_rate_, np_.feedback_rate);
               std::abs(odom - rate) > 0.2 * rate) {
      st.summary(Status::WARN, "odom is not at publish_rate (or one a period, if fewer)");
    } else {
      st.summary(Status::OK, "feedback and odometry at their rates");
    }
  }
  void diagBridge(Status& st) {
    if (monotonic() - bridge_seen_ > 3.0) {
      st.summary(Status::ERROR, "no bridge_status_t from plc_bridge for 3 s");
      return;
    }
    const auto& b = bridge_;
    using B = odd_lcm::bridge_status_t;
    const int level = b.state == B::STATE_RUNNING ? Status::OK
                      : (b.state == B::STATE_FAULT || b.state == B::STATE_PLC_FAULT)
                          ? Status::ERROR
                          : Status::WARN;
    st.summaryf(level, "%s: %s", odd::link::toString(static_cast<odd::link::BridgeState>(b.state)),
                b.reason.c_str());
    st.add("realtime", b.realtime ? "yes" : "no");
    st.add("frames sent", b.frames_sent);
    st.add("feedback received", b.feedback_received);
    st.add("feedback missed periods", b.feedback_missed_periods);
    st.add("feedback sequence gaps", b.feedback_sequence_gaps);
    st.add("feedback rejected (CRC)", b.feedback_bad_crc);
    st.add("feedback rejected (other)", b.feedback_foreign + b.feedback_short + b.feedback_long +
                                            b.feedback_bad_magic + b.feedback_bad_version +
                                            b.feedback_bad_length + b.feedback_bad_value +
                                            b.feedback_old_session + b.feedback_duplicate +
                                            b.feedback_out_of_order);
    st.add("PLC sessions", b.plc_sessions);
    st.add("PLC status", b.plc_status);
    st.add("PLC faults", b.plc_faults);
    st.add("commands rejected", b.commands_nonfinite + b.commands_range + b.commands_bad_time +
                                    b.commands_expired + b.commands_duplicate + b.commands_old);
    st.add("deadline misses", b.deadline_misses);
    st.add("lateness p50 [us]", b.lateness_second_us[1]);
    st.add("lateness p99 [us]", b.lateness_second_us[2]);
    st.add("lateness max [us]", b.lateness_second_us[4]);
  }
  void diagCommand(Status& st) {
    const DriveStep& d = core_.last();
    st.add("source", odd::drive::toString(d.source));
    st.add("enabled", core_.enabled() ? "yes" : "no");
    st.add("cmd_vel timeout [s]", core_.settings().mux.cmd_vel_timeout);
    st.add("cmd_vel rejected (non-finite)", cmd_vel_rejected_);
    st.add("setpoints rejected", setpoint_rejected_);
    // A teleop that stops after a zero cmd_vel has ended normally: idle. One that stops while
    // its last cmd_vel asked for motion was lost; that stays a warning until cmd_vel is back.
    if (d.cmd_vel_timed_out && d.source == Source::kNone && cmd_vel_moving_) {
      st.summary(Status::WARN, "cmd_vel stopped while asking for motion: braked to zero");
    } else if (!core_.enabled()) {
      st.summary(Status::WARN, "disabled (call ~enable)");
    } else {
      st.summary(Status::OK,
                 d.source == Source::kNone
                     ? std::string("idle: no fresh cmd_vel or setpoint, commanding zero")
                     : std::string("driving from ") + odd::drive::toString(d.source));
    }
  }
  void diagLimits(Status& st) {
    const double share = periods_ > 0 ? double(limited_periods_) / periods_ : 0.0;
    st.add("periods limited [%]", 100.0 * share);
    st.add("smallest scale", min_scale_);
    std::string acting;
    for (int b = 1; b < odd::drive::kBoundCount; ++b) {
      const double p = periods_ > 0 ? 100.0 * acting_[b] / periods_ : 0.0;
      st.add(std::string("limited by ") + odd::drive::toString(static_cast<odd::drive::Bound>(b)) +
                 " [%]",
             p);
      if (acting_[b] > 0) {
        acting += (acting.empty() ? "" : ", ") +
                  std::string(odd::drive::toString(static_cast<odd::drive::Bound>(b)));
      }
    }
    st.summary(share > 0.5 ? Status::WARN : Status::OK,
               share > 0.5 ? "saturating: the commands exceed the limits (" + acting + ")"
                           : acting.empty() ? "within limits" : "acting: " + acting);
    periods_ = limited_periods_ = 0;
    acting_.fill(0);
    min_scale_ = 1.0;
  }
  void diagDynamics(Status& st) {
    const odd::DynamicBounds& b = core_.settings().dynamics;
    st.add("dynamic limiter", b.enabled ? "on" : "off");
    st.addf("torque bound [% of the limit]", "%.1f", 100.0 * b.torque_fraction);
    st.addf("traction use bound", "%.3f", b.traction_use);
    st.addf("dynamic margin bound [m]", "%.3f", b.margin);
    st.add("largest predicted torque [% of the limit]", 100.0 * torque_share_max_);
    st.add("largest predicted traction use", traction_use_max_);
    st.add("smallest predicted dynamic margin [m]", margin_min_);
    st.add("periods slowing down", slowing_periods_);
    st.add("of them for the look-ahead", ahead_periods_);
    std::string beyond;
    auto note = [&](bool crossed, const char* what) {
      if (crossed) beyond += (beyond.empty() ? "" : ", ") + std::string(what);
    };
    note(torque_share_max_ > b.torque_fraction, "torque");
    note(traction_use_max_ > b.traction_use, "traction");
    note(margin_excess_min_ < 0.0, "tip-over margin");
    if (beyond.empty()) {
      st.summary(Status::OK, "the commands' predicted demand is within the bounds");
    } else if (b.enabled) {
      st.summary(Status::OK, "limiting: " + beyond);
    } else {
      st.summary(Status::WARN, "the commands ask beyond the bounds (" + beyond +
                                   "); ~dynamic_limits is off");
    }
    resetDynamicsExtremes();
  }
  // The predicted demand's extremes start anew: at each diagnostics period, and where the bounds
  // change (judged by the new ones, the old demand would read as limited or as crossing).
  void resetDynamicsExtremes() {
    torque_share_max_ = traction_use_max_ = 0.0;
    margin_min_ = margin_excess_min_ = std::numeric_limits<double>::infinity();
    slowing_periods_ = 0;
    ahead_periods_ = 0;
  }
  void diagCompensation(Status& st) {
    st.add("enabled", core_.settings().compensation.enabled ? "yes" : "no");
    st.add("gain", core_.settings().compensation.gain);
    st.add("periods compensated", compensated_periods_);
    st.add("max |gamma_err| [deg]", odd::rad2deg(max_gamma_err_));
    st.summary(Status::OK, compensated_periods_ > 0 ? "active" : "idle");
    compensated_periods_ = 0;
    max_gamma_err_ = 0;
  }
  void diagOdometry(Status& st) {
    const auto& k = core_.odometry().counters();
    st.add("samples", k.accepted);
    st.add("spikes rejected", k.spikes);
    st.add("non-finite rejected", k.non_finite);
    st.add("re-baselines", k.rebaselines);
    st.add("caster", core_.odometry().casterMeasured() ? "measured" : "estimated");
    const bool spiking = k.spikes + k.non_finite > spikes_seen_;
    spikes_seen_ = k.spikes + k.non_finite;
    st.summary(spiking ? Status::WARN : Status::OK,
               spiking ? "encoder samples rejected" : "encoders consistent");
  }

  NodeParams np_;
  std::mutex mutex_;  // the core, the counters and the LCM side; not a real-time loop
  DriveController core_;
  lcm::LCM lcm_;                                     // the commands out (it subscribes to nothing)
  odd::common::LcmReceiver lcm_in_;                  // the feedback and the status in
  odd::common::LcmReceiver::Counters lcm_counters_;  // as of the last period (mutex_)
  std::int64_t lcm_undecodable_ = 0;
  std::int64_t session_, sequence_ = 0;
  std::atomic<bool> running_{true};
  std::thread lcm_thread_;
  ros::Publisher odom_pub_, joint_pub_, state_pub_, cmd_out_pub_;
  ros::Subscriber cmd_vel_sub_, setpoint_sub_;
  std::vector<ros::ServiceServer> services_;
  tf2_ros::TransformBroadcaster tf_;
  ros::Timer diag_timer_;
  diagnostic_updater::Updater updater_;
  odd::nodes::Reconfigure<odd::settings::DriveNode, offset_diff_drive::DriveConfig> reconfigure_;
  double publish_rate_ = np_.node.publish_rate;
  odd::drive::OutputPacing output_pacing_{publish_rate_, np_.drive.period};  // (mutex_)
  bool enable_odom_tf_ = np_.node.enable_odom_tf;
  double last_feedback_ = 0;
  odd_lcm::bridge_status_t bridge_{};
  double bridge_seen_ = -1e9;
  int last_bridge_state_ = -100;
  bool cmd_vel_timed_out_ = false, setpoint_timed_out_ = false, several_publishers_ = false;
  bool cmd_vel_moving_ = false;  // the last cmd_vel asked for motion
  RateCounter cmd_vel_rate_, setpoint_rate_, feedback_rate_, odom_rate_;
  std::int64_t cmd_vel_rejected_ = 0, setpoint_rejected_ = 0, spikes_seen_ = 0;
  std::int64_t periods_ = 0, limited_periods_ = 0, compensated_periods_ = 0;
  std::array<std::int64_t, odd::drive::kBoundCount> acting_{};  // periods per limit
  double min_scale_ = 1.0, max_gamma_err_ = 0.0;
  // The predicted demand since the last diagnostics (torque as a share of its limit).
  double torque_share_max_ = 0.0, traction_use_max_ = 0.0;
  double margin_min_ = std::numeric_limits<double>::infinity();
  double margin_excess_min_ = std::numeric_limits<double>::infinity();  // margin - its bound
  std::int64_t slowing_periods_ = 0;
  std::int64_t ahead_periods_ = 0;  // slowing for the look-ahead
  bool logged_acting_ = false;  // the limiter's state as the log last said it
  double logged_at_ = -1e9;     // [s] monotonic
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  ros::init(argc, argv, "drive_node");
  ros::NodeHandle nh, pnh("~");
  int code = 0;
  const auto node = odd::nodes::makeNode<DriveNode>("drive_node", nh, pnh, &code);
  if (!node) return code;
  ros::AsyncSpinner spinner(2);  // callbacks and timers; the LCM thread is the node's own
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
