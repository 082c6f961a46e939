// physics_node's simulation loop (physics/standin_loop.h) on a fake clock and link: commands
// answered when they arrive, steps on their deadlines however the commands fall, a late wake-up
// caught up within max_lag and skipped beyond it, a flood that cannot starve the steps, and
// the owner's hooks around each batch of steps.
#include <gtest/gtest.h>

#include <deque>
#include <vector>

#include "offset_diff_drive/physics/standin_loop.h"
#include "test_fixtures.h"

namespace odd::physics {
namespace {

constexpr std::int64_t kMs = 1'000'000;  // [ns]
constexpr std::int64_t kStart = 10'000'000'000;
constexpr std::uint32_t kPlcSession = 0x0C1;

// Time moves only when the loop waits: to the deadline it waits for, or to the next datagram's
// arrival if that comes first; `late` adds to one chosen wait.
class FakeClock : public link::Clock {
 public:
  std::int64_t now() override { return t; }
  void sleepUntil(std::int64_t until) override { t = std::max(t, until); }
  std::int64_t t = kStart;
};

class FakeLink : public link::Link {
 public:
  explicit FakeLink(FakeClock& c) : clock(c) {}
  void send(const std::uint8_t* d, std::size_t n) override {
    sent.emplace_back(d, d + n);
    sent_at.push_back(clock.t);
  }
  bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* n, bool* from_peer,
               std::int64_t* arrival_ns) override {
    if (incoming.empty() || incoming.front().first > clock.t) return false;
    const auto& [at, bytes] = incoming.front();
    *n = std::min(cap, bytes.size());
    std::copy(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(*n), buf);
    *from_peer = true;
    *arrival_ns = at;
    incoming.pop_front();
    return true;
  }
  void waitUntil(std::int64_t until) override {
    ++waits;
    if (!incoming.empty() && incoming.front().first < until) until = incoming.front().first;
    if (waits == late_at) until += late_by;
    clock.t = std::max(clock.t, until);
  }
  FakeClock& clock;
  std::deque<std::pair<std::int64_t, std::vector<std::uint8_t>>> incoming;
  std::vector<std::vector<std::uint8_t>> sent;
  std::vector<std::int64_t> sent_at;
  int waits = 0, late_at = -1;
  std::int64_t late_by = 0;
};

std::vector<std::uint8_t> command(std::uint32_t sequence) {
  link::CommandFrame f;
  f.session = 0xB1;
  f.sequence = sequence;
  f.timeout_us = 20000;
  f.echo_session = kPlcSession;
  std::vector<std::uint8_t> b(link::kCommandSize);
  link::encode(f, b.data());
  return b;
}

struct Bench {
  Bench() : standin(test::moby(), PhysicsSettings{}, StandinSettings{},
                    Configuration::fromPose(0, 0, 0, 0, -kPi / 2), kPlcSession),
            link(clock), loop(standin, clock, link, 20 * kMs) {}
  FakeClock clock;
  PlcStandin standin;
  FakeLink link;
  StandinLoop loop;
  std::int64_t step() const { return std::llround(standin.robot().settings().step * 1e9); }
  // Runs passes until the fake time reaches `until`.
  void runUntil(std::int64_t until, const StandinLoop::Hooks& h = {}) {
    while (clock.t < until) loop.once(h);
  }
};

TEST(StandinLoop, StepsOnTheirDeadlinesAndAnswersCommandsWhenTheyArrive) {
  Bench b;
  // A command every 4 ms, each 1.3 ms into its period: between two steps' deadlines.
  for (int i = 0; i < 250; ++i) b.link.incoming.push_back({kStart + i * 4 * kMs + 1'300'000, command(i + 1)});
  b.runUntil(kStart + 1000 * kMs);
  EXPECT_EQ(b.standin.cycles(), static_cast<std::uint64_t>(1000 * kMs / b.step()));
  ASSERT_EQ(b.link.sent.size(), 250u);
  for (int i = 0; i < 250; ++i) {
    EXPECT_EQ(b.link.sent_at[i], kStart + i * 4 * kMs + 1'300'000) << "reply " << i;
  }
  link::FeedbackFrame f;
  ASSERT_EQ(link::decode(b.link.sent.back().data(), b.link.sent.back().size(), &f),
            link::Receipt::kAccepted);
  EXPECT_EQ(f.echo_sequence, 250u);
  EXPECT_EQ(b.loop.pacing().overruns, 0);
  EXPECT_EQ(b.loop.pacing().skipped, 0);
  EXPECT_EQ(b.loop.runLateness().percentiles()[4], 0.0);  // the fake clock is never late
  EXPECT_NEAR(b.loop.pacing().real_time_factor, 1.0, 1e-3);
}

TEST(StandinLoop, ALateWakeUpIsCaughtUpWithinMaxLagAndSkippedBeyond) {
  Bench b;
  b.link.late_at = 10;
  b.link.late_by = 7 * kMs + kMs / 2;  // 7.5 steps late once, within max_lag (20 ms)
  b.runUntil(kStart + 100 * kMs);
  EXPECT_EQ(b.loop.pacing().overruns, 1);
  EXPECT_EQ(b.loop.pacing().skipped, 0);
  EXPECT_EQ(b.standin.cycles(), static_cast<std::uint64_t>(100 * kMs / b.step()));
  EXPECT_EQ(b.loop.runLateness().percentiles()[4], 7500.0);  // [us] the worst batch

  Bench far;
  far.link.late_at = 10;
  far.link.late_by = 50 * kMs;  // beyond max_lag: the steps beyond it are given up
  far.runUntil(kStart + 100 * kMs);
  EXPECT_GT(far.loop.pacing().skipped, 0);
  EXPECT_EQ(far.standin.cycles() + static_cast<std::uint64_t>(far.loop.pacing().skipped),
            static_cast<std::uint64_t>(100 * kMs / far.step()));
}

TEST(StandinLoop, AFloodCannotStarveTheSteps) {
  Bench b;
  for (int i = 0; i < 40; ++i) b.link.incoming.push_back({kStart, command(i + 1)});
  b.clock.t = kStart + b.step();  // the first deadline has come with the flood waiting
  EXPECT_EQ(b.loop.once(), 1);    // the step runs after the first 16 answers
  EXPECT_EQ(b.link.sent.size(), static_cast<size_t>(StandinLoop::kMaxDatagramsPerPass));
  b.runUntil(kStart + 10 * kMs);
  EXPECT_EQ(b.link.sent.size(), 40u);
}

TEST(StandinLoop, TheHooksRunAroundEachBatchOfSteps) {
  Bench b;
  int before = 0, after = 0;
  std::uint64_t cycles_seen_before = 0;
  const StandinLoop::Hooks hooks{
      [&](PlcStandin& s) {
        ++before;
        cycles_seen_before = s.cycles();
        if (before == 5) s.setPaused(true);  // a service's work, between steps
      },
      [&](const PlcStandin&, const Pacing& p) {
        ++after;
        EXPECT_GE(p.run_s, 0.0);
      }};
  b.runUntil(kStart + 20 * b.step(), hooks);
  EXPECT_EQ(before, 20);
  EXPECT_EQ(after, 20);
  EXPECT_EQ(cycles_seen_before, 19u);
  EXPECT_TRUE(b.standin.paused());
  EXPECT_NEAR(b.standin.robot().time(), 4 * b.standin.robot().settings().step, 1e-12);
}

}  // namespace
}  // namespace odd::physics
