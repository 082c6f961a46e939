// plc_bridge and plc_emulator as separate processes, LCM in this one, all inside a private
// network namespace (README, "Tests"), against docs/plc_protocol.md version 3: commands
// reach the PLC and feedback comes back; the stale and SIGTERM ramps keep the axis ratios;
// faulty frames are counted by reason; lost feedback, the PLC's FAULT and TIMEOUT latch until a
// reset; restarts of either side resynchronise without a fault; nothing enables the drives
// without an enabling command; LCM commands are checked; the command line matches the file; and
// plc_emulator passes the PLC-side conformance cases (tests/plc_conformance.h).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "plc_conformance.h"
#include "process.h"

namespace {

using odd::test::Process;
using odd::test::readFile;

std::string g_netns_error;  // empty when the private namespace is up
constexpr double kPeriodMs = 4.0;
constexpr double kRatioTolerance = 1e-9;  // [-] axis ratios during a ramp
const char* kLcmUrl = "udpm://239.255.76.67:7667?ttl=0";
constexpr std::uint32_t kFlagEnable = 1, kFlagStopping = 2, kFlagFault = 4, kFlagReset = 8;
enum BridgeState { kStarting = 0, kRunning = 1, kStale = 2, kFault = 3, kPlcFault = 5 };

std::int64_t nowNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t wallUs() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

std::string tmp(const std::string& name) {
  return "/tmp/odd_link_" + name;
}

// The command frames the emulator accepted, from its --record file.
struct Recorded {
  std::int64_t t;
  std::uint32_t session, seq, flags;
  std::array<double, 3> v;
  bool zero() const { return v == std::array<double, 3>{}; }
};

std::vector<Recorded> readRecord(const std::string& file) {
  std::vector<Recorded> out;
  std::ifstream in(file);
  Recorded r;
  long long t;
  while (in >> t >> r.session >> r.seq >> r.flags >> r.v[0] >> r.v[1] >> r.v[2]) {
    r.t = t;
    out.push_back(r);
  }
  return out;
}

// Largest difference of the axis ratios of a and b (0: parallel, same sense).
double ratioError(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double na = std::hypot(a[0], a[1], a[2]), nb = std::hypot(b[0], b[1], b[2]);
  double e = 0;
  for (int i = 0; i < 3; ++i) e = std::max(e, std::abs(a[i] / na - b[i] / nb));
  return e;
}

// This process's side of LCM: publishes commands (as a drive node would), collects feedback
// and status.
class Client {
 public:
  Client() : lcm_(kLcmUrl), session_(newSession()) {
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
    states_seen.insert(m->state);
    ++statuses;
  }
  odd_lcm::axis_command_t make(double left, double right, double platform, int flags = 1) {
    odd_lcm::axis_command_t c;
    c.utime = wallUs();
    c.monotonic_ns = nowNs();
    c.session = session_;
    c.sequence = ++seq_;
    c.wheel_left = left;
    c.wheel_right = right;
    c.platform = platform;
    c.flags = flags;
    return c;
  }
  void publish(const odd_lcm::axis_command_t& c) { lcm_.publish("ODD_AXIS_COMMAND", &c); }
  template <typename Message>
  void publishOn(const char* channel, const Message& m) {
    lcm_.publish(channel, &m);
  }
  void command(double left, double right, double platform, int flags = 1) {
    publish(make(left, right, platform, flags));
  }
  /// As a restarted publisher: a new session, the sequence from 1.
  void restart() {
    session_ = newSession();
    seq_ = 0;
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
  /// Waits for a status newer than now (the counters then include what happened until now).
  bool freshStatus(double seconds, const std::function<void()>& each = {}) {
    const std::int64_t t0 = wallUs();
    return until(seconds, [&] { return status.utime > t0; }, each);
  }

  std::vector<odd_lcm::axis_feedback_t> feedback;
  odd_lcm::bridge_status_t status{};
  std::set<int> states_seen;
  int statuses = 0;

 private:
  static std::int64_t newSession() {
    static std::mt19937_64 gen(std::random_device{}());
    return static_cast<std::int64_t>(gen() >> 1) | 1;
  }
  lcm::LCM lcm_;
  std::int64_t session_;
  std::int64_t seq_ = 0;
};

int g_port = 31000;  // each link gets fresh ports

std::unique_ptr<Process> startBridge(const std::string& name, int plc_port,
                                     std::vector<std::string> extra = {}) {
  // The link's timeouts here are longer than the robot's (20 ms to the PLC, 0.1 s for feedback):
  // the processes share a noisy VM (and sanitizers' slowdown), and one late frame would latch
  // a fault. A test that wants a timeout sets its own (a flag in extra replaces the default).
  std::vector<std::string> args = {PLC_BRIDGE_BIN, "--config", BRIDGE_CONFIG, "--plc-port",
                                   std::to_string(plc_port), "--local-port",
                                   std::to_string(plc_port + 1), "--priority", "20"};
  for (const auto& [flag, value] : {std::pair<std::string, std::string>{"--command-timeout", "0.2"},
                                    {"--feedback-timeout", "0.2"},
                                    {"--plc-timeout", "0.1"}}) {
    if (std::find(extra.begin(), extra.end(), flag) == extra.end()) {
      args.insert(args.end(), {flag, value});
    }
  }
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<Process>(args, tmp(name + "_bridge.log"));
}

// One emulator and one bridge on fresh ports.
struct Link {
  explicit Link(const std::string& name, std::vector<std::string> emulator_flags = {},
                std::vector<std::string> bridge_flags = {})
      : name(name), record(tmp(name + ".rec")), port(g_port += 10) {
    std::vector<std::string> em = {
        PLC_EMULATOR_BIN, "--port",         std::to_string(port),    "--record",
        record,           "--foreign-port", std::to_string(port + 5)};
    em.insert(em.end(), emulator_flags.begin(), emulator_flags.end());
    emulator = std::make_unique<Process>(em, tmp(name + "_emulator.log"));
    bridge = startBridge(name, port, bridge_flags);
  }
  std::string name, record;
  int port;
  std::unique_ptr<Process> emulator, bridge;
};

class BridgeLink : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!g_netns_error.empty()) GTEST_SKIP() << "no private network namespace: " << g_netns_error;
    ASSERT_TRUE(client.good());
  }
  // Waits until the bridge reports running, commanding meanwhile.
  void waitRunning(Link& l, double left = 0.0, double right = 0.0, double platform = 0.0) {
    ASSERT_TRUE(l.emulator->started() && l.bridge->started());
    ASSERT_TRUE(client.until(
        5.0, [&] { return client.status.state == kRunning; },
        [&] { client.command(left, right, platform); }))
        << "plc_bridge never ran (state " << int(client.status.state) << ": "
        << client.status.reason << ")\n"
        << l.bridge->output();
  }
  Client client;
};

