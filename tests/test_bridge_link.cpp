// plc_bridge and plc_emulator as separate processes, LCM in this one, all inside a private
// network namespace (DESIGN.md section 10): commands reach the PLC and feedback comes back,
// stale commands ramp to zero, faulty frames are counted, lost feedback is a fault, SIGTERM
// ends with zero frames and a disable.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"

extern char** environ;

namespace {

std::string g_netns_error;  // empty when the private namespace is up
constexpr double kPeriodMs = 4.0;
const char* kLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

std::int64_t nowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string tmp(const std::string& name) {
  return "/tmp/odd_link_" + name;
}

// A child process with its output in a log file; killed if still running at the end.
class Process {
 public:
  Process(std::vector<std::string> args, const std::string& log) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Process() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  void signal(int s) { ::kill(pid_, s); }
  /// Exit code, or -1 if it did not exit within `seconds` (then it is killed).
  int wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
};

// The commands the emulator accepted, from its --record file.
struct Recorded {
  std::int64_t t;
  std::uint32_t seq, flags;
  double v[3];
};

std::vector<Recorded> readRecord(const std::string& file) {
  std::vector<Recorded> out;
  std::ifstream in(file);
  Recorded r;
  long long t;
  while (in >> t >> r.seq >> r.flags >> r.v[0] >> r.v[1] >> r.v[2]) {
    r.t = t;
    out.push_back(r);
  }
  return out;
}

// This process's side of LCM: publishes commands, collects feedback and status.
class Client {
 public:
  Client() : lcm_(kLcmUrl) {
    lcm_.subscribe("ODD_AXIS_FEEDBACK", &Client::onFeedback, this);
    lcm_.subscribe("ODD_BRIDGE_STATUS", &Client::onStatus, this);
  }
  bool good() { return lcm_.good(); }
  void onFeedback(const lcm::ReceiveBuffer*, const std::string&,
                  const odd_lcm::axis_feedback_t* m) {
    feedback.push_back(*m);
  }
  void onStatus(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::bridge_status_t* m) {
    status = *m;
    ++statuses;
  }
  void command(double left, double right, double platform, int flags = 1) {
    odd_lcm::axis_command_t c;
    c.utime = nowNs() / 1000;
    c.sequence = ++seq_;
    c.wheel_left = left;
    c.wheel_right = right;
    c.platform = platform;
    c.flags = flags;
    lcm_.publish("ODD_AXIS_COMMAND", &c);
  }
  /// Handles LCM for `seconds`, calling `each` every 10 ms (e.g. to keep commanding).
  void spin(double seconds, const std::function<void()>& each = {}) {
    const std::int64_t end = nowNs() + static_cast<std::int64_t>(seconds * 1e9);
    std::int64_t next = nowNs();
    while (nowNs() < end) {
      if (each && nowNs() >= next) {
        each();
        next += 10'000'000;
      }
      lcm_.handleTimeout(2);
    }
  }
  /// Spins until pred() holds or `seconds` pass; returns pred().
  bool until(double seconds, const std::function<bool()>& pred,
             const std::function<void()>& each = {}) {
    const std::int64_t end = nowNs() + static_cast<std::int64_t>(seconds * 1e9);
    while (nowNs() < end && !pred()) spin(0.01, each);
    return pred();
  }

  std::vector<odd_lcm::axis_feedback_t> feedback;
  odd_lcm::bridge_status_t status{};
  int statuses = 0;

 private:
  lcm::LCM lcm_;
  std::int64_t seq_ = 0;
};

// One emulator and one bridge on fresh ports.
struct Link {
  explicit Link(const std::string& name, std::vector<std::string> emulator_flags = {})
      : record(tmp(name + ".rec")) {
    static int port = 31000;
    port += 10;
    std::vector<std::string> em = {
        PLC_EMULATOR_BIN, "--port",         std::to_string(port),    "--record",
        record,           "--foreign-port", std::to_string(port + 5)};
    em.insert(em.end(), emulator_flags.begin(), emulator_flags.end());
    emulator = std::make_unique<Process>(em, tmp(name + "_emulator.log"));
    bridge = std::make_unique<Process>(
        std::vector<std::string>{PLC_BRIDGE_BIN, "--config", BRIDGE_CONFIG, "--plc-port",
                                 std::to_string(port), "--local-port", std::to_string(port + 1),
                                 "--command-timeout", "0.2", "--feedback-timeout", "0.2",
                                 "--priority", "20"},
        tmp(name + "_bridge.log"));
  }
  std::string record;
  std::unique_ptr<Process> emulator, bridge;
};

class BridgeLink : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!g_netns_error.empty()) GTEST_SKIP() << "no private network namespace: " << g_netns_error;
    ASSERT_TRUE(client.good());
  }
  // Waits for the bridge's first status, commanding meanwhile.
  void waitUp(Link& l, double left = 0.0) {
    ASSERT_TRUE(l.emulator->started() && l.bridge->started());
    ASSERT_TRUE(client.until(
        5.0, [&] { return client.statuses > 0; }, [&] { client.command(left, left, 0.0); }))
        << "no status from plc_bridge";
  }
  Client client;
};

