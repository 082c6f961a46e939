// The PLC protocol codec, version 3: golden bytes (made independently with Python's struct and
// zlib), round trips, every rejection of docs/plc_protocol.md in its order, and the sessions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "offset_diff_drive/link/plc_protocol.h"

namespace odd::link {
namespace {

std::vector<std::uint8_t> fromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (size_t i = 0; i < hex.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

// Made by scripts/plc_golden_frames.py (Python's struct and zlib.crc32, independently of this
// codec) and printed in docs/plc_protocol.md, "Golden frames".
const char* kGoldenCommand =
    "4f444443030044004d3c2b1a0403020179df0d864870000001000000204e0000fecaad0b4c0000000000000000"
    "00f83f00000000000002c0000000000000c03fb6cfc385";
const char* kGoldenFeedback =
    "4f44444603008400fecaad0b4d0000004d3c2b1a04030201b168de3a0000000092100000010000000000000001"
    "000000000000000000f03f000000000000004000000000000008c0000000000000e03f000000000000e0bf0000"
    "00000000d03f000000000000f43f000000000000f8bf0000000000000000182d4454fb21f9bff910ee35";
// The next frame from a PLC without a caster encoder: CASTER_VALID clear, caster NaN.
const char* kGoldenFeedbackNoCaster =
    "4f44444603008400fecaad0b4e0000004d3c2b1a05030201b1711b3b0000000096100000010000000000000000"
    "000000000000000000f03f000000000000004000000000000008c0000000000000e03f000000000000e0bf0000"
    "00000000d03f000000000000f43f000000000000f8bf0000000000000000000000000000f87f29faae8c";

CommandFrame goldenCommand() {
  CommandFrame f;
  f.session = 0x1A2B3C4D;
  f.sequence = 0x01020304;
  f.flags = kFlagEnable;
  f.timestamp_ns = 123456789012345ull;
  f.timeout_us = 20000;
  f.echo_session = 0x0BADCAFE;
  f.echo_sequence = 76;
  f.velocity = {1.5, -2.25, 0.125};
  return f;
}

FeedbackFrame goldenFeedback() {
  FeedbackFrame f;
  f.session = 0x0BADCAFE;
  f.sequence = 77;
  f.echo_session = 0x1A2B3C4D;
  f.echo_sequence = 0x01020304;
  f.timestamp_ns = 987654321;
  f.cycle = 4242;
  f.status = kStatusEnabled;
  f.faults = 0;
  f.flags = kFeedbackCasterValid;
  f.position = {1.0, 2.0, -3.0};
  f.velocity = {0.5, -0.5, 0.25};
  f.torque = {1.25, -1.5, 0.0};
  f.caster_angle = -1.5707963267948966;
  return f;
}

std::vector<std::uint8_t> bytes(const CommandFrame& f) {
  std::vector<std::uint8_t> b(kCommandSize);
  encode(f, b.data());
  return b;
}
std::vector<std::uint8_t> bytes(const FeedbackFrame& f) {
  std::vector<std::uint8_t> b(kFeedbackSize);
  encode(f, b.data());
  return b;
}

TEST(PlcProtocol, Crc32IsZlibs) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xCBF43926u);
}

TEST(PlcProtocol, CommandMatchesGoldenBytes) {
  std::vector<std::uint8_t> buf(kCommandSize);
  encode(goldenCommand(), buf.data());
  EXPECT_EQ(buf, fromHex(kGoldenCommand));
  CommandFrame d;
  ASSERT_EQ(decode(buf.data(), buf.size(), &d), Receipt::kAccepted);
  EXPECT_EQ(d.sequence, 0x01020304u);
  EXPECT_EQ(d.timeout_us, 20000u);
  EXPECT_EQ(d.echo_session, 0x0BADCAFEu);
  EXPECT_EQ(d.echo_sequence, 76u);
  EXPECT_EQ(d.velocity[1], -2.25);
}

TEST(PlcProtocol, FeedbackMatchesGoldenBytes) {
  std::vector<std::uint8_t> buf(kFeedbackSize);
  encode(goldenFeedback(), buf.data());
  EXPECT_EQ(buf, fromHex(kGoldenFeedback));
  FeedbackFrame d;
  ASSERT_EQ(decode(buf.data(), buf.size(), &d), Receipt::kAccepted);
  EXPECT_EQ(d.session, 0x0BADCAFEu);
  EXPECT_EQ(d.echo_session, 0x1A2B3C4Du);
  EXPECT_EQ(d.echo_sequence, 0x01020304u);
  EXPECT_EQ(d.caster_angle, -1.5707963267948966);
  EXPECT_EQ(d.torque[1], -1.5);
}

// Finding 5: a PLC without a caster encoder sends NaN there with CASTER_VALID clear.
TEST(PlcProtocol, ANanCasterAngleIsAcceptedWithoutCasterValidOnly) {
  const std::vector<std::uint8_t> golden = fromHex(kGoldenFeedbackNoCaster);
  FeedbackFrame d;
  ASSERT_EQ(decode(golden.data(), golden.size(), &d), Receipt::kAccepted);
  EXPECT_TRUE(std::isnan(d.caster_angle));
  EXPECT_EQ(d.flags & kFeedbackCasterValid, 0u);
  FeedbackFrame f = goldenFeedback();
  f.sequence = 78;
  f.echo_sequence = 0x01020305;
  f.timestamp_ns = 991654321;
  f.cycle = 4246;
  f.flags = 0;
  f.caster_angle = std::nan("");
  EXPECT_EQ(bytes(f), golden);  // our encoder makes the same bytes
  f.flags = kFeedbackCasterValid;  // now the NaN claims to be a measurement
  const std::vector<std::uint8_t> b = bytes(f);
  EXPECT_EQ(decode(b.data(), b.size(), &d), Receipt::kBadValue);
}

TEST(PlcProtocol, RandomFramesRoundTrip) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-100, 100);
  for (int i = 0; i < 1000; ++i) {
    CommandFrame c;
    c.sequence = static_cast<std::uint32_t>(gen());
    c.session = static_cast<std::uint32_t>(gen()) | 1u;
    c.flags = static_cast<std::uint32_t>(gen()) & 15u;
    c.timestamp_ns = gen() >> 1;  // below 2^63
    c.timeout_us = kTimeoutMinUs + static_cast<std::uint32_t>(gen() % (kTimeoutMaxUs - kTimeoutMinUs + 1));
    c.echo_session = static_cast<std::uint32_t>(gen());
    c.echo_sequence = static_cast<std::uint32_t>(gen());
    c.velocity = {u(gen), u(gen), u(gen)};
    std::uint8_t buf[kCommandSize];
    encode(c, buf);
    CommandFrame d;
    ASSERT_EQ(decode(buf, sizeof buf, &d), Receipt::kAccepted);
    EXPECT_EQ(d.session, c.session);
    EXPECT_EQ(d.sequence, c.sequence);
    EXPECT_EQ(d.flags, c.flags);
    EXPECT_EQ(d.timestamp_ns, c.timestamp_ns);
    EXPECT_EQ(d.timeout_us, c.timeout_us);
    EXPECT_EQ(d.echo_session, c.echo_session);
    EXPECT_EQ(d.echo_sequence, c.echo_sequence);
    EXPECT_EQ(d.velocity, c.velocity);
  }
}