TEST_F(BridgeLink, CommandsReachThePlcWithinAPeriodAndFeedbackComesBack) {
  Link l("reach");
  waitRunning(l);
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
  // The bridge sends the newest command in its next frame, so half of them are on the wire
  // within a period. The worst case is the machine's (a CI run saw 40 ms once on a noisy VM):
  // printed here, measured by make bench-bridge and bench-stack, not asserted.
  EXPECT_LE(median, kPeriodMs);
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
  EXPECT_LT(rtt[rtt.size() / 2], kPeriodMs);  // the PLC answers within the period
  const odd_lcm::axis_feedback_t& fb = client.feedback.back();
  EXPECT_NEAR(fb.velocity[0], 2.5, 1e-9);
  EXPECT_NEAR(fb.velocity[1], -2.5, 1e-9);
  EXPECT_GE(fb.latency_ms, 0.0);
  EXPECT_GT(fb.position[0], 0.0);  // the emulator integrated the motion
  // Finding 5: the emulator has no caster encoder (NaN, CASTER_VALID clear): accepted.
  EXPECT_FALSE(fb.caster_valid);
  EXPECT_TRUE(std::isnan(fb.caster_angle));
  // Finding 8: the clocks. utime is the wall clock, monotonic_ns the bridge's CLOCK_MONOTONIC.
  EXPECT_NEAR(fb.utime * 1e-6, wallUs() * 1e-6, 2.0);
  EXPECT_NEAR(fb.monotonic_ns * 1e-9, nowNs() * 1e-9, 2.0);
  EXPECT_EQ(fb.echo_session, client.status.session);
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(2.5, -2.5, 1.25); }));
  EXPECT_EQ(client.status.feedback_bad_value, 0);
  EXPECT_EQ(client.status.state, kRunning);
  EXPECT_EQ(client.status.plc_sessions, 1);
  l.bridge->signal(SIGTERM);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
}

TEST_F(BridgeLink, AMeasuredCasterAngleIsForwarded) {
  Link l("caster", {"--caster-angle", "0.3"});
  waitRunning(l);
  client.spin(0.2, [&] { client.command(0, 0, 0); });
  ASSERT_FALSE(client.feedback.empty());
  EXPECT_TRUE(client.feedback.back().caster_valid);
  EXPECT_DOUBLE_EQ(client.feedback.back().caster_angle, 0.3);
}

// Finding 3: the stale ramp keeps the ratio of the axes; the drives stay enabled at zero.
TEST_F(BridgeLink, StaleCommandsRampToZeroKeepingTheDirectionAndResume) {
  Link l("stale");
  const std::array<double, 3> v0{10.0, -8.0, 2.0};
  waitRunning(l, v0[0], v0[1], v0[2]);
  // RUNNING is reported as it begins; the output is at the command only after the resume ramp
  // (10 rad/s at 20 rad/s^2: 0.5 s).
  client.spin(0.8, [&] { client.command(v0[0], v0[1], v0[2]); });
  const std::int64_t last_command = nowNs();
  ASSERT_TRUE(client.until(1.5, [&] { return client.status.state == kStale; }))
      << "status never said stale (state " << int(client.status.state) << ")";
  EXPECT_NE(client.status.reason.find("ramp"), std::string::npos) << client.status.reason;
  client.spin(0.8);
  std::vector<Recorded> rec = readRecord(l.record);
  // After the 0.2 s timeout the rates fall together: 10 rad/s at 20 rad/s^2 take 0.5 s.
  std::int64_t last_full = -1, zero_at = -1;
  int ramp_frames = 0;
  for (const Recorded& r : rec) {
    if (r.t < last_command) continue;
    if (r.v == v0) last_full = r.t;
    if (!r.zero() && r.v != v0) {
      ++ramp_frames;
      ASSERT_LT(ratioError(r.v, v0), kRatioTolerance) << "the robot turned while stopping";
      EXPECT_TRUE(r.flags & kFlagStopping);
    }
    if (zero_at < 0 && r.zero()) zero_at = r.t;
    if (zero_at > 0) {
      EXPECT_TRUE(r.zero());
      EXPECT_TRUE(r.flags & kFlagEnable);  // category 2: held enabled
    }
  }
  ASSERT_GT(last_full, 0);
  ASSERT_GT(zero_at, 0) << "the axes never reached zero";
  EXPECT_GT(ramp_frames, 100);
  EXPECT_NEAR((last_full - last_command) * 1e-9, 0.2, 0.05);  // the command timeout [s]
  EXPECT_NEAR((zero_at - last_full) * 1e-9, 0.5, 0.03);       // the ramp [s]
  EXPECT_FALSE(rec.back().flags & kFlagStopping);             // cleared at zero (finding 7)
  // Commands again: motion again.
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  rec = readRecord(l.record);
  EXPECT_NEAR(rec.back().v[0], 1.0, 1e-9);
  ASSERT_TRUE(client.until(
      1.5, [&] { return client.status.state == kRunning; }, [&] { client.command(1.0, 1.0, 0.0); }));
}

