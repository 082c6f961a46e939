// The link's misbehaviour on a PLC's replies (link/reply_faults.h), which plc_emulator's flags
// and physics_node's drop and corrupt fractions are: each reply turned into what the bridge
// then receives, counted by the index the flags name.
#include <gtest/gtest.h>

#include <numeric>

#include "offset_diff_drive/config/error.h"
#include "offset_diff_drive/link/reply_faults.h"

namespace odd::link {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// Reply k is 64 bytes of the value k, so that what comes out says which reply it was.
std::vector<Outgoing> passReplies(FaultyReplies& f, int n, std::vector<bool>* sent = nullptr) {
  std::vector<Outgoing> out;
  for (int k = 1; k <= n; ++k) {
    const std::vector<std::uint8_t> reply(64, static_cast<std::uint8_t>(k));
    const bool s = f.pass(0.004 * k, 4 * kMs * k, reply.data(), reply.size(), &out);
    if (sent) sent->push_back(s);
  }
  return out;
}

std::vector<int> order(const std::vector<Outgoing>& out) {
  std::vector<int> ids;
  for (const Outgoing& o : out) ids.push_back(o.bytes.empty() ? 0 : o.bytes[0]);
  return ids;
}

TEST(ReplyFaults, WithoutFaultsEachReplyGoesOutOnceAtOnce) {
  FaultyReplies f{ReplyFaults{}};
  const std::vector<Outgoing> out = passReplies(f, 5);
  EXPECT_EQ(order(out), (std::vector<int>{1, 2, 3, 4, 5}));
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].due_ns, 4 * kMs * static_cast<std::int64_t>(i + 1));
    EXPECT_FALSE(out[i].foreign);
    EXPECT_EQ(out[i].bytes.size(), 64u);
  }
  EXPECT_EQ(f.replies(), 5u);
  EXPECT_EQ(f.dropped(), 0u);
}

TEST(ReplyFaults, EveryNthReplyIsDroppedDuplicatedReorderedOrMarked) {
  ReplyFaults s;
  s.drop_every = 3;
  FaultyReplies drop(s);
  std::vector<bool> sent;
  EXPECT_EQ(order(passReplies(drop, 7, &sent)), (std::vector<int>{1, 2, 4, 5, 7}));
  EXPECT_EQ(sent, (std::vector<bool>{true, true, false, true, true, false, true}));
  EXPECT_EQ(drop.dropped(), 2u);

  s = {};
  s.duplicate_every = 2;
  s.empty_every = 3;
  s.foreign_every = 4;
  FaultyReplies many(s);
  const std::vector<Outgoing> out = passReplies(many, 4);
  EXPECT_EQ(order(out), (std::vector<int>{1, 2, 2, 3, 0, 4, 4, 4}));
  EXPECT_TRUE(out.back().foreign);  // the 4th: duplicated, then from the foreign port
  EXPECT_FALSE(out[6].foreign);

  s = {};
  s.reorder_every = 2;
  FaultyReplies reorder(s);
  EXPECT_EQ(order(passReplies(reorder, 5)), (std::vector<int>{1, 3, 2, 5, 4}));

  s = {};
  s.corrupt_every = 2;
  s.truncate_every = 3;
  FaultyReplies mark(s);
  const std::vector<Outgoing> m = passReplies(mark, 3);
  EXPECT_EQ(m[0].bytes[kCorruptByte], 1);
  EXPECT_EQ(m[1].bytes[kCorruptByte], 2 ^ 1);  // one bit of one byte
  EXPECT_EQ(std::accumulate(m[1].bytes.begin(), m[1].bytes.end(), 0), 64 * 2 + 1);
  EXPECT_EQ(m[2].bytes.size(), 64u - kTruncateBytes);
  EXPECT_EQ(mark.corrupted(), 1u);
}

TEST(ReplyFaults, DelayAndSilenceShiftAndWithholdReplies) {
  ReplyFaults s;
  s.delay_ms = 2.5;
  s.silent_after = 0.010;  // replies 3 and 4 (t = 12 and 16 ms) fall in [10, 18) ms
  s.silent_for = 0.008;
  FaultyReplies f(s);
  const std::vector<Outgoing> out = passReplies(f, 6);
  EXPECT_EQ(order(out), (std::vector<int>{1, 2, 5, 6}));
  EXPECT_EQ(out[0].due_ns, 4 * kMs + 2'500'000);
  EXPECT_EQ(f.dropped(), 2u);
}

TEST(ReplyFaults, FractionsHoldOverManyReplies) {
  ReplyFaults s;
  s.drop_fraction = 0.1;
  s.corrupt_fraction = 0.05;
  s.seed = 7;
  FaultyReplies f(s);
  const int n = 20000;
  const std::vector<Outgoing> out = passReplies(f, n);
  EXPECT_NEAR(1.0 - double(out.size()) / n, 0.1, 0.01);
  EXPECT_NEAR(double(f.corrupted()) / double(out.size()), 0.05, 0.006);
  EXPECT_EQ(out.size() + f.dropped(), static_cast<size_t>(n));
  FaultyReplies again(s);  // the same seed draws the same replies
  EXPECT_EQ(order(passReplies(again, n)), order(out));
}

TEST(ReplyFaults, BadSettingsAreRefusedNamingThem) {
  auto refused = [](ReplyFaults s, const std::string& words) {
    try {
      FaultyReplies f(s, "plc_emulator");
      ADD_FAILURE() << "accepted: " << words;
    } catch (const config::Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  ReplyFaults s;
  s.drop_every = -1;
  refused(s, "plc_emulator: 'drop_every' must be >= 0");
  s = {};
  s.corrupt_fraction = 1.01;
  refused(s, "'corrupt_fraction' must be in [0, 1]");
  s = {};
  s.drop_fraction = std::nan("");
  refused(s, "'drop_fraction'");
  s = {};
  s.delay_ms = -0.1;
  refused(s, "'delay_ms'");
}

}  // namespace
}  // namespace odd::link