TEST(PlcProtocol, EveryMalformedFrameIsRejectedWithItsReason) {
  const std::vector<std::uint8_t> good = bytes(goldenCommand());
  CommandFrame out;
  out.sequence = 99;
  auto check = [&](std::vector<std::uint8_t> b, Receipt want) {
    EXPECT_EQ(decode(b.data(), b.size(), &out), want) << toString(want);
    EXPECT_EQ(out.sequence, 99u);  // never decoded
  };
  check({}, Receipt::kShort);  // an empty datagram
  check({good.begin(), good.end() - 1}, Receipt::kShort);
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  check(longer, Receipt::kLong);
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  check(b, Receipt::kBadMagic);
  b = good;
  b[4] = 1;  // version 1
  check(b, Receipt::kBadVersion);
  b = good;
  b[6] = 69;
  check(b, Receipt::kBadLength);
  for (size_t i : {8u, 20u, 33u, 55u, 65u}) {  // one flipped bit anywhere fails the CRC
    b = good;
    b[i] ^= 0x10;
    check(b, Receipt::kBadCrc);
  }
  CommandFrame nan = goldenCommand();  // a NaN velocity with a valid CRC
  nan.velocity[2] = std::nan("");
  check(bytes(nan), Receipt::kBadValue);
  CommandFrame no_session = goldenCommand();
  no_session.session = 0;
  check(bytes(no_session), Receipt::kBadValue);
  // Finding 5: a timestamp from 2^63 on would arrive negative in LCM's int64: refused.
  CommandFrame late_clock = goldenCommand();
  late_clock.timestamp_ns = kTimestampLimit;
  check(bytes(late_clock), Receipt::kBadValue);
  late_clock.timestamp_ns = kTimestampLimit - 1;
  EXPECT_EQ(decode(bytes(late_clock).data(), kCommandSize, &out), Receipt::kAccepted);
  out.sequence = 99;
  // Finding 1: a command timeout of 0 (a PLC timing out between any two frames) or beyond 10 s.
  for (std::uint32_t t : {0u, kTimeoutMinUs - 1, kTimeoutMaxUs + 1, 0xFFFFFFFFu}) {
    CommandFrame bad_timeout = goldenCommand();
    bad_timeout.timeout_us = t;
    check(bytes(bad_timeout), Receipt::kBadValue);
  }
  // A feedback frame where a command is expected, and the other way round: the magic says so.
  check(bytes(goldenFeedback()), Receipt::kBadMagic);
  FeedbackFrame f;
  EXPECT_EQ(decode(good.data(), good.size(), &f), Receipt::kBadMagic);
  // Fewer bytes than the header: short, whatever they hold.
  check({good.begin(), good.begin() + 7}, Receipt::kShort);
}

