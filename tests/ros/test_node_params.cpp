// Every node with parameters it must refuse, as a user would set them (a YAML file loaded into
// the node's private namespace, or `_name:=value`): a malformed compensation band or friction
// patch (unknown key, missing key, wrong type), a value out of range, one the robot forbids.
// Each must stop the node with exit code 2 and a message naming the key; none may abort (issue
// 19: a band typo threw ros::InvalidNameException out of main()). Unknown top-level keys start
// the node with a warning naming them, and diff_drive_controller's equivalent. Run by
// tests/ros/netns_run.sh with a roscore of its own.
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_srvs/SetBool.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "process.h"

namespace {

using odd::test::Process;

const std::string kParams = std::string(ODD_SOURCE_DIR) + "/config/params/moby.yaml";

std::string log(const std::string& name) {
  return "/tmp/odd_node_params_" + name + ".log";
}

struct Outcome {
  int code;  // -1: still running after the wait (it started)
  std::string output;
};

// Runs `node` as /name with the private parameters in `yaml` (loaded with rosparam) and the
// command-line arguments; waits up to `seconds` for it to exit, then stops it.
Outcome run(const std::string& node, const std::string& name, const std::string& yaml,
            std::vector<std::string> args = {}, double seconds = 15.0) {
  ros::param::del("/" + name);
  const std::string file = "/tmp/odd_node_params_" + name + ".yaml";
  std::ofstream(file) << "params_file: " << kParams << "\n" << yaml << "\n";
  EXPECT_EQ(std::system(("rosparam load " + file + " /" + name).c_str()), 0);
  std::vector<std::string> argv = {std::string(ODD_DEVEL_BIN) + "/" + node, "__name:=" + name};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, log(name));
  Outcome o{p.wait(seconds), ""};
  if (o.code == -1) {
    p.signal(SIGINT, true);
    p.wait(10.0);
  }
  o.output = p.output();
  return o;
}

void expectRefused(const Outcome& o, const std::string& words) {
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find(words), std::string::npos) << "the message should say: " << words
                                                     << "\n" << o.output;
  EXPECT_EQ(o.output.find("terminate called"), std::string::npos) << o.output;
}

TEST(NodeParams, MalformedBandsStopDriveNodeAndMarkersNodeNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"compensation_bands: [{speed_min: 0.0, offset_min: -25.0, offset_max_deg: 25.0}]",
       "unknown key 'compensation_bands[0]/offset_min'"},
      {"compensation_bands: [{speed_min: 0.0, offset_max_deg: 25.0}]",
       "missing key 'compensation_bands[0]/offset_min_deg'"},
      {"compensation_bands: [{offset_min_deg: minus, offset_max_deg: 25.0}]",
       "'compensation_bands[0]/offset_min_deg' = minus must be a number"},
      {"compensation_bands: [{offset_min_deg: 30.0, offset_max_deg: 20.0}]",
       "'offset_min_deg' = 30 deg must not exceed 'offset_max_deg' = 20 deg"},
  };
  int i = 0;
  for (const auto& [yaml, words] : cases) {
    SCOPED_TRACE(yaml);
    expectRefused(run("drive_node", "bad_drive" + std::to_string(i), yaml), words);
    expectRefused(run("markers_node", "bad_markers" + std::to_string(i), yaml), words);
    ++i;
  }
}

TEST(NodeParams, MalformedPatchesStopPhysicsNodeNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"patches: [{x_min: 0, x_max: 1, y_min: 0, y_max: 1, mu: 0.1}]", "unknown key 'patches[0]/mu'"},
      {"patches: [{x_min: 0, x_max: 1, y_min: 0, mu_rolling: 0.1}]", "missing key 'patches[0]/y_max'"},
      {"patches: [{x_min: 0, x_max: [1], y_min: 0, y_max: 1, mu_rolling: 0.1}]",
       "'patches[0]/x_max' = [1] must be a number"},
      {"patches: {x_min: 0}", "'patches' = {x_min: 0} must be a list"},
  };
  int i = 0;
  for (const auto& [yaml, words] : cases) {
    SCOPED_TRACE(yaml);
    expectRefused(run("physics_node", "bad_physics" + std::to_string(i), yaml + "\nport: 31700"),
                  words);
    ++i;
  }
}