// Finding 6: each reason has its own counter; missed periods and sequence gaps are separate.
TEST_F(BridgeLink, FaultyFramesAreCountedByReasonNoneMovesTheRobotAndThePeriodHolds) {
  Link l("faults", {"--duplicate-every", "5", "--reorder-every", "7", "--corrupt-every", "11",
                    "--truncate-every", "13", "--foreign-every", "17", "--empty-every", "19"});
  waitRunning(l);
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0.5, 0.5, 0.0); }));
  const odd_lcm::bridge_status_t s0 = client.status;
  client.feedback.clear();  // from here on the axes are at the command (past the ramp)
  client.spin(3.0, [&] { client.command(0.5, 0.5, 0.0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0.5, 0.5, 0.0); }));
  const odd_lcm::bridge_status_t s = client.status;
  std::printf(
      "counted: duplicate %ld, out of order %ld, bad CRC %ld, short %ld, foreign %ld, sequence "
      "gaps %ld, missed periods %ld\n",
      long(s.feedback_duplicate), long(s.feedback_out_of_order), long(s.feedback_bad_crc),
      long(s.feedback_short), long(s.feedback_foreign), long(s.feedback_sequence_gaps),
      long(s.feedback_missed_periods));
  EXPECT_GT(s.feedback_duplicate, 0);
  EXPECT_GT(s.feedback_out_of_order, 0);
  EXPECT_GT(s.feedback_bad_crc, 0);  // corrupted
  EXPECT_GT(s.feedback_short, 0);    // truncated, and the empty datagrams
  EXPECT_GT(s.feedback_foreign, 0);
  EXPECT_EQ(s.feedback_long + s.feedback_bad_magic + s.feedback_bad_version +
                s.feedback_bad_length + s.feedback_bad_value + s.feedback_old_session,
            0);
  const double frames = double(s.frames_sent - s0.frames_sent);
  EXPECT_EQ(s.state, kRunning);  // still running
  EXPECT_EQ(client.states_seen.count(kFault), 0u);
  // Every feedback on LCM is a valid frame from the PLC: its velocities are the commanded ones.
  for (const auto& fb : client.feedback) {
    EXPECT_TRUE(fb.velocity[0] == 0.0 || fb.velocity[0] == 0.5);
  }
  // The bridge kept its 250 Hz through it all.
  const double seconds = (s.monotonic_ns - s0.monotonic_ns) * 1e-9;
  EXPECT_NEAR(frames / seconds, 1000.0 / kPeriodMs, 0.05 * 1000.0 / kPeriodMs);
}

// Finding 6: a dropped reply is one sequence gap and one missed period, counted separately.
TEST_F(BridgeLink, DroppedRepliesAreSequenceGapsAndMissedPeriods) {
  Link l("drops", {"--drop-every", "25"});
  waitRunning(l);
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0, 0, 0); }));
  const odd_lcm::bridge_status_t s0 = client.status;
  client.spin(2.0, [&] { client.command(0, 0, 0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0, 0, 0); }));
  const odd_lcm::bridge_status_t& s = client.status;
  const double frames = double(s.frames_sent - s0.frames_sent);
  const double gaps = double(s.feedback_sequence_gaps - s0.feedback_sequence_gaps);
  const double missed = double(s.feedback_missed_periods - s0.feedback_missed_periods);
  std::printf("%.0f frames: %.0f sequence gaps, %.0f missed periods (1 in 25 dropped)\n", frames,
              gaps, missed);
  EXPECT_NEAR(gaps, frames / 25, 2);
  // Each lost reply leaves its period without feedback. A late reply adds one more now and then
  // (the emulator is not real-time; on a noisy VM as many as the drops): no upper bound here,
  // test_bridge counts both exactly on a fake clock.
  EXPECT_GE(missed, gaps - 2);
  EXPECT_EQ(s.state, kRunning);
}

// Lost feedback: category 1 (the ramp, the hold, then disabled), FAULT set, latched until a reset.
TEST_F(BridgeLink, LostFeedbackIsAFaultThatRampsDisablesAndLatches) {
  Link l("silent", {"--silent-after", "1.0", "--silent-for", "0.6"});
  waitRunning(l, 1.0, 1.0, 0.0);
  ASSERT_TRUE(client.until(
      3.0, [&] { return client.status.state == kFault; }, [&] { client.command(1.0, 1.0, 0.0); }))
      << "status never said fault";
  client.spin(0.8, [&] { client.command(1.0, 1.0, 0.0); });  // the PLC answers again
  std::vector<Recorded> rec = readRecord(l.record);
  ASSERT_FALSE(rec.empty());
  EXPECT_TRUE(rec.back().zero());
  EXPECT_EQ(rec.back().flags, kFlagFault);  // disabled, FAULT
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(1.0, 1.0, 0.0); }));
  EXPECT_EQ(client.status.state, kFault);  // feedback is back, the fault stays
  EXPECT_GT(client.status.feedback_missed_periods, 40);
  client.command(1.0, 1.0, 0.0, 1 | 2);  // enable and reset
  ASSERT_TRUE(client.until(
      1.5, [&] { return client.status.state == kRunning; }, [&] { client.command(1.0, 1.0, 0.0); }));
  client.spin(0.2, [&] { client.command(1.0, 1.0, 0.0); });  // past the resume ramp
  rec = readRecord(l.record);
  EXPECT_EQ(rec.back().v[0], 1.0);
}