// The ambiguity of version 2: a frame of another version (version 2's command was 60 bytes) is
// reported as bad_version, not as short or long, since the header is checked before the size.
TEST(PlcProtocol, AFrameOfAnotherVersionIsBadVersionWhateverItsLength) {
  std::vector<std::uint8_t> v2 = bytes(goldenCommand());
  v2[4] = 2;
  v2.resize(60);
  CommandFrame out;
  EXPECT_EQ(decode(v2.data(), v2.size(), &out), Receipt::kBadVersion);
  v2.resize(200);
  EXPECT_EQ(decode(v2.data(), v2.size(), &out), Receipt::kBadVersion);
}

// Finding 5: reserved bits are cleared on receipt, so they are neither acted on nor passed on.
TEST(PlcProtocol, ReservedBitsAreClearedOnReceipt) {
  CommandFrame c = goldenCommand();
  c.flags = kFlagEnable | 0xFFFF0000u;
  CommandFrame dc;
  ASSERT_EQ(decode(bytes(c).data(), kCommandSize, &dc), Receipt::kAccepted);
  EXPECT_EQ(dc.flags, kFlagEnable);
  FeedbackFrame f = goldenFeedback();
  f.status = kStatusEnabled | 0x80000008u;
  f.flags = kFeedbackCasterValid | 0x10u;
  FeedbackFrame df;
  ASSERT_EQ(decode(bytes(f).data(), kFeedbackSize, &df), Receipt::kAccepted);
  EXPECT_EQ(df.status, kStatusEnabled);
  EXPECT_EQ(df.flags, kFeedbackCasterValid);
}

