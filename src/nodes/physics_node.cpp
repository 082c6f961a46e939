// physics_node: the robot and its PLC, simulated (docs/physics.md), in place of the real PLC for
// plc_bridge. It owns the PLC's UDP socket; its own thread runs odd::physics::StandinLoop on it,
// which answers each accepted command frame at once (PlcStandin: the protocol's PLC side in
// front of the ODE robot) and steps the physics at absolute deadlines, its pacing measured.
// ROS gets the ground truth (ground_truth/odom, tf world -> ground_truth/base_link,
// ground_truth/contacts), /diagnostics and the services apply_force, reset_pose,
// add_friction_patch, pause and resume. This file is glue; the logic is tested with gtest.
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "../common/realtime.h"
#include "../common/udp.h"
#include "offset_diff_drive/settings/other_nodes.h"
#include "ros_params.h"
#include "offset_diff_drive/AddFrictionPatch.h"
#include "offset_diff_drive/ApplyForce.h"
#include "offset_diff_drive/Contacts.h"
#include "offset_diff_drive/ResetPose.h"
#include "offset_diff_drive/link/timing_stats.h"
#include "offset_diff_drive/physics/plc_standin.h"
#include "offset_diff_drive/physics/standin_loop.h"

namespace {

using odd::Configuration;
using odd::link::Receipt;
using odd::physics::Body;
using odd::physics::PlcStandin;
using odd::physics::Vec3;

// Everything read from the parameter server, checked once (settings/other_nodes.h's schema).
struct NodeParams {
  odd::settings::PhysicsNode node;
  odd::RobotParams robot;
  Configuration start;
};

NodeParams loadNodeParams(const ros::NodeHandle& pnh) {
  NodeParams n;
  n.node = odd::nodes::loadParameters(pnh, odd::settings::physicsNodeSchema());
  n.robot = odd::nodes::robotParams(n.node.params_file);
  n.start = n.node.start();
  return n;
}

geometry_msgs::Quaternion yawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

// What the simulation thread hands to ROS: the state after its last step and its statistics.
struct Snapshot {
  Configuration q;
  odd::Vector8 qd = odd::Vector8::Zero();
  odd::physics::Contacts contacts{};
  odd::Vector3 torque = odd::Vector3::Zero();
  double sim_time = 0;
  bool healthy = true, paused = false;
  odd::link::ReceiverCounters receiver;
  std::int64_t timeouts = 0;
  std::uint32_t status = 0, session = 0, bridge_session = 0;
  std::uint64_t cycles = 0, replies = 0, dropped = 0, corrupted = 0;
  std::int64_t skipped = 0, overruns = 0;
  // The last complete window of the statistics (about a second).
  odd::link::Percentiles lateness_us{}, step_us{};
  double window = 0, real_time_factor = 0;
};

class PhysicsNode {
 public:
  PhysicsNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : np_(loadNodeParams(pnh)),
        standin_(np_.robot, np_.node.physics, np_.node.standin, np_.start,
                 odd::link::randomSession()),
        updater_(nh, pnh) {
    try {
      socket_ = odd::common::UdpSocket::bound(np_.node.address, np_.node.port);
    } catch (const std::exception& e) {
      throw odd::config::Error(std::string("the PLC's socket (parameters ~address, ~port): ") +
                               e.what());
    }
    odd::common::enableReceiveTimestamps(socket_.fd());
    publish(standin_);
    if (!np_.node.odom_frame.empty()) {
      // drive_node's odometry starts at zero where the robot starts: odom sits at the start pose.
      geometry_msgs::TransformStamped tf;
      tf.header.stamp = ros::Time::now();
      tf.header.frame_id = np_.node.world_frame;
      tf.child_frame_id = np_.node.odom_frame;
      tf.transform.translation.x = np_.start.q[odd::kX];
      tf.transform.translation.y = np_.start.q[odd::kY];
      tf.transform.rotation = yawQuaternion(np_.start.q[odd::kThetaP]);
      static_tf_.sendTransform(tf);
    }
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("ground_truth/odom", 10);
    contacts_pub_ = nh.advertise<offset_diff_drive::Contacts>("ground_truth/contacts", 10);
    services_.push_back(pnh.advertiseService("apply_force", &PhysicsNode::onApplyForce, this));
    services_.push_back(pnh.advertiseService("reset_pose", &PhysicsNode::onResetPose, this));
    services_.push_back(
        pnh.advertiseService("add_friction_patch", &PhysicsNode::onAddPatch, this));
    services_.push_back(pnh.advertiseService("pause", &PhysicsNode::onPause, this));
    services_.push_back(pnh.advertiseService("resume", &PhysicsNode::onResume, this));
    updater_.setHardwareID("physics_node: simulated PLC at " + np_.node.address + ":" +
                           std::to_string(np_.node.port));
    updater_.add("pacing", this, &PhysicsNode::diagPacing);
    updater_.add("PLC protocol", this, &PhysicsNode::diagProtocol);
    updater_.add("model", this, &PhysicsNode::diagModel);
    publish_timer_ =
        nh.createTimer(ros::Duration(1.0 / np_.node.publish_rate), &PhysicsNode::onPublish, this);
    diag_timer_ = nh.createTimer(ros::Duration(updater_.getPeriod()),
                                 [this](const ros::TimerEvent&) { updater_.force_update(); });
    const std::string from = np_.node.bridge_address.empty()
                                 ? "commands from anyone"
                                 : "commands from " + np_.node.bridge_address + ":" +
                                       std::to_string(np_.node.bridge_port) + " only";
    ROS_INFO("physics_node: PLC stand-in on %s:%d (session 0x%08x), %s, step %.1f ms, %s",
             np_.node.address.c_str(), np_.node.port, standin_.plc().session(), from.c_str(),
             1e3 * np_.node.physics.step, np_.robot.name.c_str());
    sim_thread_ = std::thread([this] { simLoop(); });
  }