TEST_F(BridgeLink, CommandsReachThePlcWithinAPeriodAndFeedbackComesBack) {
  Link l("reach");
  waitUp(l);
  std::vector<std::pair<double, std::int64_t>> published;
  for (int i = 1; i <= 25; ++i) {
    const double v = 0.1 * i;
    published.push_back({v, nowNs()});
    client.command(v, -v, 0.5 * v);
    client.spin(0.04, [&] { client.command(v, -v, 0.5 * v); });
  }
  const std::vector<Recorded> rec = readRecord(l.record);
  std::vector<double> delays_ms;
  for (const auto& [v, t] : published) {
    const auto it = std::find_if(rec.begin(), rec.end(), [&](const Recorded& r) {
      return r.t >= t && std::abs(r.v[0] - v) < 1e-9 && std::abs(r.v[1] + v) < 1e-9;
    });
    ASSERT_NE(it, rec.end()) << "command " << v << " never reached the PLC";
    delays_ms.push_back((it->t - t) * 1e-6);
  }
  std::sort(delays_ms.begin(), delays_ms.end());
  const double median = delays_ms[delays_ms.size() / 2], worst = delays_ms.back();
  std::printf("LCM publish -> PLC frame: median %.2f ms, max %.2f ms (period %.1f ms)\n", median,
              worst, kPeriodMs);
  EXPECT_LE(median, kPeriodMs);  // within one period
  EXPECT_LE(worst, 3 * kPeriodMs);
  // Feedback came back on LCM, reporting the commanded rates and a latency.
  ASSERT_GT(client.feedback.size(), 100u);
  std::vector<double> rtt;
  for (const auto& f : client.feedback) {
    if (f.latency_ms >= 0) rtt.push_back(f.latency_ms);
  }
  std::sort(rtt.begin(), rtt.end());
  ASSERT_FALSE(rtt.empty());
  std::printf("frame -> echo round trip: median %.3f ms, max %.3f ms\n", rtt[rtt.size() / 2],
              rtt.back());
  const odd_lcm::axis_feedback_t& fb = client.feedback.back();
  EXPECT_NEAR(fb.velocity[0], 2.5, 1e-9);
  EXPECT_NEAR(fb.velocity[1], -2.5, 1e-9);
  EXPECT_GE(fb.latency_ms, 0.0);
  EXPECT_LT(fb.latency_ms, kPeriodMs);
  EXPECT_GT(fb.position[0], 0.0);  // the emulator integrated the motion
  l.bridge->signal(SIGTERM);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
}

TEST_F(BridgeLink, StaleCommandsRampToZeroAndResume) {
  Link l("stale");
  waitUp(l, 2.0);
  client.spin(0.5, [&] { client.command(2.0, 2.0, 0.0); });
  const std::int64_t last_command = nowNs();
  ASSERT_TRUE(client.until(1.5, [&] { return client.status.state == 2; }))
      << "status never said stale (state " << int(client.status.state) << ")";
  EXPECT_NE(client.status.reason.find("ramping"), std::string::npos) << client.status.reason;
  client.spin(0.5);
  std::vector<Recorded> rec = readRecord(l.record);
  // After the 0.2 s timeout the rates fall at 20 rad/s^2 and reach zero: 2 rad/s take 0.1 s.
  // (Each step is the deceleration times the measured period, so single steps vary with jitter.)
  double prev = 2.0;
  std::int64_t last_full = -1, zero_at = -1;
  for (const Recorded& r : rec) {
    if (r.t < last_command) continue;
    ASSERT_LE(r.v[0], prev + 1e-9);  // never up again
    prev = r.v[0];
    if (r.v[0] == 2.0) last_full = r.t;
    if (zero_at < 0 && r.v[0] == 0.0) zero_at = r.t;
  }
  ASSERT_GT(last_full, 0);
  ASSERT_GT(zero_at, 0) << "the axes never reached zero";
  EXPECT_NEAR((last_full - last_command) * 1e-9, 0.2, 0.05);     // the command timeout [s]
  EXPECT_NEAR((zero_at - last_full) * 1e-9, 2.0 / 20.0, 0.025);  // the ramp [s]
  // Commands again: motion again.
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  rec = readRecord(l.record);
  EXPECT_NEAR(rec.back().v[0], 1.0, 1e-9);
  ASSERT_TRUE(client.until(
      1.5, [&] { return client.status.state == 1; }, [&] { client.command(1.0, 1.0, 0.0); }));
}

