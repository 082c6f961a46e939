// The launch files as a user runs them: roscore, sim.launch and record.launch while the robot
// drives a pull turn, then replay.launch on the recorded bag; markers_node must publish from the
// bag the same markers as it did live (recorded with markers:=true, they replay on
// /markers_recorded). A bag recorded with the defaults has no /markers and replays with them.
// Run by tests/ros/netns_run.sh, so roscore and LCM stay in a private network namespace.
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>

#include "process.h"

namespace {

using odd::test::Process;

const std::string kBag = "/tmp/odd_replay_test";
const std::string kPlainBag = "/tmp/odd_replay_test_plain";  // record.launch's defaults

std::string log(const std::string& name) {
  return "/tmp/odd_replay_" + name + ".log";
}

bool sameMarkers(const visualization_msgs::MarkerArray& a, const visualization_msgs::MarkerArray& b,
                 std::string* why) {
  if (a.markers.size() != b.markers.size()) {
    *why = "marker count";
    return false;
  }
  for (size_t i = 0; i < a.markers.size(); ++i) {
    const auto &x = a.markers[i], &y = b.markers[i];
    if (x.ns != y.ns || x.id != y.id || x.type != y.type || x.header.frame_id != y.header.frame_id ||
        x.points.size() != y.points.size() || x.color.r != y.color.r || x.color.g != y.color.g ||
        x.color.a != y.color.a) {
      *why = "marker " + x.ns;
      return false;
    }
    for (size_t k = 0; k < x.points.size(); ++k) {
      if (x.points[k].x != y.points[k].x || x.points[k].y != y.points[k].y) {
        *why = "a point of " + x.ns;
        return false;
      }
    }
  }
  return true;
}

TEST(Replay, ABagReplaysWithTheSameMarkersAsLive) {
  ros::NodeHandle nh;
  std::remove((kBag + ".bag").c_str());
  std::remove((kPlainBag + ".bag").c_str());
  // Live: the stack and the recorder.
  auto sim = std::make_unique<Process>(
      std::vector<std::string>{"roslaunch", "offset_diff_drive", "sim.launch", "plc_port:=31541",
                               "bridge_port:=31542"},
      log("sim"));
  ros::WallDuration(4.0).sleep();
  auto rec = std::make_unique<Process>(
      std::vector<std::string>{"roslaunch", "offset_diff_drive", "record.launch", "bag:=" + kBag,
                               "markers:=true"},
      log("record"));
  auto plain = std::make_unique<Process>(
      std::vector<std::string>{"env", "ROS_NAMESPACE=plain", "roslaunch", "offset_diff_drive",
                               "record.launch", "bag:=" + kPlainBag},
      log("record_plain"));
  ros::Publisher cmd = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  // Recording begins when rosbag has subscribed (drive_node is the other subscriber): roslaunch
  // took from 1 to 5 s to get there on this VM, so the test waits for it rather than a time.
  for (int i = 0; i < 300 && cmd.getNumSubscribers() < 3; ++i) ros::WallDuration(0.1).sleep();
  ASSERT_GE(cmd.getNumSubscribers(), 3u) << "rosbag record never subscribed\n" << rec->output()
                                         << plain->output();
  ros::WallDuration(0.5).sleep();  // its other subscriptions
  geometry_msgs::Twist t;  // the chassis starts at theta_c = 0: pulling is along -x
  t.linear.x = -0.15;
  t.linear.y = 0.05;
  t.angular.z = 0.2;
  ros::WallRate r(50);
  for (int i = 0; i < 200; ++i, r.sleep()) cmd.publish(t);
  cmd.publish(geometry_msgs::Twist());
  ros::WallDuration(1.0).sleep();
  rec->signal(SIGINT, /*group=*/true);  // rosbag closes the bag on SIGINT
  plain->signal(SIGINT, true);
  EXPECT_EQ(rec->wait(15.0), 0) << rec->output();
  EXPECT_EQ(plain->wait(15.0), 0) << plain->output();
  sim->signal(SIGINT, true);
  EXPECT_NE(sim->wait(20.0), -1) << "sim.launch did not stop";
  ASSERT_EQ(std::system(("rosbag info " + kBag + ".bag > " + log("info")).c_str()), 0);
  const std::string info = odd::test::readFile(log("info"));
  EXPECT_NE(info.find("/chassis_state"), std::string::npos) << info;
  EXPECT_NE(info.find("/markers"), std::string::npos) << info;
  ASSERT_EQ(std::system(("rosbag info " + kPlainBag + ".bag > " + log("info_plain")).c_str()), 0);
  const std::string plain_info = odd::test::readFile(log("info_plain"));
  EXPECT_NE(plain_info.find("/chassis_state"), std::string::npos) << plain_info;
  EXPECT_EQ(plain_info.find("/markers"), std::string::npos) << plain_info;

  // Replay: markers_node draws from the bag's chassis_state; the live markers come back on
  // /markers_recorded. Pair them by stamp.
  std::mutex m;
  std::map<std::uint64_t, visualization_msgs::MarkerArray> live, replayed;
  auto key = [](const visualization_msgs::MarkerArray& a) {
    return a.markers.empty() ? 0 : a.markers.front().header.stamp.toNSec();
  };
  auto s1 = nh.subscribe<visualization_msgs::MarkerArray>(
      "markers_recorded", 100, [&](const visualization_msgs::MarkerArray::ConstPtr& a) {
        std::lock_guard<std::mutex> l(m);
        live[key(*a)] = *a;
      });
  auto s2 = nh.subscribe<visualization_msgs::MarkerArray>(
      "markers", 100, [&](const visualization_msgs::MarkerArray::ConstPtr& a) {
        std::lock_guard<std::mutex> l(m);
        replayed[key(*a)] = *a;
      });
  Process replay({"roslaunch", "offset_diff_drive", "replay.launch", "bag:=" + kBag + ".bag",
                  "rviz:=false"},
                 log("replay"));
  ros::WallDuration(14.0).sleep();  // the bag is about 7 s long, played after a 1 s delay
  replay.signal(SIGINT, true);
  EXPECT_NE(replay.wait(20.0), -1);
  std::lock_guard<std::mutex> l(m);
  ASSERT_GT(live.size(), 100u) << odd::test::readFile(log("replay"));
  int matched = 0, same = 0;
  std::string why;
  for (const auto& [stamp, a] : live) {
    const auto it = replayed.find(stamp);
    if (it == replayed.end()) continue;
    ++matched;
    if (sameMarkers(a, it->second, &why)) {
      ++same;
    } else {
      ADD_FAILURE() << "markers at " << stamp << " differ: " << why;
      break;
    }
  }
  std::printf("replay: %zu live marker arrays, %d replayed at the same stamps, %d identical\n",
              live.size(), matched, same);
  EXPECT_GT(matched, 0.9 * live.size());
  EXPECT_EQ(same, matched);
}

// The bag of record.launch's defaults (recorded beside the other above) replays with markers.
TEST(Replay, ABagWithoutMarkersReplaysWithThem) {
  ros::NodeHandle nh;
  std::mutex m;
  int arrays = 0;
  auto s = nh.subscribe<visualization_msgs::MarkerArray>(
      "markers", 100, [&](const visualization_msgs::MarkerArray::ConstPtr& a) {
        std::lock_guard<std::mutex> l(m);
        arrays += !a->markers.empty();
      });
  Process replay({"roslaunch", "offset_diff_drive", "replay.launch", "bag:=" + kPlainBag + ".bag",
                  "rviz:=false"},
                 log("replay_plain"));
  ros::WallDuration(14.0).sleep();
  replay.signal(SIGINT, true);
  EXPECT_NE(replay.wait(20.0), -1);
  std::lock_guard<std::mutex> l(m);
  EXPECT_GT(arrays, 100) << odd::test::readFile(log("replay_plain"));
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // Our own master, inside the namespace that netns_run.sh made.
  setenv("ROS_MASTER_URI", "http://localhost:11311", 1);
  Process roscore({"roscore", "-p", "11311"}, log("roscore"));
  ros::WallDuration(0.5).sleep();
  ros::init(argc, argv, "test_replay", ros::init_options::NoSigintHandler);
  // Up to 30 s: on a cold, noisy VM rosmaster has taken more than 10 to answer.
  for (int i = 0; i < 300 && !ros::master::check(); ++i) ros::WallDuration(0.1).sleep();
  if (!ros::master::check()) {
    std::fprintf(stderr, "test_replay: roscore did not start:\n%s\n",
                 odd::test::readFile(log("roscore")).c_str());
    return 1;
  }
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int r = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  roscore.signal(SIGINT, true);
  roscore.wait(10.0);
  return r;
}