// Findings 3 and 7: SIGTERM ramps keeping the ratios, every stop frame says STOPPING, the zero
// frames keep ENABLE, the last frame disables; exit 0.
TEST_F(BridgeLink, SigtermRampsKeepingTheDirectionThenZeroFramesThenADisable) {
  Link l("sigterm");
  const std::array<double, 3> v0{4.0, 3.0, 0.5};
  waitRunning(l, v0[0], v0[1], v0[2]);
  client.spin(0.5, [&] { client.command(v0[0], v0[1], v0[2]); });  // the resume ramp: 0.2 s
  l.bridge->signal(SIGTERM);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
  client.spin(0.1);
  const std::vector<Recorded> rec = readRecord(l.record);
  ASSERT_GT(rec.size(), 12u);
  const Recorded& last = rec.back();
  EXPECT_EQ(last.flags, kFlagStopping) << "the last frame must disable the drives";
  EXPECT_TRUE(last.zero());
  size_t first_stop = rec.size();
  while (first_stop > 0 && (rec[first_stop - 1].flags & kFlagStopping)) --first_stop;
  ASSERT_GT(first_stop, 0u);
  EXPECT_EQ(rec[first_stop - 1].v, v0);  // moving until the signal
  int ramp = 0, zeros = 0;
  std::vector<double> steps;  // the fastest axis' drop from frame to frame while ramping
  for (size_t i = first_stop; i + 1 < rec.size(); ++i) {
    EXPECT_TRUE(rec[i].flags & kFlagEnable) << i;
    if (rec[i].zero()) {
      ++zeros;
    } else {
      ++ramp;
      EXPECT_EQ(zeros, 0) << "moving again after zero";
      EXPECT_LT(ratioError(rec[i].v, v0), kRatioTolerance) << i;
      steps.push_back(rec[i - 1].v[0] - rec[i].v[0]);
    }
  }
  EXPECT_EQ(zeros, 10);  // stop_periods zero frames, the ramp's last the first
  // 4 rad/s at 20 rad/s^2: 0.2 s, 50 periods. The ramp follows the bridge's clock, so a period
  // its loop missed (a VM stall) is one frame fewer with a double step: the median step is the
  // deceleration's, and the frames are about 50.
  ASSERT_GE(steps.size(), 25u);
  std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
  EXPECT_NEAR(steps[steps.size() / 2], 20.0 * kPeriodMs * 1e-3, 0.1 * 20.0 * kPeriodMs * 1e-3);
  EXPECT_LE(ramp, 52);
  EXPECT_GE(ramp, 40);
  EXPECT_NE(l.bridge->output().find("stopped"), std::string::npos);
}

// Finding 2: without an enabling command nothing carries ENABLE: not the start, not the stop.
TEST_F(BridgeLink, NothingIsEnabledWithoutAnEnablingCommand) {
  Link l("noenable");
  ASSERT_TRUE(client.until(3.0, [&] { return client.statuses > 0; }));
  client.spin(0.5);
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0, /*flags=*/0); });  // disabled commands
  l.bridge->signal(SIGTERM);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
  const std::vector<Recorded> rec = readRecord(l.record);
  ASSERT_GT(rec.size(), 150u);
  for (const Recorded& r : rec) {
    EXPECT_FALSE(r.flags & kFlagEnable) << r.seq;
    EXPECT_TRUE(r.zero()) << r.seq;
  }
  EXPECT_TRUE(rec.back().flags & kFlagStopping);
}

// Finding 1: a PLC restart (new session, sequence back at 1) is followed within a few periods,
// with no fault and nothing counted as reordering.
TEST_F(BridgeLink, APlcRestartResynchronisesWithoutAFault) {
  Link l("plc_restart", {"--restart-after", "1.5"});
  waitRunning(l, 1.0, 1.0, 0.0);
  client.spin(2.0, [&] { client.command(1.0, 1.0, 0.0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(1.0, 1.0, 0.0); }));
  const odd_lcm::bridge_status_t& s = client.status;
  EXPECT_EQ(s.plc_sessions, 2);
  EXPECT_EQ(s.state, kRunning);
  EXPECT_EQ(s.feedback_out_of_order + s.feedback_old_session + s.feedback_duplicate, 0);
  for (int st : client.states_seen) EXPECT_TRUE(st == kRunning || st == kStarting) << st;
  // The feedback after the restart comes from the new session and moves again.
  ASSERT_FALSE(client.feedback.empty());
  EXPECT_EQ(client.feedback.back().plc_session, s.plc_session);
  EXPECT_NE(client.feedback.front().plc_session, s.plc_session);
  EXPECT_EQ(client.feedback.back().velocity[0], 1.0);
  // Hazard 3 of version 2: the restarted PLC got the old command with ENABLE, a step. Now the
  // frame made before the bridge knew is refused (the power-up rule) and the new session's
  // axes rise from zero by the resume ramp: 20 rad/s^2, at most 0.08 rad/s a period.
  const auto first_new = std::find_if(client.feedback.begin(), client.feedback.end(),
                                      [&](const auto& f) { return f.plc_session == s.plc_session; });
  ASSERT_NE(first_new, client.feedback.end());
  ASSERT_NE(first_new, client.feedback.begin());
  // "Within a few periods", counted in frames rather than time (the emulator is not real-time,
  // and a VM's stall of either process is missed periods that say nothing of the rules): the new
  // session's first reply is accepted, and it answers the frame after the last one the old
  // session answered.
  EXPECT_EQ(first_new->plc_sequence, 1);
  EXPECT_LE(first_new->echo_sequence - std::prev(first_new)->echo_sequence, 2)
      << "frames answered by neither session";
  // Each rise at most the ramp's over the time between the two receipts, plus two periods: a
  // late reply arrives together with the next one, and a stalled tick's step covers its dt.
  double previous = 0.0, excess = -1.0;
  std::int64_t previous_ns = std::prev(first_new)->monotonic_ns;
  for (auto it = first_new; it != client.feedback.end(); ++it) {
    const double dt = (it->monotonic_ns - previous_ns) * 1e-9 + 2 * kPeriodMs * 1e-3;
    excess = std::max(excess, it->velocity[0] - previous - 20.0 * dt);
    previous = it->velocity[0];
    previous_ns = it->monotonic_ns;
  }
  EXPECT_LT(first_new->velocity[0], 0.2) << "the restarted PLC followed the old command";
  EXPECT_LE(excess, 1e-9) << "a rise faster than the resume ramp (20 rad/s^2)";
}