// Each check comes in the documented order: a frame failing several is counted under the first.
TEST(PlcProtocol, TheChecksComeInTheDocumentedOrder) {
  std::vector<std::uint8_t> b = bytes(goldenCommand());
  CommandFrame out;
  b[4] = 9;     // bad version ...
  b[6] = 1;     // ... and bad length ...
  b[20] ^= 1;   // ... and bad CRC: the version decides
  EXPECT_EQ(decode(b.data(), b.size(), &out), Receipt::kBadVersion);
  b[0] = 'X';  // and the magic comes before
  EXPECT_EQ(decode(b.data(), b.size(), &out), Receipt::kBadMagic);
  b.push_back(0);  // and the size comes after the header
  EXPECT_EQ(decode(b.data(), b.size(), &out), Receipt::kBadMagic);
  b[0] = 'O';
  b[4] = kVersion;
  EXPECT_EQ(decode(b.data(), b.size(), &out), Receipt::kLong);
  // A NaN with a broken CRC is a CRC error (the value is never looked at).
  CommandFrame nan = goldenCommand();
  nan.velocity[0] = std::nan("");
  b = bytes(nan);
  b[40] ^= 1;
  EXPECT_EQ(decode(b.data(), b.size(), &out), Receipt::kBadCrc);
  // Foreign comes first of all: not even decoded.
  Receiver<CommandFrame> r;
  EXPECT_EQ(r.receive(0, b.data(), 0, false, &out), Receipt::kForeign);
  EXPECT_EQ(r.counters().count(Receipt::kForeign), 1);
  EXPECT_EQ(r.counters().count(Receipt::kShort), 0);
}

TEST(PlcProtocol, SessionTrackerSeesDuplicatesReorderingGapsAndWrap) {
  SessionTracker<std::uint32_t> t;
  using V = SessionTracker<std::uint32_t>::Verdict;
  std::uint64_t gaps;
  EXPECT_EQ(t.check(7, 10, 0, false, &gaps), V::kNewSession);
  EXPECT_EQ(t.check(7, 11, 1, false, &gaps), V::kAccept);
  EXPECT_EQ(gaps, 0u);
  EXPECT_EQ(t.check(7, 11, 2, false, &gaps), V::kDuplicate);
  EXPECT_EQ(t.check(7, 9, 3, false, &gaps), V::kOutOfOrder);
  EXPECT_EQ(t.check(7, 15, 4, false, &gaps), V::kAccept);
  EXPECT_EQ(gaps, 3u);
  SessionTracker<std::uint32_t> w;
  w.check(3, 0xFFFFFFFEu, 0, false, &gaps);
  EXPECT_EQ(w.check(3, 1, 1, false, &gaps), V::kAccept);  // wrapped
  EXPECT_EQ(gaps, 2u);
}

constexpr std::int64_t kMs = 1'000'000;        // [ns]
constexpr std::uint32_t kBridgeSession = 0x1A2B3C4D;  // the receiving bridge's own session

// A bridge's receiver of feedback (silence 100 ms), fed frames of PLC sessions at times.
struct FeedbackReceiver {
  Receiver<FeedbackFrame> r{kBridgeSession};
  FeedbackFrame f = goldenFeedback(), out;
  FeedbackReceiver() { r.setSilence(100 * kMs); }
  Receipt receive(std::int64_t t, std::uint32_t session, std::uint32_t seq,
                  std::uint32_t echo_seq) {
    f.session = session;
    f.sequence = seq;
    f.echo_session = kBridgeSession;
    f.echo_sequence = echo_seq;
    const std::vector<std::uint8_t> b = bytes(f);
    return r.receive(t, b.data(), b.size(), true, &out);
  }
};