  ~PhysicsNode() {
    running_ = false;
    if (sim_thread_.joinable()) sim_thread_.join();
    // The run's pacing in one line (make bench-physics reads it).
    const odd::link::Percentiles &l = run_lateness_, &t = run_step_time_;
    const double minutes = std::max(pacing_.run_s, 1e-9) / 60.0;
    const Snapshot s = snapshot();
    std::printf("physics_node: stopped after %.1f s: %llu cycles, simulated %.1f s; lateness us "
                "p50 %.0f p99 %.0f p99.9 %.0f max %.0f; step us p50 %.0f p99 %.0f max %.0f; "
                "overruns %lld (%.1f per minute), steps skipped %lld; commands accepted %lld, "
                "rejected %lld, timeouts %lld\n",
                pacing_.run_s, static_cast<unsigned long long>(s.cycles), s.sim_time, l[1], l[2],
                l[3], l[4], t[1], t[2], t[4], static_cast<long long>(s.overruns),
                s.overruns / minutes, static_cast<long long>(s.skipped),
                static_cast<long long>(s.receiver.count(Receipt::kAccepted)),
                static_cast<long long>(s.receiver.rejected()), static_cast<long long>(s.timeouts));
    std::fflush(stdout);
  }

 private:
  // ---- the simulation thread -----------------------------------------------------------------
  void setUpThread() {
    const odd::common::ThreadReport r = odd::common::setUpThread(np_.node.realtime_priority, -1);
    if (!r.notes.empty()) {
      ROS_WARN("physics_node: %sstepping without all of it", r.notes.c_str());
    }
  }

  // The simulation thread: StandinLoop on the socket; the services' work between steps, the
  // snapshot for ROS after them.
  void simLoop() {
    setUpThread();
    odd::common::MonotonicClock clock;
    std::optional<sockaddr_in> bridge;
    if (!np_.node.bridge_address.empty()) {
      bridge = odd::common::udpAddress(np_.node.bridge_address, np_.node.bridge_port);
    }
    odd::common::UdpLink link = odd::common::UdpLink::answering(socket_.fd(), bridge);
    odd::physics::StandinLoop loop(standin_, clock, link,
                                   static_cast<std::int64_t>(np_.node.max_lag * 1e9));
    const odd::physics::StandinLoop::Hooks hooks{
        [this](PlcStandin&) { runRequests(); },
        [this](const PlcStandin& s, const odd::physics::Pacing& p) {
          if (!s.robot().healthy() && !fault_logged_) {
            fault_logged_ = true;  // once per fault
            ROS_ERROR("physics_node: the model faulted (%s): the PLC reports FAULT; call "
                      "~reset_pose",
                      s.robot().fault().c_str());
          }
          pacing_ = p;
          publish(s);
        }};
    while (running_) loop.once(hooks);
    run_lateness_ = loop.runLateness().percentiles();
    run_step_time_ = loop.runStepTime().percentiles();
  }