// Finding 2 of version 2: when two valid feedback frames arrived in one period both were
// accepted but one was published (20 of 40 missing). Every accepted frame is published, for
// this listener and for an independent one alike, and none goes unpublished.
TEST_F(BridgeLink, EveryAcceptedFeedbackFrameIsPublishedEvenTwoInAPeriod) {
  Link l("twice", {"--twice-every", "2"});
  Client other;  // an independent listener, in a thread of its own
  std::atomic<bool> done{false};
  std::thread listener([&] {
    while (!done) other.spin(0.02);
  });
  waitRunning(l, 1.0, 1.0, 0.0);
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(1.0, 1.0, 0.0); }));
  const odd_lcm::bridge_status_t s0 = client.status;
  client.spin(1.0, [&] { client.command(1.0, 1.0, 0.0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(1.0, 1.0, 0.0); }));
  client.spin(0.1);
  done = true;
  listener.join();
  const odd_lcm::bridge_status_t& s = client.status;
  // The frames the bridge accepted between the two statuses, and those this listener got with
  // a receive time in that window.
  const std::int64_t accepted = s.feedback_received - s0.feedback_received;
  auto within = [&](const std::vector<odd_lcm::axis_feedback_t>& fb) {
    return std::count_if(fb.begin(), fb.end(), [&](const auto& f) {
      return f.monotonic_ns > s0.monotonic_ns && f.monotonic_ns <= s.monotonic_ns;
    });
  };
  std::printf("accepted %lld, published to this listener %ld, to another %ld (PLC replies "
              "twice to every second frame)\n",
              static_cast<long long>(accepted), static_cast<long>(within(client.feedback)),
              static_cast<long>(within(other.feedback)));
  EXPECT_GT(accepted, 1.4 * (s.frames_sent - s0.frames_sent));  // the double replies came
  EXPECT_EQ(within(client.feedback), accepted);
  EXPECT_EQ(within(other.feedback), accepted);
  EXPECT_EQ(s.feedback_unpublished, 0);
}

// Hazard 4 of version 2: a stray frame of the session before last was adopted, and from then on
// every frame of the real session was old_session: the bridge faulted. Two restarts of the
// emulator, then a reply of its first session once more: refused, and nothing else changes.
TEST_F(BridgeLink, AStrayFrameFromSessionsBackIsRefusedAndTheLinkStaysUp) {
  Link l("stray", {"--restart-after", "1.0", "--restart-after", "1.8", "--stray-after", "2.6"});
  waitRunning(l, 1.0, 1.0, 0.0);
  client.spin(3.5, [&] { client.command(1.0, 1.0, 0.0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(1.0, 1.0, 0.0); }));
  const odd_lcm::bridge_status_t& s = client.status;
  EXPECT_NE(l.emulator->output().find("stray frame"), std::string::npos) << l.emulator->output();
  EXPECT_EQ(s.plc_sessions, 3) << "the stray was adopted as a session";
  EXPECT_EQ(s.feedback_old_session, 1);
  EXPECT_EQ(s.state, kRunning);
  for (int st : client.states_seen) EXPECT_TRUE(st == kRunning || st == kStarting) << st;
  EXPECT_EQ(client.feedback.back().velocity[0], 1.0);
}

// Finding 1, the other way round: a bridge killed and started again is followed by the PLC;
// its first frames carry no ENABLE (they clear the TIMEOUT its absence caused).
TEST_F(BridgeLink, ABridgeRestartResynchronisesWithoutAFault) {
  Link l("bridge_restart");
  waitRunning(l, 1.0, 1.0, 0.0);
  client.spin(0.5, [&] { client.command(1.0, 1.0, 0.0); });
  l.bridge->signal(SIGKILL);
  l.bridge->wait(2.0);
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  l.bridge = startBridge("bridge_restart2", l.port);
  client.states_seen.clear();
  client.statuses = 0;
  const std::int64_t restarted = nowNs();
  ASSERT_TRUE(client.until(
      3.0, [&] { return client.status.state == kRunning && client.statuses > 0; },
      [&] { client.command(1.0, 1.0, 0.0); }))
      << l.bridge->output();
  client.spin(0.5, [&] { client.command(1.0, 1.0, 0.0); });
  const std::vector<Recorded> rec = readRecord(l.record);
  // The new session's frames: the first ones disabled, enabled a few periods later.
  std::vector<Recorded> after;
  for (const Recorded& r : rec) {
    if (r.t >= restarted && r.session != rec.front().session) after.push_back(r);
  }
  ASSERT_GT(after.size(), 100u) << "the PLC did not follow the new bridge";
  EXPECT_EQ(after.front().seq, 1u);
  EXPECT_FALSE(after.front().flags & kFlagEnable);
  const auto first_enabled = std::find_if(after.begin(), after.end(), [](const Recorded& r) {
    return (r.flags & kFlagEnable) != 0;
  });
  ASSERT_NE(first_enabled, after.end());
  EXPECT_LE((first_enabled->t - after.front().t) * 1e-6, 5 * kPeriodMs);  // a few periods
  EXPECT_EQ(after.back().v[0], 1.0);
  for (int st : client.states_seen) EXPECT_NE(st, kPlcFault);
  for (int st : client.states_seen) EXPECT_NE(st, kFault);
  EXPECT_EQ(client.status.plc_sessions, 1);
  ASSERT_FALSE(client.feedback.empty());
  EXPECT_EQ(client.feedback.back().velocity[0], 1.0);  // the PLC moves again
}