TEST_F(BridgeLink, FaultyFramesAreCountedNoneMovesTheRobotAndThePeriodHolds) {
  Link l("faults", {"--duplicate-every", "5", "--reorder-every", "7", "--corrupt-every", "11",
                    "--truncate-every", "13", "--foreign-every", "17"});
  waitUp(l);
  const std::int64_t t0 = nowNs();
  const std::int64_t sent0 = client.status.frames_sent;
  client.spin(3.0, [&] { client.command(0.5, 0.5, 0.0); });
  ASSERT_TRUE(client.until(1.5, [&] { return client.status.utime * 1000 > t0 + 2'500'000'000; }));
  const odd_lcm::bridge_status_t s = client.status;
  std::printf("counted: duplicate %ld, out of order %ld, invalid %ld, foreign %ld, lost %ld\n",
              long(s.feedback_duplicate), long(s.feedback_out_of_order), long(s.feedback_invalid),
              long(s.foreign_frames), long(s.feedback_lost));
  EXPECT_GT(s.feedback_duplicate, 0);
  EXPECT_GT(s.feedback_out_of_order, 0);
  EXPECT_GT(s.feedback_invalid, 0);  // corrupted and truncated
  EXPECT_GT(s.foreign_frames, 0);
  EXPECT_EQ(s.state, 1);  // still running
  // Every feedback on LCM is a valid frame from the PLC: its velocities are the commanded ones.
  for (const auto& fb : client.feedback)
    EXPECT_TRUE(fb.velocity[0] == 0.0 || fb.velocity[0] == 0.5);
  // The bridge kept its 250 Hz through it all.
  const double seconds = (s.utime * 1000 - t0) * 1e-9;
  EXPECT_NEAR((s.frames_sent - sent0) / seconds, 1000.0 / kPeriodMs, 0.05 * 1000.0 / kPeriodMs);
}

TEST_F(BridgeLink, LostFeedbackIsAFaultThatCommandsZero) {
  Link l("silent", {"--silent-after", "1.0"});
  waitUp(l, 1.0);
  ASSERT_TRUE(client.until(
      3.0, [&] { return client.status.state == 3; }, [&] { client.command(1.0, 1.0, 0.0); }))
      << "status never said fault";
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  const std::vector<Recorded> rec = readRecord(l.record);
  ASSERT_FALSE(rec.empty());
  EXPECT_EQ(rec.back().v[0], 0.0);
  EXPECT_TRUE(rec.back().flags & 4u);  // FAULT
  EXPECT_GT(client.status.feedback_lost, 0);
}

TEST_F(BridgeLink, SigtermSendsZeroFramesThenADisable) {
  Link l("sigterm");
  waitUp(l, 1.5);
  client.spin(0.3, [&] { client.command(1.5, 1.5, 0.3); });
  l.bridge->signal(SIGTERM);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
  client.spin(0.1);
  const std::vector<Recorded> rec = readRecord(l.record);
  ASSERT_GT(rec.size(), 12u);
  const Recorded& last = rec.back();
  EXPECT_EQ(last.flags & 1u, 0u) << "the last frame must disable the drives";
  EXPECT_EQ(last.v[0], 0.0);
  for (size_t i = rec.size() - 11; i + 1 < rec.size(); ++i) {
    EXPECT_EQ(rec[i].v[0], 0.0) << i;
    EXPECT_EQ(rec[i].v[2], 0.0) << i;
    EXPECT_TRUE(rec[i].flags & 1u) << i;  // zero, still enabled
  }
  EXPECT_EQ(rec[rec.size() - 12].v[0], 1.5);  // moving until the signal
}

TEST(BridgeConfig, BadConfigurationIsRefusedWithTheKeyNamed) {
  auto run = [](const std::string& yaml, std::string* output) {
    const std::string file = tmp("bad_config.yaml"), log = tmp("bad_config.log");
    std::ofstream(file) << yaml;
    Process p({PLC_BRIDGE_BIN, "--config", file}, log);
    const int code = p.wait(5.0);
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    *output = ss.str();
    return code;
  };
  std::string out;
  EXPECT_EQ(run("plc_port: 30001\nperiod_msec: 4\n", &out), 2);
  EXPECT_NE(out.find("unknown key 'period_msec'"), std::string::npos) << out;
  EXPECT_EQ(run("deceleration: -3\n", &out), 2);
  EXPECT_NE(out.find("deceleration"), std::string::npos) << out;
  EXPECT_EQ(run("plc_address: not.an.address\n", &out), 2);
  EXPECT_NE(out.find("not.an.address"), std::string::npos) << out;
  EXPECT_EQ(run("plc_port: [1, 2]\n", &out), 2);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // A private network namespace with a multicast-capable loopback: LCM and UDP stay in here.
  if (::unshare(CLONE_NEWNET) != 0) {
    g_netns_error = std::string("unshare(CLONE_NEWNET): ") + std::strerror(errno) +
                    " (needs root or CAP_SYS_ADMIN)";
  } else if (std::system("ip link set lo up && ip link set lo multicast on && "
                         "ip route add 224.0.0.0/4 dev lo") != 0) {
    g_netns_error = "could not configure the loopback with ip(8)";
  }
  return RUN_ALL_TESTS();
}