  // Hands the state to ROS without waiting: when the publisher holds the lock, the next step's
  // state goes instead.
  void publish(const PlcStandin& s) {
    std::unique_lock<std::mutex> lock(snapshot_mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return;
    Snapshot& o = snapshot_;
    const odd::physics::OdeRobot& r = s.robot();
    o.q = r.configuration();
    o.qd = r.rates();
    o.contacts = r.contacts();
    o.torque = s.torque();
    o.sim_time = r.time();
    o.healthy = r.healthy();
    o.paused = s.paused();
    o.receiver = s.plc().counters();
    o.timeouts = s.plc().timeouts();
    o.status = s.plc().status();
    o.session = s.plc().session();
    o.bridge_session = s.plc().lastCommand().session;
    o.cycles = s.cycles();
    o.replies = s.replies();
    o.dropped = s.dropped();
    o.corrupted = s.corrupted();
    o.skipped = pacing_.skipped;
    o.overruns = pacing_.overruns;
    o.lateness_us = pacing_.lateness_us;
    o.step_us = pacing_.step_us;
    o.window = pacing_.window_s;
    o.real_time_factor = pacing_.real_time_factor;
  }

  // A service's work, done by the simulation thread between steps; the caller waits for it.
  using Request = std::function<std::string(PlcStandin&)>;  // an error message, or ""
  std::string call(Request r) {
    std::promise<std::string> done;
    std::future<std::string> result = done.get_future();
    {
      std::lock_guard<std::mutex> lock(request_mutex_);
      requests_.push_back({std::move(r), std::move(done)});
    }
    if (result.wait_for(std::chrono::seconds(2)) != std::future_status::ready) {
      return "the simulation thread did not answer within 2 s";
    }
    return result.get();
  }
  void runRequests() {
    std::unique_lock<std::mutex> lock(request_mutex_, std::try_to_lock);
    if (!lock.owns_lock() || requests_.empty()) return;
    for (auto& [work, done] : requests_) {
      try {
        done.set_value(work(standin_));
      } catch (const odd::config::Error& e) {
        done.set_value(e.what());
      }
    }
    requests_.clear();
  }
  template <typename Response>
  bool answer(Response& res, const std::string& error, const std::string& ok) {
    res.success = error.empty();
    res.message = error.empty() ? ok : error;
    if (!error.empty()) ROS_WARN("physics_node: %s", error.c_str());
    return true;
  }

  bool onApplyForce(offset_diff_drive::ApplyForce::Request& req,
                    offset_diff_drive::ApplyForce::Response& res) {
    odd::physics::TimedForce f;
    if (!odd::physics::bodyFromString(req.body, &f.body)) {
      return answer(res, "apply_force: no body '" + req.body + "' (chassis, left_wheel, "
                         "right_wheel, platform, caster_fork, caster_wheel)", "");
    }
    f.force = Vec3(req.force.x, req.force.y, req.force.z);
    f.offset = Vec3(req.offset.x, req.offset.y, req.offset.z);
    f.duration = req.duration;
    return answer(res, call([f](PlcStandin& s) {
                    s.applyForce(f);
                    return std::string();
                  }),
                  "applying " + std::to_string(f.force.norm()) + " N to the " + req.body +
                      " for " + std::to_string(f.duration) + " s");
  }
  bool onResetPose(offset_diff_drive::ResetPose::Request& req,
                   offset_diff_drive::ResetPose::Response& res) {
    const Configuration c = Configuration::fromPose(req.x, req.y, req.theta_p, req.theta_c, req.beta);
    const std::string error = call([c, this](PlcStandin& s) {
      s.resetPose(c);
      fault_logged_ = false;
      return std::string();
    });
    return answer(res, error, "at rest at the pose; the PLC's FAULT, if latched, clears on RESET");
  }
  bool onAddPatch(offset_diff_drive::AddFrictionPatch::Request& req,
                  offset_diff_drive::AddFrictionPatch::Response& res) {
    odd::FrictionPatch f;
    f.x_min = req.x_min;
    f.x_max = req.x_max;
    f.y_min = req.y_min;
    f.y_max = req.y_max;
    f.mu_rolling = req.mu_rolling;
    f.mu_lateral = req.mu_lateral;
    return answer(res, call([f](PlcStandin& s) {
                    s.addPatch(f);
                    return std::string();
                  }),
                  "patch added");
  }
  bool onPause(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    return answer(res, call([](PlcStandin& s) {
                    s.setPaused(true);
                    return std::string();
                  }),
                  "paused: the PLC answers, the robot does not move");
  }
  bool onResume(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    return answer(res, call([](PlcStandin& s) {
                    s.setPaused(false);
                    return std::string();
                  }),
                  "resumed");
  }

  // ---- ROS outputs ---------------------------------------------------------------------------
  Snapshot snapshot() {
    std::lock_guard<std::mutex> lock(snapshot_mutex_);
    return snapshot_;
  }

  void onPublish(const ros::TimerEvent&) {
    const Snapshot s = snapshot();
    logStatusEdges(s.status);
    const ros::Time now = ros::Time::now();
    const double theta = s.q.q[odd::kThetaP];
    nav_msgs::Odometry o;
    o.header.stamp = now;
    o.header.frame_id = np_.node.world_frame;
    o.child_frame_id = np_.node.base_frame;
    o.pose.pose.position.x = s.q.q[odd::kX];
    o.pose.pose.position.y = s.q.q[odd::kY];
    o.pose.pose.orientation = yawQuaternion(theta);
    // The twist in the child frame, as nav_msgs/Odometry says.
    const double c = std::cos(theta), sn = std::sin(theta);
    o.twist.twist.linear.x = c * s.qd[odd::kX] + sn * s.qd[odd::kY];
    o.twist.twist.linear.y = -sn * s.qd[odd::kX] + c * s.qd[odd::kY];
    o.twist.twist.angular.z = s.qd[odd::kThetaP];
    odom_pub_.publish(o);
    if (np_.node.publish_tf) {
      geometry_msgs::TransformStamped tf;
      tf.header = o.header;
      tf.child_frame_id = np_.node.base_frame;
      tf.transform.translation.x = o.pose.pose.position.x;
      tf.transform.translation.y = o.pose.pose.position.y;
      tf.transform.rotation = o.pose.pose.orientation;
      tf_.sendTransform(tf);
    }
    offset_diff_drive::Contacts m;
    m.header = o.header;
    static const char* kNames[] = {"left_wheel", "right_wheel", "caster_wheel"};
    for (int i = 0; i < 3; ++i) {
      const odd::physics::Contact& k = s.contacts[i];
      offset_diff_drive::WheelContact w;
      w.name = kNames[i];
      w.lifted = k.lifted;
      w.point.x = k.point.x();
      w.point.y = k.point.y();
      w.normal_force = k.normal_force;
      w.rolling_force = k.rolling_force;
      w.lateral_force = k.lateral_force;
      w.rolling_slip = k.rolling_slip;
      w.lateral_slip = k.lateral_slip;
      w.mu_rolling = k.mu_rolling;
      w.mu_lateral = k.mu_lateral;
      w.traction_use = k.tractionUse();
      m.contacts.push_back(w);
    }
    contacts_pub_.publish(m);
  }

  // The PLC's drive state in the log, a line per edge (seen at publish_rate): when the bridge
  // enabled or disabled the drives, when TIMEOUT or FAULT latched and cleared.
  void logStatusEdges(std::uint32_t status) {
    using namespace odd::link;
    const std::uint32_t changed = status ^ status_logged_;
    status_logged_ = status;
    if (changed & kStatusTimeout) {
      if (status & kStatusTimeout) {
        ROS_WARN("physics_node: TIMEOUT: no valid command in time; stopping on its own ramp");
      } else {
        ROS_INFO("physics_node: TIMEOUT cleared");
      }
    }
    if (changed & kStatusFault) {
      if (status & kStatusFault) {
        ROS_ERROR("physics_node: FAULT latched");
      } else {
        ROS_INFO("physics_node: FAULT cleared");
      }
    }
    if ((changed & kStatusEnabled) && !(status & (kStatusTimeout | kStatusFault))) {
      ROS_INFO("physics_node: drives %s by the bridge's frames",
               (status & kStatusEnabled) ? "enabled" : "disabled");
    }
  }

  using Status = diagnostic_updater::DiagnosticStatusWrapper;
  void diagPacing(Status& st) {
    const Snapshot s = snapshot();
    st.add("real-time factor", s.real_time_factor);
    st.add("window [s]", s.window);
    st.add("lateness p50 [us]", s.lateness_us[1]);
    st.add("lateness p99 [us]", s.lateness_us[2]);
    st.add("lateness max [us]", s.lateness_us[4]);
    st.add("step time p50 [us]", s.step_us[1]);
    st.add("step time p99 [us]", s.step_us[2]);
    st.add("step time max [us]", s.step_us[4]);
    st.add("overruns", s.overruns);
    st.add("steps skipped", s.skipped);
    const bool skipping = s.skipped > skipped_seen_;
    skipped_seen_ = s.skipped;
    if (s.paused) {
      st.summary(Status::OK, "paused");
    } else if (skipping || s.real_time_factor < 0.95) {
      st.summaryf(Status::WARN, "behind the wall clock: real-time factor %.2f", s.real_time_factor);
    } else {
      st.summaryf(Status::OK, "real time (factor %.3f)", s.real_time_factor);
    }
  }
  void diagProtocol(Status& st) {
    const Snapshot s = snapshot();
    for (int r = 0; r < odd::link::kReceiptCount; ++r) {
      st.add(odd::link::toString(static_cast<Receipt>(r)), s.receiver.by_receipt[r]);
    }
    st.add("bridge sessions", s.receiver.sessions);
    st.add("sequence gaps", s.receiver.sequence_gaps);
    st.add("timeouts", s.timeouts);
    st.addf("PLC session", "0x%08x", s.session);
    st.addf("bridge session", "0x%08x", s.bridge_session);
    st.addf("status", "0x%x", s.status);
    st.add("cycles", s.cycles);
    st.add("replies", s.replies);
    st.add("replies dropped (injected)", s.dropped);
    st.add("replies corrupted (injected)", s.corrupted);
    if (s.status & odd::link::kStatusFault) {
      st.summary(Status::ERROR, "FAULT latched (clears on RESET once the cause is gone)");
    } else if (s.status & odd::link::kStatusTimeout) {
      st.summary(Status::WARN, "TIMEOUT latched: no valid command in time");
    } else if (s.receiver.count(Receipt::kAccepted) == 0) {
      st.summary(Status::WARN, "no command from the bridge yet");
    } else {
      st.summary(Status::OK,
                 (s.status & odd::link::kStatusEnabled) ? "enabled, following" : "drives disabled");
    }
  }
  void diagModel(Status& st) {
    const Snapshot s = snapshot();
    st.add("simulated time [s]", s.sim_time);
    static const char* kNames[] = {"left", "right", "caster"};
    double use = 0;
    for (int i = 0; i < 3; ++i) {
      st.addf(std::string(kNames[i]) + " normal load [N]", "%.1f%s", s.contacts[i].normal_force,
              s.contacts[i].lifted ? " (lifted)" : "");
      use = std::max(use, s.contacts[i].tractionUse());
    }
    st.add("traction use max", use);
    st.addf("torques [N m]", "%.3f %.3f %.3f", s.torque[0], s.torque[1], s.torque[2]);
    if (!s.healthy) {
      st.summary(Status::ERROR, "the model faulted: call ~reset_pose");
    } else if (s.paused) {
      st.summary(Status::OK, "paused");
    } else {
      st.summary(Status::OK, "running");
    }
  }

  NodeParams np_;
  PlcStandin standin_;  // the simulation thread's (requests reach it through runRequests)
  odd::common::UdpSocket socket_;
  std::atomic<bool> running_{true};
  std::thread sim_thread_;
  odd::physics::Pacing pacing_;  // the simulation thread's
  odd::link::Percentiles run_lateness_{}, run_step_time_{};  // [us] of the whole run, at its end
  std::atomic<bool> fault_logged_{false};
  std::uint32_t status_logged_ = 0;  // the publish timer's
  std::mutex snapshot_mutex_;
  Snapshot snapshot_;
  std::mutex request_mutex_;
  std::vector<std::pair<Request, std::promise<std::string>>> requests_;
  ros::Publisher odom_pub_, contacts_pub_;
  std::vector<ros::ServiceServer> services_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  diagnostic_updater::Updater updater_;
  ros::Timer publish_timer_, diag_timer_;
  std::int64_t skipped_seen_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  ros::init(argc, argv, "physics_node");
  ros::NodeHandle nh, pnh("~");
  int code = 0;
  const auto node = odd::nodes::makeNode<PhysicsNode>("physics_node", nh, pnh, &code);
  if (!node) return code;
  ros::AsyncSpinner spinner(2);  // timers and services; the simulation thread is the node's own
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
