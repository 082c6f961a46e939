// plc_emulator's PLC without its sockets (link/emulated_plc.h), on a fake clock: its encoders
// integrate what it follows, its replies pass the link's faults, and its own misbehaviour
// (answering twice, restarts, a stray frame, a drive fault) happens when the settings say.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "offset_diff_drive/config/error.h"
#include "offset_diff_drive/link/emulated_plc.h"

namespace odd::link {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kStart = 5'000'000'000;

// The bridge's end, learning the PLC's session from each reply (the power-up rule).
struct Bench {
  explicit Bench(const EmulatorSettings& s = {})
      : plc(s, kStart, [this](const std::string& l) { notices.push_back(l); }) {}
  EmulatedPlc plc;
  std::vector<std::string> notices;
  std::int64_t t = kStart;
  std::uint32_t sequence = 0, echo_session = 0, echo_sequence = 0;

  // One period: a command, then the replies due. Returns the feedback frames decoded.
  std::vector<FeedbackFrame> period(std::uint32_t flags, std::array<double, 3> v = {}) {
    t += 4 * kMs;
    plc.tick(t);
    CommandFrame c;
    c.session = 0xB1;
    c.sequence = ++sequence;
    c.flags = flags;
    c.timeout_us = 50000;
    c.echo_session = echo_session;
    c.echo_sequence = echo_sequence;
    c.velocity = v;
    std::uint8_t b[kCommandSize];
    encode(c, b);
    plc.onDatagram(t, t, b, sizeof b);
    std::vector<FeedbackFrame> got;
    for (const link::Outgoing& o : plc.due(t)) {
      FeedbackFrame f;
      if (decode(o.bytes.data(), o.bytes.size(), &f) != Receipt::kAccepted) continue;
      echo_session = f.session;
      echo_sequence = f.sequence;
      got.push_back(f);
    }
    return got;
  }
};

TEST(EmulatedPlc, ItsEncodersIntegrateWhatItFollows) {
  Bench b;
  ASSERT_EQ(b.period(0).size(), 1u);  // learns the session
  for (int i = 0; i < 250; ++i) b.period(kFlagEnable, {1.0, -2.0, 0.5});
  const std::vector<FeedbackFrame> f = b.period(kFlagEnable, {1.0, -2.0, 0.5});
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].status & kStatusEnabled, kStatusEnabled);
  EXPECT_EQ(f[0].velocity, (std::array<double, 3>{1.0, -2.0, 0.5}));
  // 251 periods of 4 ms at the target (the first enabled frame sets it at its arrival).
  EXPECT_NEAR(f[0].position[0], 1.0 * 250 * 0.004, 1e-9);
  EXPECT_NEAR(f[0].position[1], -2.0 * 250 * 0.004, 1e-9);
  EXPECT_TRUE(std::isnan(f[0].caster_angle));  // no caster encoder by default
  EXPECT_EQ(f[0].flags & kFeedbackCasterValid, 0u);
}

TEST(EmulatedPlc, AnswersTwiceWithTwoSequencesAndPassesTheLinksFaults) {
  EmulatorSettings s;
  s.twice_every = 2;
  s.faults.drop_every = 3;
  s.caster_angle = 0.25;
  Bench b(s);
  std::vector<int> frames;
  std::vector<std::uint32_t> sequences;
  for (int i = 0; i < 6; ++i) {
    const auto f = b.period(0);
    frames.push_back(static_cast<int>(f.size()));
    for (const FeedbackFrame& x : f) sequences.push_back(x.sequence);
  }
  // Replies 2 and 4 twice, 3 and 6 dropped (6 would have been twice too).
  EXPECT_EQ(frames, (std::vector<int>{1, 2, 0, 2, 1, 0}));
  for (size_t i = 1; i < sequences.size(); ++i) EXPECT_GT(sequences[i], sequences[i - 1]);
  EXPECT_EQ(b.plc.link().dropped(), 2u);
  EXPECT_NE(b.plc.summary().find("6 commands accepted, 0 rejected, 6 replies"),
            std::string::npos)
      << b.plc.summary();
}

TEST(EmulatedPlc, RestartsWithANewSessionAndSendsAStrayOfTheFirst) {
  EmulatorSettings s;
  s.restart_after = {0.1, 0.2};
  s.stray_after = 0.3;
  Bench b(s);
  const std::uint32_t first = b.period(0).at(0).session;
  std::vector<std::uint32_t> sessions{first};
  bool stray_seen = false;
  for (int i = 0; i < 100; ++i) {
    for (const FeedbackFrame& f : b.period(0)) {
      if (f.session != sessions.back() && f.session == first && sessions.size() == 3) {
        stray_seen = true;
      } else if (f.session != sessions.back()) {
        sessions.push_back(f.session);
      }
    }
  }
  EXPECT_EQ(b.plc.restarts(), 2u);
  ASSERT_EQ(sessions.size(), 3u);
  EXPECT_NE(sessions[1], sessions[0]);
  EXPECT_NE(sessions[2], sessions[1]);
  EXPECT_TRUE(stray_seen);
  ASSERT_EQ(b.notices.size(), 3u);
  EXPECT_EQ(b.notices[0].rfind("restarted at 0.10", 0), 0u) << b.notices[0];
  EXPECT_EQ(b.notices[2].rfind("sent a stray frame of the first session at 0.30", 0), 0u)
      << b.notices[2];
  // The counts cover every session: 1 + 100 commands, all accepted.
  EXPECT_NE(b.plc.summary().find("101 commands accepted"), std::string::npos) << b.plc.summary();
}

TEST(EmulatedPlc, ADriveFaultForAWhile) {
  EmulatorSettings s;
  s.fault_after = 0.05;
  s.fault_for = 0.05;
  s.fault_bits = 0x4;
  Bench b(s);
  b.period(0);
  std::uint32_t seen = 0;
  for (int i = 0; i < 11; ++i) {
    for (const FeedbackFrame& f : b.period(kFlagEnable)) seen |= f.faults;
  }
  EXPECT_EQ(seen, 0u);  // to 48 ms: the fault is raised from 50 ms
  for (int i = 0; i < 3; ++i) {
    for (const FeedbackFrame& f : b.period(kFlagEnable)) seen |= f.faults;
  }
  EXPECT_EQ(seen, 0x4u);
  EXPECT_EQ(b.plc.plc().status() & kStatusFault, kStatusFault);
  for (int i = 0; i < 20; ++i) b.period(kFlagEnable);  // past 100 ms: the cause is gone
  EXPECT_EQ(b.plc.plc().status() & kStatusFault, kStatusFault);  // latched until RESET
  b.period(kFlagReset);
  EXPECT_EQ(b.plc.plc().status() & kStatusFault, 0u);
}

TEST(EmulatedPlc, BadSettingsAreRefused) {
  EmulatorSettings s;
  s.deceleration = 0;
  EXPECT_THROW(EmulatedPlc(s, kStart), config::Error);
  s = {};
  s.twice_every = -2;
  EXPECT_THROW(EmulatedPlc(s, kStart), config::Error);
  s = {};
  s.faults.truncate_every = -1;
  EXPECT_THROW(EmulatedPlc(s, kStart), config::Error);
}

}  // namespace
}  // namespace odd::link