// Values out of range, or beyond what the robot can do, in the YAML and on the command line.
TEST(NodeParams, ValuesOutOfRangeStopTheNodeNamingThem) {
  expectRefused(run("drive_node", "range_drive", "cmd_vel_timeout: -1.0"),
                "'cmd_vel_timeout' = -1 is out of range");
  expectRefused(run("drive_node", "range_drive2", "", {"_publish_rate:=0.5"}),
                "'publish_rate' = 0.5 is out of range");
  expectRefused(run("drive_node", "range_drive4", "lcm_url: \"udpm://239.255.76.67:7667?ttl=256\""),
                "'lcm_url' = udpm://239.255.76.67:7667?ttl=256 must be "
                "udpm://GROUP:PORT[?ttl=N&recv_buf_size=B]: "
                "ttl '256' must be an integer in [0, 255]");
  expectRefused(run("drive_node", "range_drive3", "wheel_speed_max: 100.0"),
                "'wheel_speed_max' = 100 rad/s is above the parameter set moby's 30 rad/s");
  expectRefused(run("planner_node", "range_planner", "v_max: 50.0"),
                "'v_max' = 50 is out of range");
  expectRefused(run("planner_node", "range_planner2", "strategy: C"),
                "'strategy' = C must be one of A, B");
  expectRefused(run("physics_node", "range_physics", "drop_fraction: 2.0\nport: 31701"),
                "'drop_fraction' = 2 is out of range");
  expectRefused(run("markers_node", "range_markers", "region_radius: 0"),
                "'region_radius' = 0 is out of range");
}

// Issue 16: cmd_vel_timeout 20 (diff_drive_controller's own test value) was clamped to 10 by
// dynamic_reconfigure. It is in range, so the node starts with it. Unknown keys are warned
// about, naming diff_drive_controller's equivalent.
TEST(NodeParams, AnInRangeValueIsKeptAndUnknownKeysAreWarnedAbout) {
  const Outcome o = run("drive_node", "good_drive",
                        "cmd_vel_timeout: 20.0\ncompensaton_gain: 1.0\nodom_frame_id: odom\n"
                        "linear: {x: {max_velocity: 0.2}}",
                        {}, 4.0);
  EXPECT_EQ(o.code, -1) << "drive_node did not keep running\n" << o.output;
  EXPECT_NE(o.output.find("unknown parameter /good_drive/compensaton_gain ignored"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("/good_drive/odom_frame_id ignored: diff_drive_controller's name; "
                          "here it is odom_frame"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("/good_drive/linear/x/max_velocity"), std::string::npos) << o.output;
}

// Issue 19: ~enable answered success with no PLC anywhere. Without a plc_bridge (no status on
// LCM) enabling is refused, saying why, and the drive stays disabled; disabling succeeds.
TEST(NodeParams, EnablingWithoutALinkIsRefusedSayingWhy) {
  const std::string name = "lonely_drive";
  ros::param::del("/" + name);
  ros::param::set("/" + name + "/params_file", kParams);
  ros::param::set("/" + name + "/start_enabled", false);
  Process p({std::string(ODD_DEVEL_BIN) + "/drive_node", "__name:=" + name}, log(name));
  ASSERT_TRUE(ros::service::waitForService("/" + name + "/enable", ros::Duration(15)))
      << p.output();
  std_srvs::SetBool on;
  on.request.data = true;
  ASSERT_TRUE(ros::service::call("/" + name + "/enable", on));
  EXPECT_FALSE(on.response.success);
  EXPECT_NE(on.response.message.find("not enabled: no status from plc_bridge"), std::string::npos)
      << on.response.message;
  std_srvs::SetBool off;
  off.request.data = false;
  ASSERT_TRUE(ros::service::call("/" + name + "/enable", off));
  EXPECT_TRUE(off.response.success) << off.response.message;
  p.signal(SIGINT, true);
  EXPECT_EQ(p.wait(10.0), 0) << p.output();
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  setenv("ROS_MASTER_URI", "http://localhost:11321", 1);
  Process roscore({"roscore", "-p", "11321"}, log("roscore"));
  ros::init(argc, argv, "test_node_params", ros::init_options::NoSigintHandler);
  // Up to 30 s: on a cold, noisy VM rosmaster has taken more than 10 to answer.
  for (int i = 0; i < 300 && !ros::master::check(); ++i) ros::WallDuration(0.1).sleep();
  if (!ros::master::check()) {
    std::fprintf(stderr, "test_node_params: roscore did not start:\n%s\n",
                 odd::test::readFile(log("roscore")).c_str());
    return 1;
  }
  const int r = RUN_ALL_TESTS();
  ros::shutdown();
  return r;
}
