// The bridge's logic with a fake clock and link: what it sends, how it ramps, when it faults,
// what it counts, how it stops, and that a missed period keeps the grid.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

#include "offset_diff_drive/link/bridge.h"

namespace odd::bridge {
namespace {

constexpr std::int64_t kPeriod = 4'000'000;  // [ns]
constexpr double kRateTolerance = 1e-12;     // [rad/s]

Config config() {
  Config c;
  c.period_ns = kPeriod;
  c.command_timeout = 0.1;
  c.feedback_timeout = 0.1;
  c.deceleration = 10.0;
  c.stop_periods = 5;
  return c;
}

AxisCommand command(std::int64_t t, double left, double right, double platform) {
  AxisCommand c;
  c.received_ns = t;
  c.rate = {left, right, platform};
  c.enable = true;
  return c;
}

std::vector<std::uint8_t> feedback(std::uint32_t seq, std::uint32_t echo) {
  plc::FeedbackFrame f;
  f.sequence = seq;
  f.echo_sequence = echo;
  std::vector<std::uint8_t> b(plc::kFeedbackSize);
  plc::encode(f, b.data());
  return b;
}

// Feeds valid feedback every period so that the core stays out of its fault state.
struct Harness {
  Core core{config()};
  std::int64_t t = 0;
  std::uint32_t plc_seq = 0;
  plc::CommandFrame last;
  plc::CommandFrame step(const AxisCommand* cmd, bool with_feedback = true) {
    t += kPeriod;
    if (with_feedback) {
      const auto fb = feedback(++plc_seq, last.sequence);
      FeedbackSample s;
      core.onDatagram(t, fb.data(), fb.size(), true, &s);
    }
    last = core.tick(t, cmd);
    return last;
  }
};

TEST(BridgeCore, SendsTheCommandedRates) {
  Harness h;
  EXPECT_EQ(h.step(nullptr).flags & plc::kFlagEnable, 0u);  // nothing commanded yet
  EXPECT_EQ(h.core.state(), State::kStarting);
  const AxisCommand c = command(h.t + kPeriod, 1.0, -2.0, 0.5);
  const plc::CommandFrame f = h.step(&c);
  EXPECT_EQ(h.core.state(), State::kRunning);
  EXPECT_EQ(f.velocity, (std::array<double, 3>{1.0, -2.0, 0.5}));
  EXPECT_TRUE(f.flags & plc::kFlagEnable);
  EXPECT_EQ(f.timeout_us, 20000u);
  EXPECT_EQ(f.sequence, 2u);
}

TEST(BridgeCore, StaleCommandsRampToZeroAtTheDecelerationAndResume) {
  Harness h;
  const AxisCommand c = command(h.t + kPeriod, 2.0, -2.0, 0.4);
  h.step(&c);
  // No new command: after command_timeout (0.1 s = 25 periods) the ramp starts.
  int periods = 0;
  while (h.core.state() != State::kStale) {
    h.step(nullptr);
    ASSERT_LT(++periods, 40);
  }
  EXPECT_TRUE(h.last.flags & plc::kFlagStopping);
  double prev = h.last.velocity[0];
  int ramp = 0;
  while (h.last.velocity[0] != 0.0) {
    h.step(nullptr);
    EXPECT_NEAR(prev - h.last.velocity[0], std::min(prev, 10.0 * 0.004), kRateTolerance);
    prev = h.last.velocity[0];
    ASSERT_LT(++ramp, 100);
  }
  EXPECT_EQ(ramp + 1, 50);  // 2 rad/s at 10 rad/s^2 = 0.2 s = 50 periods, the first included
  EXPECT_EQ(h.last.velocity[2], 0.0);
  EXPECT_GE(h.core.counters().stale_periods, 50);
  const AxisCommand again = command(h.t + kPeriod, 1.0, 1.0, 0.0);
  EXPECT_EQ(h.step(&again).velocity[0], 1.0);
  EXPECT_EQ(h.core.state(), State::kRunning);
}

TEST(BridgeCore, LostFeedbackIsAFaultUntilResetWithFeedbackBack) {
  Harness h;
  const AxisCommand c = command(h.t + kPeriod, 1.0, 1.0, 0.0);
  h.step(&c);
  for (int i = 0; i < 30; ++i) {
    AxisCommand keep = command(h.t + kPeriod, 1.0, 1.0, 0.0);
    h.step(&keep, /*with_feedback=*/false);
  }
  EXPECT_EQ(h.core.state(), State::kFault);
  EXPECT_TRUE(h.last.flags & plc::kFlagFault);
  EXPECT_EQ(h.last.velocity, (std::array<double, 3>{0.0, 0.0, 0.0}));
  EXPECT_GT(h.core.counters().feedback_lost, 0);
  // Feedback back is not enough: the fault is latched until a command asks for a reset.
  AxisCommand keep = command(h.t + kPeriod, 1.0, 1.0, 0.0);
  h.step(&keep);
  EXPECT_EQ(h.core.state(), State::kFault);
  AxisCommand reset = command(h.t + kPeriod, 1.0, 1.0, 0.0);
  reset.reset = true;
  h.step(&reset);
  EXPECT_EQ(h.core.state(), State::kRunning);
  EXPECT_EQ(h.last.velocity[0], 1.0);
}

TEST(BridgeCore, BadFramesAreCountedAndNeverAccepted) {
  Core core(config());
  FeedbackSample s;
  std::vector<std::uint8_t> good = feedback(1, 0);
  EXPECT_TRUE(core.onDatagram(1, good.data(), good.size(), true, &s));
  EXPECT_FALSE(core.onDatagram(2, good.data(), good.size(), true, &s));  // duplicate
  std::vector<std::uint8_t> newer = feedback(5, 0), older = feedback(3, 0);
  EXPECT_TRUE(core.onDatagram(3, newer.data(), newer.size(), true, &s));   // 2, 3, 4 lost
  EXPECT_FALSE(core.onDatagram(4, older.data(), older.size(), true, &s));  // reordered
  std::vector<std::uint8_t> bad = feedback(6, 0);
  bad[50] ^= 1;
  EXPECT_FALSE(core.onDatagram(5, bad.data(), bad.size(), true, &s));  // corrupted
  std::vector<std::uint8_t> cut = feedback(7, 0);
  EXPECT_FALSE(core.onDatagram(6, cut.data(), cut.size() - 9, true, &s));  // truncated
  std::vector<std::uint8_t> foreign = feedback(8, 0);
  EXPECT_FALSE(core.onDatagram(7, foreign.data(), foreign.size(), false, &s));
  const Counters& k = core.counters();
  EXPECT_EQ(k.feedback_received, 2);
  EXPECT_EQ(k.feedback_duplicate, 1);
  EXPECT_EQ(k.feedback_out_of_order, 1);
  EXPECT_EQ(k.feedback_lost, 3);
  EXPECT_EQ(k.feedback_invalid, 2);
  EXPECT_EQ(k.invalid_by_reason[static_cast<int>(plc::DecodeError::kBadCrc)], 1);
  EXPECT_EQ(k.invalid_by_reason[static_cast<int>(plc::DecodeError::kShort)], 1);
  EXPECT_EQ(k.foreign_frames, 1);
}

TEST(BridgeCore, BadCommandsAreRejectedAndNotSent) {
  Harness h;
  const AxisCommand ok = command(h.t + kPeriod, 1.0, 1.0, 0.0);
  h.step(&ok);
  const AxisCommand nan = command(h.t + kPeriod, std::nan(""), 1.0, 0.0);
  EXPECT_EQ(h.step(&nan).velocity[0], 1.0);                         // the last good one stays
  const AxisCommand fast = command(h.t + kPeriod, 1.0, 31.0, 0.0);  // beyond 30 rad/s
  EXPECT_EQ(h.step(&fast).velocity[1], 1.0);
  EXPECT_EQ(h.core.counters().rejected_commands, 2);
}

TEST(BridgeCore, StopSendsZeroFramesThenADisable) {
  Harness h;
  const AxisCommand c = command(h.t + kPeriod, 3.0, 3.0, 1.0);
  h.step(&c);
  h.core.requestStop();
  for (int i = 0; i < 5; ++i) {
    const plc::CommandFrame f = h.step(nullptr);
    EXPECT_EQ(f.velocity, (std::array<double, 3>{0.0, 0.0, 0.0}));
    EXPECT_TRUE(f.flags & plc::kFlagEnable);
    EXPECT_FALSE(h.core.finished());
  }
  const plc::CommandFrame last = h.step(nullptr);
  EXPECT_EQ(last.flags & plc::kFlagEnable, 0u);
  EXPECT_TRUE(h.core.finished());
}

// Fakes for the loop: time advances only by sleeping; a chosen wake-up is late.
class FakeClock : public Clock {
 public:
  std::int64_t now() override { return t_; }
  void sleepUntil(std::int64_t t) override {
    t_ = std::max(t_, t);
    if (++sleeps_ == late_at_) t_ += late_by_;
  }
  std::int64_t t_ = 1'000'000'000;
  int sleeps_ = 0, late_at_ = -1;
  std::int64_t late_by_ = 0;
};

class FakeLink : public Link {
 public:
  void send(const std::uint8_t* d, std::size_t n) override {
    plc::CommandFrame f;
    ASSERT_EQ(plc::decode(d, n, &f), plc::DecodeError::kOk);
    sent.push_back(f);
    sent_at.push_back(clock->now());
  }
  std::size_t receive(std::uint8_t*, std::size_t, bool*, std::int64_t*) override { return 0; }
  FakeClock* clock = nullptr;
  std::vector<plc::CommandFrame> sent;
  std::vector<std::int64_t> sent_at;
};

TEST(BridgeLoop, AMissedPeriodKeepsTheGridWithoutCatchUp) {
  Config c = config();
  c.feedback_timeout = 100.0;  // no feedback in this test
  Core core(c);
  FakeClock clock;
  clock.late_at_ = 10;
  clock.late_by_ = 3 * kPeriod + kPeriod / 2;  // wake 3.5 periods late once
  Mailboxes mail;
  std::atomic<bool> stop{false};
  // Run the loop until 40 frames have gone out, then ask it to stop.
  class CountingLink : public FakeLink {
   public:
    std::atomic<bool>* stop = nullptr;
    void send(const std::uint8_t* d, std::size_t n) override {
      FakeLink::send(d, n);
      if (sent.size() == 40) stop->store(true);
    }
  } counting;
  counting.clock = &clock;
  counting.stop = &stop;
  runLoop(core, clock, counting, mail, stop, kPeriod);
  EXPECT_EQ(core.counters().deadline_misses, 3);
  // Every frame but the late one went out on the grid; none twice in one period.
  const std::int64_t start = counting.sent_at.front();
  for (size_t i = 1; i < counting.sent_at.size(); ++i) {
    EXPECT_GE(counting.sent_at[i] - counting.sent_at[i - 1], kPeriod / 2) << i;
    if (i != 9) EXPECT_EQ((counting.sent_at[i] - start) % kPeriod, 0) << i;
  }
  EXPECT_TRUE(core.finished());
  Status s;
  ASSERT_TRUE(mail.status.read(&s));
  EXPECT_EQ(s.counters.deadline_misses, 3);
  EXPECT_NEAR(s.lateness_total[4], 3.5 * kPeriod * 1e-3, 1.0);  // [us]
  EXPECT_EQ(s.lateness_total[0], 0.0);
}

TEST(LatestValue, HandsOverWholeValuesWithoutTearing) {
  struct Pair {
    std::int64_t a = 0, b = 0;
  };
  LatestValue<Pair> box;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::int64_t i = 1; i <= 200000; ++i) box.write({i, -i});
    done = true;
  });
  std::int64_t last = 0, reads = 0;
  Pair p;
  for (;;) {
    const bool finished = done.load();  // read before, so the final value is still taken
    if (box.read(&p)) {
      ASSERT_EQ(p.a, -p.b);  // never half old, half new
      ASSERT_GT(p.a, last);  // never an old value again
      last = p.a;
      ++reads;
    } else if (finished) {
      break;
    }
  }
  writer.join();
  EXPECT_EQ(last, 200000);
  EXPECT_GT(reads, 0);
}

TEST(TimingStats, PercentilesOfAKnownDistribution) {
  TimingStats t(1000);
  for (int i = 0; i < 1000; ++i) t.record(i < 990 ? 10.2 : 500.0);
  const Percentiles p = t.percentiles();
  EXPECT_DOUBLE_EQ(p[0], 10.2);
  EXPECT_DOUBLE_EQ(p[1], 11.0);  // bin upper edge
  EXPECT_DOUBLE_EQ(p[2], 11.0);  // the 990th value
  EXPECT_DOUBLE_EQ(p[3], 500.0);
  EXPECT_DOUBLE_EQ(p[4], 500.0);
  t.record(5e6);  // beyond the bins: still the exact maximum
  EXPECT_DOUBLE_EQ(t.percentiles()[4], 5e6);
}

TEST(BridgeConfig, RejectsBadValues) {
  Config c = config();
  c.deceleration = std::nan("");
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = config();
  c.plc_timeout = 0.001;  // shorter than a period
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace odd::bridge