// Finding 1 of version 1: a restarted PLC (a new session, its sequence back at 1) is followed at
// once, since its first reply answers a newer frame than the old session ever did, and a late
// frame of the old session, which answers an older one, cannot switch back.
TEST(PlcProtocol, ARestartedPeerIsFollowedAtOnceAndTheOldSessionStaysOut) {
  FeedbackReceiver fr;
  EXPECT_EQ(fr.receive(0, 0xAAAA, 0x21e4, 100), Receipt::kAccepted);
  EXPECT_TRUE(fr.r.newSession());
  EXPECT_EQ(fr.receive(4 * kMs, 0xAAAA, 0x21e5, 101), Receipt::kAccepted);
  EXPECT_FALSE(fr.r.newSession());
  EXPECT_EQ(fr.receive(8 * kMs, 0xBBBB, 1, 102), Receipt::kAccepted);  // the PLC restarted
  EXPECT_TRUE(fr.r.newSession());
  EXPECT_EQ(fr.out.sequence, 1u);
  EXPECT_EQ(fr.receive(9 * kMs, 0xAAAA, 0x21e6, 101), Receipt::kOldSession);  // still on the wire
  EXPECT_EQ(fr.receive(12 * kMs, 0xBBBB, 2, 103), Receipt::kAccepted);
  EXPECT_EQ(fr.receive(13 * kMs, 0xBBBB, 2, 103), Receipt::kDuplicate);
  EXPECT_EQ(fr.receive(16 * kMs, 0xBBBB, 5, 104), Receipt::kAccepted);
  const ReceiverCounters& k = fr.r.counters();
  EXPECT_EQ(k.sessions, 2);
  EXPECT_EQ(k.sequence_gaps, 2);
  EXPECT_EQ(k.count(Receipt::kAccepted), 5);
  EXPECT_EQ(k.count(Receipt::kOldSession), 1);
  EXPECT_EQ(k.count(Receipt::kDuplicate), 1);
  EXPECT_EQ(k.count(Receipt::kOutOfOrder), 0);  // a restart is never mistaken for reordering
  EXPECT_EQ(k.rejected(), 2);
}

// Hazard 4 of version 2: a stray frame of the session before last was accepted as a new
// session, and from then on every frame of the real one was old_session. Now a live session
// cannot be displaced by a frame that answers nothing newer, whichever session it names.
TEST(PlcProtocol, AStrayFrameFromSessionsBackCannotLockTheLinkOut) {
  FeedbackReceiver fr;
  fr.receive(0, 0xA, 1, 10);
  fr.receive(4 * kMs, 0xB, 1, 11);  // restart: B
  fr.receive(8 * kMs, 0xC, 1, 12);  // restart: C, the current one
  std::int64_t t = 8 * kMs;
  std::uint32_t seq = 1, echo = 12;
  for (int i = 0; i < 50; ++i) {
    t += 4 * kMs;
    ASSERT_EQ(fr.receive(t, 0xC, ++seq, ++echo), Receipt::kAccepted) << i;
    if (i % 10 == 5) {  // late frames of A and B, and a stray never seen, between C's
      EXPECT_EQ(fr.receive(t + kMs, 0xA, 7, 10), Receipt::kOldSession);
      EXPECT_EQ(fr.receive(t + kMs, 0xB, 3, 11), Receipt::kOldSession);
      EXPECT_EQ(fr.receive(t + kMs, 0xD, 900, 5), Receipt::kOldSession);
    }
  }
  EXPECT_EQ(fr.r.peerSession(), 0xCu);
  EXPECT_EQ(fr.r.counters().sessions, 3);
  EXPECT_EQ(fr.r.counters().count(Receipt::kOldSession), 15);
}

// Rule 11, 2: a session that has been silent for the silence time gives way to any other, so
// even a stray frame adopted in a silence leaves the live peer locked out only for that long.
TEST(PlcProtocol, ASilentSessionGivesWayAndAStrayAdoptedInASilenceDoesNotLast) {
  FeedbackReceiver fr;
  fr.receive(0, 0xC, 1, 1);
  fr.receive(4 * kMs, 0xC, 2, 2);
  // 100 ms without C: a stray frame (answering nothing newer) is adopted.
  EXPECT_EQ(fr.receive(104 * kMs, 0xD, 50, 1), Receipt::kAccepted);
  EXPECT_TRUE(fr.r.newSession());
  // C comes back: its frames are refused only until the stray has been silent for 100 ms ...
  EXPECT_EQ(fr.receive(150 * kMs, 0xC, 3, 1), Receipt::kOldSession);
  EXPECT_EQ(fr.receive(203 * kMs, 0xC, 4, 1), Receipt::kOldSession);
  EXPECT_EQ(fr.receive(204 * kMs, 0xC, 5, 1), Receipt::kAccepted);
  EXPECT_EQ(fr.r.peerSession(), 0xCu);
  // ... or at once if C answers a frame of ours that the stray never did.
  FeedbackReceiver g;
  g.receive(0, 0xC, 1, 1);
  g.receive(104 * kMs, 0xD, 50, 1);
  EXPECT_EQ(g.receive(108 * kMs, 0xC, 2, 30), Receipt::kAccepted);
}