// Finding 4 and 8: the PLC's FAULT is its own state, latched until a reset the PLC accepts; the
// fault bits arrive as sent (u32 carried as int64).
TEST_F(BridgeLink, APlcFaultIsReportedAndLatchesUntilReset) {
  Link l("plc_fault", {"--fault-after", "2.5", "--fault-for", "0.5", "--fault-bits",
                       "3735928559"});  // 0xDEADBEEF
  waitRunning(l, 2.0, -2.0, 0.5);
  ASSERT_TRUE(client.until(
      3.0, [&] { return client.status.state == kPlcFault; },
      [&] { client.command(2.0, -2.0, 0.5); }));
  EXPECT_EQ(client.status.plc_faults, 0xDEADBEEFLL);
  EXPECT_NE(client.status.reason.find("FAULT"), std::string::npos) << client.status.reason;
  client.spin(0.8, [&] { client.command(2.0, -2.0, 0.5); });  // the cause goes away
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(2.0, -2.0, 0.5); }));
  EXPECT_EQ(client.status.state, kPlcFault);  // still latched
  std::vector<Recorded> rec = readRecord(l.record);
  EXPECT_EQ(rec.back().flags, kFlagFault);
  EXPECT_TRUE(rec.back().zero());
  client.command(2.0, -2.0, 0.5, 1 | 2);  // enable and reset
  ASSERT_TRUE(client.until(
      1.5, [&] { return client.status.state == kRunning; },
      [&] { client.command(2.0, -2.0, 0.5); }));
  client.spin(0.3, [&] { client.command(2.0, -2.0, 0.5); });  // past the resume ramp
  rec = readRecord(l.record);
  EXPECT_TRUE(std::any_of(rec.begin(), rec.end(), [](const Recorded& r) {
    return r.flags == (kFlagFault | kFlagReset);
  }));
  EXPECT_EQ(rec.back().v[0], 2.0);
  EXPECT_EQ(client.feedback.back().faults, 0);
  EXPECT_EQ(client.feedback.back().status, +odd_lcm::axis_feedback_t::STATUS_ENABLED);
}

// Finding 4: a bridge that went quiet longer than the PLC's timeout (here: stopped by SIGSTOP
// for 250 ms, against a 0.1 s plc_timeout; its own feedback timeout is 0.5 s) finds the PLC in
// TIMEOUT, reports it and latches. (With the robot's 20 ms, a VM stall after the reset latched
// TIMEOUT a second time in a CI run.)
TEST_F(BridgeLink, APlcTimeoutIsReportedAndLatchesUntilReset) {
  Link l("plc_timeout", {}, {"--plc-timeout", "0.1", "--feedback-timeout", "0.5"});
  waitRunning(l, 1.0, 1.0, 0.0);
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  l.bridge->signal(SIGSTOP);
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  l.bridge->signal(SIGCONT);
  ASSERT_TRUE(client.until(
      2.0, [&] { return client.status.state == kPlcFault; },
      [&] { client.command(1.0, 1.0, 0.0); }));
  EXPECT_NE(client.status.reason.find("TIMEOUT"), std::string::npos) << client.status.reason;
  client.spin(0.3, [&] { client.command(1.0, 1.0, 0.0); });
  EXPECT_EQ(client.status.state, kPlcFault);
  client.command(1.0, 1.0, 0.0, 1 | 2);
  ASSERT_TRUE(client.until(
      1.5, [&] { return client.status.state == kRunning; },
      [&] { client.command(1.0, 1.0, 0.0); }));
  client.spin(0.2, [&] { client.command(1.0, 1.0, 0.0); });  // past the resume ramp
  EXPECT_EQ(readRecord(l.record).back().v[0], 1.0);
}

