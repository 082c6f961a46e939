// What the rostests share when they watch the stack from outside: LCM handled on a thread of
// its own, waiting for a condition on wall time, and an operator's cmd_vel at 50 Hz. Each test
// keeps its own handlers and state (what it looks at differs).
#pragma once

#include <geometry_msgs/Twist.h>
#include <ros/ros.h>

#include <atomic>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <mutex>
#include <thread>

namespace odd_test {

/// The stack's LCM URL (config/bridge.yaml, drive.yaml); the tests run in a private network
/// namespace, so the multicast stays on its loopback.
constexpr const char* kLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// An LCM instance whose messages are handled on a thread of its own from start() until the
/// object is destroyed. Declare it after everything its handlers touch, so that it stops first.
class LcmThread {
 public:
  LcmThread() : lcm_(kLcmUrl) {}
  ~LcmThread() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
  }
  LcmThread(const LcmThread&) = delete;
  LcmThread& operator=(const LcmThread&) = delete;

  lcm::LCM& lcm() { return lcm_; }
  /// Starts handling, once the subscriptions are made.
  void start() {
    thread_ = std::thread([this] {
      while (running_) lcm_.handleTimeout(20);
    });
  }

 private:
  lcm::LCM lcm_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

/// Polls pred every 10 ms for up to `seconds` of wall time; true as soon as pred is. With a
/// mutex, pred runs with it held; without, pred locks what it reads itself.
inline bool waitFor(double seconds, const std::function<bool()>& pred,
                    std::mutex* mutex = nullptr) {
  auto check = [&] {
    if (!mutex) return pred();
    std::lock_guard<std::mutex> lock(*mutex);
    return pred();
  };
  for (ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
       ros::WallTime::now() < end; ros::WallDuration(0.01).sleep()) {
    if (check()) return true;
  }
  return check();
}

/// Publishes the twist (vx, vy, wz) on pub at 50 Hz for `seconds`, as a joystick node does.
inline void publishTwist(ros::Publisher& pub, double vx, double vy, double wz, double seconds) {
  geometry_msgs::Twist t;
  t.linear.x = vx;
  t.linear.y = vy;
  t.angular.z = wz;
  ros::Rate r(50);
  for (ros::Time end = ros::Time::now() + ros::Duration(seconds); ros::Time::now() < end;) {
    pub.publish(t);
    r.sleep();
  }
}

}  // namespace odd_test