// The PLC's side has no echo of a new bridge (it has not heard the PLC yet): a restarted bridge
// is adopted once the old session has been silent for the command timeout its frames carried.
TEST(PlcProtocol, APlcAdoptsANewBridgeSessionOnceTheOldOneIsSilent) {
  Receiver<CommandFrame> r(0x0BADCAFE);
  r.setSilence(20 * kMs);
  CommandFrame c = goldenCommand(), out;
  auto receive = [&](std::int64_t t, std::uint32_t session, std::uint32_t seq) {
    c.session = session;
    c.sequence = seq;
    return r.receive(t, bytes(c).data(), kCommandSize, true, &out);
  };
  EXPECT_EQ(receive(0, 0x1, 1), Receipt::kAccepted);
  EXPECT_EQ(receive(4 * kMs, 0x1, 2), Receipt::kAccepted);
  EXPECT_EQ(receive(10 * kMs, 0x2, 1), Receipt::kOldSession);  // 0x1 is live
  EXPECT_EQ(receive(24 * kMs, 0x2, 2), Receipt::kAccepted);    // 20 ms of silence
  EXPECT_EQ(receive(25 * kMs, 0x1, 3), Receipt::kOldSession);
  EXPECT_EQ(r.counters().sessions, 2);
}

// Finding 6: every rejection reason has its own count.
TEST(PlcProtocol, EachRejectionReasonHasItsOwnCounter) {
  Receiver<CommandFrame> r;
  r.setSilence(20 * kMs);
  CommandFrame out;
  std::vector<std::uint8_t> good = bytes(goldenCommand());
  std::int64_t t = 0;
  auto feed = [&](std::vector<std::uint8_t> b, bool from_peer = true) {
    return r.receive(t += kMs, b.data(), b.size(), from_peer, &out);
  };
  feed(good);
  feed(good, /*from_peer=*/false);
  feed({});
  feed({good.begin(), good.begin() + 10});
  std::vector<std::uint8_t> b = good;
  b.push_back(1);
  feed(b);
  b = good;
  b[1] = 'X';
  feed(b);
  b = good;
  b[4] = 1;
  feed(b);
  b = good;
  b[6] = 0;
  feed(b);
  b = good;
  b[30] ^= 4;
  feed(b);
  CommandFrame nan = goldenCommand();
  nan.velocity[1] = std::numeric_limits<double>::infinity();
  feed(bytes(nan));
  feed(good);  // duplicate
  CommandFrame older = goldenCommand();
  older.sequence -= 1;
  feed(bytes(older));
  CommandFrame other = goldenCommand();
  other.session = 0x77;
  feed(bytes(other));  // another session while the current one is live
  t += 100 * kMs;
  feed(bytes(other));  // adopted after a silence
  const ReceiverCounters& k = r.counters();
  const std::vector<std::pair<Receipt, int>> want = {
      {Receipt::kAccepted, 2},   {Receipt::kForeign, 1},    {Receipt::kShort, 2},
      {Receipt::kLong, 1},       {Receipt::kBadMagic, 1},   {Receipt::kBadVersion, 1},
      {Receipt::kBadLength, 1},  {Receipt::kBadCrc, 1},     {Receipt::kBadValue, 1},
      {Receipt::kOldSession, 1}, {Receipt::kDuplicate, 1},  {Receipt::kOutOfOrder, 1}};
  ASSERT_EQ(static_cast<int>(want.size()), kReceiptCount);
  for (const auto& [receipt, n] : want) EXPECT_EQ(k.count(receipt), n) << toString(receipt);
  EXPECT_EQ(k.sessions, 2);
}

}  // namespace
}  // namespace odd::link