// Finding 8: duplicate and old LCM commands are dropped, a second publisher is refused while the
// first is live, a restarted publisher is followed once the old one is stale, a command without
// a time is refused; each is counted, and received = accepted + every rejection.
TEST_F(BridgeLink, LcmCommandsAreCheckedAndCountedByReason) {
  Link l("commands");
  waitRunning(l);
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0, 0, 0); }));
  const odd_lcm::bridge_status_t s0 = client.status;
  odd_lcm::axis_command_t c = client.make(0.7, 0.7, 0.0);
  for (int i = 0; i < 8; ++i) client.publish(c);  // 8 repeats of one sequence
  client.spin(0.05);
  odd_lcm::axis_command_t old = c;
  old.sequence -= 1;
  client.publish(old);
  odd_lcm::axis_command_t untimed = client.make(0.9, 0.9, 0.0);
  untimed.monotonic_ns = 0;
  client.publish(untimed);
  // A second publisher while this one is live: refused, so that two never take turns.
  for (int i = 1; i <= 5; ++i) {
    odd_lcm::axis_command_t intruder = client.make(2.0, 2.0, 0.0);
    intruder.session = 0x7E57;
    intruder.sequence = i;
    client.publish(intruder);
    client.spin(0.01, [&] { client.command(0.7, 0.7, 0.0); });
  }
  EXPECT_NEAR(readRecord(l.record).back().v[0], 0.7, 1e-12);
  // Another type on the command channel: dropped, and said, without a command counted.
  odd_lcm::bridge_status_t other_type{};
  other_type.reason = "not a command";
  client.publishOn("ODD_AXIS_COMMAND", other_type);
  client.spin(0.05, [&] { client.command(0.7, 0.7, 0.0); });
  EXPECT_NE(l.bridge->output().find("dropped a message on 'ODD_AXIS_COMMAND' that is no "
                                    "axis_command_t (1 so far)"),
            std::string::npos)
      << l.bridge->output();
  // A new drive node (its sequence from 1 again) once the old one is stale: followed.
  client.restart();
  client.spin(0.3);
  client.spin(0.3, [&] { client.command(0.4, 0.4, 0.0); });
  ASSERT_TRUE(client.freshStatus(1.5, [&] { client.command(0.4, 0.4, 0.0); }));
  const odd_lcm::bridge_status_t& s = client.status;
  EXPECT_EQ(s.commands_duplicate - s0.commands_duplicate, 7);
  EXPECT_EQ(s.commands_old - s0.commands_old, 1 + 5);
  EXPECT_EQ(s.commands_bad_time - s0.commands_bad_time, 1);
  EXPECT_EQ(s.command_sessions, 2);
  EXPECT_EQ(s.commands_received - s.commands_accepted,
            s.commands_nonfinite + s.commands_range + s.commands_bad_time + s.commands_expired +
                s.commands_duplicate + s.commands_old);
  EXPECT_EQ(s.state, kRunning);
  EXPECT_NEAR(readRecord(l.record).back().v[0], 0.4, 1e-12);  // the restarted publisher drives
  // Its status line says why commands were rejected (it gave only how many: a user could not
  // tell 192 commands a rounding above the limit from anything else).
  l.bridge->signal(SIGINT);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
  EXPECT_NE(l.bridge->output().find(" rejected: bad_time 1, duplicate 7, old 6; stale periods"),
            std::string::npos)
      << l.bridge->output();
}

// roslaunch appends __name:= and __log:= to every command line; the bridge accepts them.
TEST_F(BridgeLink, TheBridgeAcceptsRoslaunchArguments) {
  Link l("roslaunch", {}, {"__name:=plc_bridge", "__log:=/tmp/odd_link_roslaunch.ros.log"});
  waitRunning(l);
  l.bridge->signal(SIGINT);
  EXPECT_EQ(l.bridge->wait(3.0), 0);
}

// The PLC's side of the protocol from the outside: the cases physics_node passes too
// (tests/ros/physics.test).
class PlcConformance : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!g_netns_error.empty()) GTEST_SKIP() << "no private network namespace: " << g_netns_error;
    emulator = std::make_unique<Process>(
        std::vector<std::string>{PLC_EMULATOR_BIN, "--port", std::to_string(port)},
        tmp("conformance_emulator.log"));
    ASSERT_TRUE(odd::test::waitForPlc(port, 5.0)) << emulator->output();
  }
  int port = g_port += 10;
  std::unique_ptr<Process> emulator;
};

TEST_F(PlcConformance, ThePlcEmulatorAnswersValidFramesOnly) {
  odd::test::checkAnswersValidFramesOnly({port, 0.0});
}

TEST_F(PlcConformance, ThePlcEmulatorFollowsAndTimesOut) {
  odd::test::checkFollowsAndTimesOut({port, 1e-12});
}

TEST_F(PlcConformance, ThePlcEmulatorEnablesOnlyOnItsOwnSession) {
  odd::test::checkEnablesOnlyOnItsOwnSession({port, 0.0});
}

int run(const std::vector<std::string>& args, std::string* output, const std::string& name) {
  const std::string log = tmp(name + ".log");
  Process p(args, log);
  const int code = p.wait(5.0);
  *output = p.output();
  return code;
}

TEST(BridgeConfig, BadConfigurationIsRefusedWithTheKeyNamed) {
  auto runYaml = [](const std::string& yaml, std::string* output) {
    const std::string file = tmp("bad_config.yaml");
    std::ofstream(file) << yaml;
    return run({PLC_BRIDGE_BIN, "--config", file}, output, "bad_config");
  };
  std::string out;
  EXPECT_EQ(runYaml("plc_port: 30001\nperiod_msec: 4\n", &out), 2);
  EXPECT_NE(out.find("unknown key 'period_msec'"), std::string::npos) << out;
  EXPECT_EQ(runYaml("deceleration: -3\n", &out), 2);
  EXPECT_NE(out.find("deceleration"), std::string::npos) << out;
  EXPECT_EQ(runYaml("plc_address: not.an.address\n", &out), 2);
  EXPECT_NE(out.find("not.an.address"), std::string::npos) << out;
  EXPECT_EQ(runYaml("plc_port: [1, 2]\n", &out), 2);
  EXPECT_NE(out.find("'plc_port' = [1, 2]"), std::string::npos) << out;
  EXPECT_NE(out.find("must be an integer"), std::string::npos) << out;
  EXPECT_EQ(runYaml("axis_limits: [1, 2]\n", &out), 2);
  EXPECT_NE(out.find("axis_limits"), std::string::npos) << out;
  EXPECT_EQ(run({PLC_BRIDGE_BIN, "--no-such-flag"}, &out, "bad_flag"), 2);
  EXPECT_EQ(run({PLC_BRIDGE_BIN, "--stop-periods", "0"}, &out, "bad_flag"), 2);
  EXPECT_NE(out.find("stop_periods"), std::string::npos) << out;
}

