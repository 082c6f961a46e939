// The PLC protocol codec: golden bytes (made independently with Python's struct and zlib),
// round trips, and every rejection of docs/plc_protocol.md.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "offset_diff_drive/link/plc_protocol.h"

namespace odd::plc {
namespace {

std::vector<std::uint8_t> fromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (size_t i = 0; i < hex.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

// scripts: struct.pack("<4sHHIIQIIddd", b"ODDC", 1, 60, 0x01020304, 1, 123456789012345, 20000,
// 0, 1.5, -2.25, 0.125) + crc32.
const char* kGoldenCommand =
    "4f44444301003c00040302010100000079df0d8648700000204e000000000000000000000000f83f0000000000"
    "0002c0000000000000c03f9cda60ec";
const char* kGoldenFeedback =
    "4f44444601007c004d00000004030201b168de3a0000000092100000010000000000000001000000000000000000"
    "f03f000000000000004000000000000008c0000000000000e03f000000000000e0bf000000000000d03f000000"
    "000000f43f000000000000f8bf0000000000000000182d4454fb21f9bf97a5d76f";

CommandFrame goldenCommand() {
  CommandFrame f;
  f.sequence = 0x01020304;
  f.flags = kFlagEnable;
  f.timestamp_ns = 123456789012345ull;
  f.timeout_us = 20000;
  f.velocity = {1.5, -2.25, 0.125};
  return f;
}

FeedbackFrame goldenFeedback() {
  FeedbackFrame f;
  f.sequence = 77;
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

TEST(PlcProtocol, Crc32IsZlibs) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xCBF43926u);
}

TEST(PlcProtocol, CommandMatchesGoldenBytes) {
  std::vector<std::uint8_t> buf(kCommandSize);
  encode(goldenCommand(), buf.data());
  EXPECT_EQ(buf, fromHex(kGoldenCommand));
  CommandFrame d;
  ASSERT_EQ(decode(buf.data(), buf.size(), &d), DecodeError::kOk);
  EXPECT_EQ(d.sequence, 0x01020304u);
  EXPECT_EQ(d.timeout_us, 20000u);
  EXPECT_EQ(d.velocity[1], -2.25);
}

TEST(PlcProtocol, FeedbackMatchesGoldenBytes) {
  std::vector<std::uint8_t> buf(kFeedbackSize);
  encode(goldenFeedback(), buf.data());
  EXPECT_EQ(buf, fromHex(kGoldenFeedback));
  FeedbackFrame d;
  ASSERT_EQ(decode(buf.data(), buf.size(), &d), DecodeError::kOk);
  EXPECT_EQ(d.echo_sequence, 0x01020304u);
  EXPECT_EQ(d.caster_angle, -1.5707963267948966);
  EXPECT_EQ(d.torque[1], -1.5);
}

TEST(PlcProtocol, RandomFramesRoundTrip) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-100, 100);
  for (int i = 0; i < 1000; ++i) {
    CommandFrame c;
    c.sequence = static_cast<std::uint32_t>(gen());
    c.flags = static_cast<std::uint32_t>(gen()) & 7u;
    c.timestamp_ns = gen();
    c.timeout_us = static_cast<std::uint32_t>(gen());
    c.velocity = {u(gen), u(gen), u(gen)};
    std::uint8_t buf[kCommandSize];
    encode(c, buf);
    CommandFrame d;
    ASSERT_EQ(decode(buf, sizeof buf, &d), DecodeError::kOk);
    EXPECT_EQ(d.sequence, c.sequence);
    EXPECT_EQ(d.flags, c.flags);
    EXPECT_EQ(d.timestamp_ns, c.timestamp_ns);
    EXPECT_EQ(d.velocity, c.velocity);
  }
}

TEST(PlcProtocol, EveryMalformedFrameIsRejectedWithItsReason) {
  std::vector<std::uint8_t> good(kCommandSize);
  encode(goldenCommand(), good.data());
  CommandFrame out;
  out.sequence = 99;
  auto check = [&](std::vector<std::uint8_t> b, DecodeError want) {
    EXPECT_EQ(decode(b.data(), b.size(), &out), want) << toString(want);
    EXPECT_EQ(out.sequence, 99u);  // never decoded
  };
  check({good.begin(), good.end() - 1}, DecodeError::kShort);
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  check(longer, DecodeError::kLong);
  std::vector<std::uint8_t> b = good;
  b[0] = 'X';
  check(b, DecodeError::kBadMagic);
  b = good;
  b[4] = 2;
  check(b, DecodeError::kBadVersion);
  b = good;
  b[6] = 61;
  check(b, DecodeError::kBadLength);
  for (size_t i : {8u, 20u, 33u, 55u, 57u}) {  // one flipped bit anywhere fails the CRC
    b = good;
    b[i] ^= 0x10;
    check(b, DecodeError::kBadCrc);
  }
  // A NaN velocity with a valid CRC.
  CommandFrame nan = goldenCommand();
  nan.velocity[2] = std::nan("");
  b.assign(kCommandSize, 0);
  encode(nan, b.data());
  check(b, DecodeError::kBadValue);
  // A feedback frame where a command is expected, and the other way round.
  std::vector<std::uint8_t> fb(kFeedbackSize);
  encode(goldenFeedback(), fb.data());
  check(fb, DecodeError::kLong);
  FeedbackFrame f;
  EXPECT_EQ(decode(good.data(), good.size(), &f), DecodeError::kShort);
}

TEST(PlcProtocol, SequenceTrackerSeesDuplicatesReorderingLossAndWrap) {
  SequenceTracker t;
  std::uint32_t lost;
  EXPECT_EQ(t.check(10, &lost), SequenceTracker::Verdict::kAccept);
  EXPECT_EQ(t.check(11, &lost), SequenceTracker::Verdict::kAccept);
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(t.check(11, &lost), SequenceTracker::Verdict::kDuplicate);
  EXPECT_EQ(t.check(9, &lost), SequenceTracker::Verdict::kOutOfOrder);
  EXPECT_EQ(t.check(15, &lost), SequenceTracker::Verdict::kAccept);
  EXPECT_EQ(lost, 3u);
  SequenceTracker w;
  w.check(0xFFFFFFFEu, &lost);
  EXPECT_EQ(w.check(1, &lost), SequenceTracker::Verdict::kAccept);  // wrapped
  EXPECT_EQ(lost, 2u);
}

}  // namespace
}  // namespace odd::plc
