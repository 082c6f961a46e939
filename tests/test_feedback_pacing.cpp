// drive_node's pacing (src/drive/feedback_pacing): its LCM thread, simulated here on a clock of
// its own, steps once per feedback frame and wakes for nothing else while frames come with
// jitter; without frames it steps once a period; a lost frame costs one step of its own. Its
// outputs keep publish_rate in whole periods at any rate of the range.
#include "offset_diff_drive/drive/feedback_pacing.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace {

using odd::drive::FeedbackPacing;
using odd::drive::OutputPacing;

constexpr double kPeriod = 0.004;
// [s] the clock's start: six years since boot, where a double's spacing is 30 ns and t + 4 ms
// rounds 8 ns up (a wait's rounding must not take that for a longer wait).
constexpr double kT0 = 2e8;

struct Loop {
  int wakes = 0;                  // returns from the wait
  int fed_steps = 0;              // steps on a frame
  std::vector<double> own_steps;  // [s] the steps without one, from kT0
  double max_gap = 0;             // [s] the longest time between two steps
};

// The node's loop: wait for a message or the timeout (a wait ends up to `oversleep` late, as
// select's do), step on a feedback frame, else step where the pacing says one is due. Frames
// arrive at `frames`, other messages (the bridge's status) at `others` (both sorted, from kT0),
// after a frame at kT0 and its step.
Loop simulate(const std::vector<double>& frames, const std::vector<double>& others, double until,
              double oversleep) {
  const FeedbackPacing pacing(kPeriod);
  double t = kT0, last_feedback = kT0, last_step = kT0;
  int wait_ms = 1;
  std::size_t next = 0, next_other = 0;
  Loop r;
  auto step = [&](double at) {
    r.max_gap = std::max(r.max_gap, at - last_step);
    last_step = at;
  };
  while (t < kT0 + until) {
    const double timeout = t + wait_ms * 1e-3 + oversleep;
    const double frame = next < frames.size() ? kT0 + frames[next] : INFINITY;
    const double other = next_other < others.size() ? kT0 + others[next_other] : INFINITY;
    ++r.wakes;
    if (frame <= std::min(timeout, other)) {
      t = std::max(t, frame);
      ++next;
      last_feedback = t;
      step(t);
      ++r.fed_steps;
    } else if (other <= timeout) {
      t = std::max(t, other);
      ++next_other;
    } else {
      t = timeout;
    }
    if (pacing.due(t, last_feedback, last_step)) {
      step(t);
      r.own_steps.push_back(t - kT0);
    }
    wait_ms = pacing.waitMs(t, last_feedback, last_step);
  }
  return r;
}

std::vector<double> jitteredFrames(double until, double jitter, double lost, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter), p(0.0, 1.0);
  std::vector<double> frames;
  for (double k = 1; k * kPeriod < until; ++k) {
    if (p(rng) >= lost) frames.push_back(k * kPeriod + u(rng));
  }
  return frames;
}

// `rate` other messages a second at random times.
std::vector<double> otherMessages(double until, double rate, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, until);
  std::vector<double> t(static_cast<std::size_t>(rate * until));
  for (double& x : t) x = u(rng);
  std::sort(t.begin(), t.end());
  return t;
}

TEST(FeedbackPacing, EachFrameIsOneStepAndTheThreadWakesForNothingElse) {
  // Frames every 4 ms with up to 1 ms of jitter either way (a loaded VM); waits 0.1 ms late.
  const auto frames = jitteredFrames(10.0, 0.001, 0.0, 1);
  const Loop r = simulate(frames, {}, frames.back(), 1e-4);
  EXPECT_EQ(r.fed_steps, static_cast<int>(frames.size()));
  EXPECT_EQ(r.own_steps.size(), 0u);
  // A wake per frame, the first and perhaps one at the end: a one-period wait woke 1.45 times
  // a frame here.
  EXPECT_LE(r.wakes, r.fed_steps + 2) << r.wakes << " wakes for " << r.fed_steps << " frames";
}

TEST(FeedbackPacing, OtherMessagesBetweenFramesStepNothing) {
  // The bridge's status and anything else on the group, 100 a second at random: a late frame
  // is not a missing one.
  const auto frames = jitteredFrames(10.0, 0.001, 0.0, 3);
  const auto others = otherMessages(10.0, 100.0, 4);
  const Loop r = simulate(frames, others, frames.back(), 1e-4);
  EXPECT_EQ(r.fed_steps, static_cast<int>(frames.size()));
  EXPECT_EQ(r.own_steps.size(), 0u);
  EXPECT_LE(r.wakes, r.fed_steps + static_cast<int>(others.size()) + 2);
}

TEST(FeedbackPacing, WithoutFramesItStepsOncePerPeriod) {
  for (const double oversleep : {1e-6, 1e-4, 5e-4}) {
    const Loop r = simulate({}, {}, 10.0, oversleep);
    EXPECT_EQ(r.fed_steps, 0);
    // The first 1.5 periods after the last frame, then every period and the oversleep (the
    // wait is of whole periods from the step: no rounding up).
    ASSERT_GT(r.own_steps.size(), 2u);
    EXPECT_NEAR(r.own_steps[0], 1.5 * kPeriod + 2 * oversleep, 3e-7) << "oversleep " << oversleep;
    for (std::size_t i = 1; i < r.own_steps.size(); ++i) {
      ASSERT_NEAR(r.own_steps[i] - r.own_steps[i - 1], kPeriod + oversleep, 3e-7)
          << "step " << i << ", oversleep " << oversleep;
    }
    EXPECT_EQ(r.wakes, static_cast<int>(r.own_steps.size()) + 1)
        << "a wake per step, and the first (oversleep " << oversleep << ")";
  }
}