// Finding 1 of version 2: values that started the bridge and wrapped into the frames (ports
// beyond 16 bits, a timeout beyond the u32 microsecond field, a CPU of -2, an empty channel).
// Each is refused, in the file and as a flag alike, with exit 2 naming the key and the value.
TEST(BridgeConfig, ValuesThatWrappedAreRefusedInTheFileAndAsFlags) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"plc_port", "0"},          {"plc_port", "70000"},         {"plc_port", "-1"},
      {"plc_port", "95537"},      {"local_port", "65536"},       {"plc_timeout", "5000"},
      {"plc_timeout", "4294.967296"}, {"cpu", "-2"},             {"cpu_dma_latency_us", "-2"},
      {"channel_command", ""},    {"period_ms", "0"},            {"period_ms", "nan"}};
  for (const auto& [key, value] : bad) {
    SCOPED_TRACE(key + " = '" + value + "'");
    std::string flag = "--" + key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    std::string out;
    EXPECT_EQ(run({PLC_BRIDGE_BIN, "--config", BRIDGE_CONFIG, flag, value, "--print-config"}, &out,
                  "wrap_flag"),
              2);
    EXPECT_NE(out.find("'" + key + "' = " + (value.empty() ? "\"\"" : value)), std::string::npos)
        << out;
    const std::string file = tmp("wrap.yaml");
    std::ofstream(file) << key << ": \"" << value << "\"\n";
    EXPECT_EQ(run({PLC_BRIDGE_BIN, "--config", file, "--print-config"}, &out, "wrap_file"), 2);
    EXPECT_NE(out.find("'" + key + "'"), std::string::npos) << out;
    EXPECT_NE(out.find(file), std::string::npos) << out;  // where it came from
  }
}

// Finding 9: every key of config/bridge.yaml has a flag, and the flags override the file.
TEST(BridgeConfig, EveryConfigurationKeyHasAFlag) {
  std::set<std::string> keys;
  std::ifstream in(BRIDGE_CONFIG);
  const std::regex key_line(R"(^([a-z_]+):)");
  std::smatch m;
  for (std::string line; std::getline(in, line);) {
    if (std::regex_search(line, m, key_line)) keys.insert(m[1]);
  }
  std::string help;
  ASSERT_EQ(run({PLC_BRIDGE_BIN, "--help"}, &help, "help"), 0);
  std::set<std::string> flags;
  const std::regex flag(R"(--([a-z][a-z-]+))");
  for (auto it = std::sregex_iterator(help.begin(), help.end(), flag); it != std::sregex_iterator();
       ++it) {
    std::string f = (*it)[1];
    std::replace(f.begin(), f.end(), '-', '_');
    if (f != "help" && f != "config" && f != "print_config" && f != "print_schema") {
      flags.insert(f);
    }
  }
  EXPECT_EQ(keys.size(), 22u);
  EXPECT_EQ(keys, flags);
  // The file and the flags, merged: each flag wins over the file.
  std::string printed;
  ASSERT_EQ(run({PLC_BRIDGE_BIN, "--config", BRIDGE_CONFIG, "--print-config", "--plc-timeout",
                 "0.03", "--axis-limits", "1", "2", "3", "--channel-status", "X"},
                &printed, "print_config"),
            0);
  EXPECT_NE(printed.find("plc_timeout: 0.03\n"), std::string::npos) << printed;
  EXPECT_NE(printed.find("axis_limits: [1, 2, 3]\n"), std::string::npos) << printed;
  EXPECT_NE(printed.find("channel_status: X\n"), std::string::npos) << printed;
  EXPECT_NE(printed.find("stop_periods: 10\n"), std::string::npos) << printed;  // the file's
  for (const std::string& k : keys) EXPECT_NE(printed.find(k + ": "), std::string::npos) << k;
}

// A test stopped by SIGTERM (a timeout, a kill) runs no destructor: its children were left
// running (a drive_node and a roscore once). tests/process.h stops them from the signal, and
// the test still dies of it.
TEST(TestProcesses, AStoppedTestStopsItsChildren) {
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t test = ::fork();
  ASSERT_GE(test, 0);
  if (test == 0) {  // the stopped test: one child, then waits for the signal
    ::close(pipe_fds[0]);
    Process child({"sleep", "1000"}, tmp("stopped_child.log"));
    const pid_t pid = child.pid();
    if (::write(pipe_fds[1], &pid, sizeof pid) != sizeof pid) ::_exit(2);
    for (;;) ::pause();
  }
  ::close(pipe_fds[1]);
  // SIGTERM to the forked test, and its end; whatever fails below, it does not outlive this one.
  int st = 0;
  bool reaped = false;
  const auto stop_test = [&] {
    if (!reaped) ::kill(test, SIGTERM);
    for (int i = 0; i < 1000 && !reaped; ++i) {  // 10 s
      reaped = ::waitpid(test, &st, WNOHANG) == test;
      if (!reaped) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!reaped) {
      ::kill(test, SIGKILL);
      ::waitpid(test, nullptr, 0);
    }
  };
  struct Guard {
    std::function<void()> f;
    ~Guard() { f(); }
  } guard{stop_test};
  pid_t child = 0;
  ASSERT_EQ(::read(pipe_fds[0], &child, sizeof child), static_cast<ssize_t>(sizeof child));
  ::close(pipe_fds[0]);
  ASSERT_GT(child, 0) << "sleep did not start";
  const std::string stat = "/proc/" + std::to_string(child) + "/stat";
  ASSERT_NE(readFile(stat).find("(sleep) "), std::string::npos) << readFile(stat);
  stop_test();
  ASSERT_TRUE(reaped) << "the test did not die of SIGTERM within 10 s";
  EXPECT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGTERM) << "status " << st;
  // The child was reaped by the stopped test before it died: no such process (or, reparented
  // and killed, a zombie for the moment init takes to reap it).
  bool gone = false;
  for (int i = 0; i < 500 && !gone; ++i) {
    const std::string s = readFile(stat);
    gone = s.find("(sleep) ") == std::string::npos || s.find("(sleep) Z") != std::string::npos;
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone) << readFile(stat);
  if (!gone) ::kill(child, SIGKILL);  // still our sleep, by its name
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