TEST(FeedbackPacing, ALostFrameCostsOneStepHalfAPeriodLate) {
  const auto frames = jitteredFrames(20.0, 0.0005, 0.1, 2);
  const Loop r = simulate(frames, {}, frames.back(), 1e-4);
  const int lost =
      static_cast<int>(std::lround(20.0 / kPeriod)) - 1 - static_cast<int>(frames.size());
  ASSERT_GT(lost, 400);
  EXPECT_EQ(r.fed_steps, static_cast<int>(frames.size()));
  // One step for each lost frame (two frames lost in a row: two steps), 1.5 periods after the
  // last frame; the next frame comes 0.5 periods later and paces on.
  EXPECT_NEAR(static_cast<double>(r.own_steps.size()), lost, 1);  // (perhaps one after the last)
  EXPECT_LE(r.max_gap, 1.5 * kPeriod + 1e-4 + 3e-7);
}

TEST(FeedbackPacing, TheDueRuleAndTheWaitAgree) {
  const FeedbackPacing pacing(kPeriod);
  // Feedback 1 ms ago, the step with it: due 5 ms from now, at 1.5 periods after the frame.
  EXPECT_FALSE(pacing.due(10.0, 9.999, 9.999));
  EXPECT_FALSE(pacing.due(10.0, 9.995, 9.995));  // 1.25 periods: late, not missing
  EXPECT_EQ(pacing.waitMs(10.0, 9.999, 9.999), 5);
  EXPECT_TRUE(pacing.due(10.0061, 10.0 - 0.001, 10.0 - 0.001));
  // No feedback for long, a step 1 ms ago (cmd_vel's): due 3 ms from now.
  EXPECT_FALSE(pacing.due(10.0, 0.0, 9.999));
  EXPECT_EQ(pacing.waitMs(10.0, 0.0, 9.999), 3);
  EXPECT_TRUE(pacing.due(10.0031, 0.0, 9.999));
  // Overdue: the shortest wait; never more than 1.5 periods.
  EXPECT_EQ(pacing.waitMs(10.0, 0.0, 0.0), 1);
  EXPECT_EQ(pacing.waitMs(10.0, 10.0, 10.0), 6);
  EXPECT_EQ(FeedbackPacing(0.1).waitMs(10.0, 10.0, 10.0), 150);
  EXPECT_THROW(FeedbackPacing(0.0), std::invalid_argument);
  EXPECT_THROW(FeedbackPacing(std::nan("")), std::invalid_argument);
}

// The periods at which the outputs were due, of n.
std::vector<int> outputsAt(OutputPacing& pacing, int n) {
  std::vector<int> at;
  for (int i = 0; i < n; ++i) {
    if (pacing.due()) at.push_back(i);
  }
  return at;
}

TEST(OutputPacing, FiftyHertzIsEveryFifthPeriod) {
  OutputPacing pacing(50.0, kPeriod);
  const auto at = outputsAt(pacing, 2500);  // 10 s
  ASSERT_EQ(at.size(), 500u);
  EXPECT_EQ(at.front(), 0);  // the first period's
  for (std::size_t k = 1; k < at.size(); ++k) ASSERT_EQ(at[k] - at[k - 1], 5) << "output " << k;
}

TEST(OutputPacing, AnyRateOfTheRangeKeepsItsMeanInWholePeriods) {
  // publish_rate's range [1, 250] Hz and a rate above one a period.
  for (const double rate : {1.0, 7.0, 30.0, 50.0, 100.0, 249.0, 250.0, 400.0}) {
    OutputPacing pacing(rate, kPeriod);
    const int n = 250 * 20;  // 20 s
    const auto at = outputsAt(pacing, n);
    const double expected = std::min(rate, 250.0) * 20;
    EXPECT_NEAR(static_cast<double>(at.size()), expected, 1.0) << rate << " Hz";
    // Each interval the whole periods nearest 1/rate: at 30 Hz 8 or 9 (33.3 ms), at 250 Hz one.
    const double per = std::max(1.0, 1.0 / (rate * kPeriod));
    for (std::size_t k = 1; k < at.size(); ++k) {
      const double gap = at[k] - at[k - 1];
      ASSERT_TRUE(gap >= std::floor(per + 1e-9) && gap <= std::ceil(per - 1e-9))
          << rate << " Hz: " << gap << " periods at output " << k;
    }
  }
}

TEST(OutputPacing, ANewRateActsFromTheNextPeriod) {
  OutputPacing pacing(50.0, kPeriod);
  EXPECT_TRUE(pacing.due());
  pacing.setRate(125.0);  // half an output a period: every second one
  EXPECT_FALSE(pacing.due());
  EXPECT_TRUE(pacing.due());
  EXPECT_FALSE(pacing.due());
  EXPECT_TRUE(pacing.due());
  // From 1 Hz, 10 periods after an output (0.04 of the next owed), to 50 Hz: the fifth period
  // completes it, the owed share carried over, not lost or paid at once.
  OutputPacing slow(1.0, kPeriod);
  EXPECT_TRUE(slow.due());
  for (int i = 0; i < 10; ++i) EXPECT_FALSE(slow.due());
  slow.setRate(50.0);
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(slow.due()) << i;
  EXPECT_TRUE(slow.due());
  EXPECT_THROW(OutputPacing(0.0, kPeriod), std::invalid_argument);
  EXPECT_THROW(OutputPacing(50.0, 0.0), std::invalid_argument);
  EXPECT_THROW(pacing.setRate(std::nan("")), std::invalid_argument);
  EXPECT_THROW(pacing.setRate(-1.0), std::invalid_argument);
}

}  // namespace
