// The LCM receive without LCM's thread (src/common/lcm_receiver.cpp) against LCM's own encoder
// and sockets: what lcm::LCM publishes arrives whole, other channels (a name's prefix and its
// extensions among them) and other groups never reach receive() while the kernel filters, the
// same are dropped in user space without the filter, fragments of a large message are counted,
// and it lives beside LCM's own subscribers on the port. Its own main() moves into a private
// network namespace first: the multicast stays in there.
#include <gtest/gtest.h>
#include <sched.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <string>
#include <vector>

#include "../src/common/lcm_receiver.h"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"

namespace odd::common {
namespace {

std::string g_netns_error;  // empty when the private namespace is up
const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";
using Result = LcmReceiver::Result;

odd_lcm::axis_feedback_t feedback(std::int64_t sequence) {
  odd_lcm::axis_feedback_t f{};
  f.plc_sequence = sequence;
  f.position[0] = 0.25 * sequence;
  f.caster_angle = -1.5;
  f.caster_valid = true;
  return f;
}

// The next message receive() hands out within about a second, or kNothing.
Result next(LcmReceiver& r, LcmReceiver::Message* m) {
  for (int i = 0; i < 50; ++i) {
    const Result got = r.receive(20, m);
    if (got != Result::kNothing) return got;
  }
  return Result::kNothing;
}

// The next message decoded whole as T, from the channel of that index.
template <typename T>
::testing::AssertionResult nextIs(LcmReceiver& r, int channel, T* out) {
  LcmReceiver::Message m;
  if (next(r, &m) != Result::kMessage) return ::testing::AssertionFailure() << "no message";
  if (m.channel != channel) return ::testing::AssertionFailure() << "channel " << m.channel;
  const int n = static_cast<int>(m.size);
  if (out->decode(m.data, 0, n) != n) return ::testing::AssertionFailure() << "undecodable";
  return ::testing::AssertionSuccess();
}

class LcmReceiverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!g_netns_error.empty()) GTEST_SKIP() << "no private network namespace: " << g_netns_error;
    ASSERT_TRUE(lcm_.good());
  }
  lcm::LCM lcm_{kUrl};
};

TEST_F(LcmReceiverTest, ReceivesWhatLcmPublishesDecodableAsSent) {
  LcmReceiver r(kUrl, {"ODD_AXIS_FEEDBACK", "ODD_BRIDGE_STATUS"});
  EXPECT_TRUE(r.kernelFiltered());
  const odd_lcm::axis_feedback_t sent = feedback(42);
  lcm_.publish("ODD_AXIS_FEEDBACK", &sent);
  odd_lcm::bridge_status_t status{};
  status.reason = "running";
  lcm_.publish("ODD_BRIDGE_STATUS", &status);

  odd_lcm::axis_feedback_t got;
  ASSERT_TRUE(nextIs(r, 0, &got));
  EXPECT_EQ(got.plc_sequence, 42);
  EXPECT_EQ(got.position[0], 10.5);
  EXPECT_EQ(got.caster_angle, -1.5);
  odd_lcm::bridge_status_t s;
  ASSERT_TRUE(nextIs(r, 1, &s));
  EXPECT_EQ(s.reason, "running");
  EXPECT_EQ(r.counters().messages, 2);
}

// Publishes on names around "FEEDBACK" (its prefix, extensions, another) and on another group,
// then one message on FEEDBACK itself: the message that arrives is that one.
void publishAround(lcm::LCM& lcm, int rounds) {
  lcm::LCM other_group("udpm://239.255.76.68:7667?ttl=0");
  const odd_lcm::axis_feedback_t noise = feedback(-1);
  for (int i = 0; i < rounds; ++i) {
    for (const char* c : {"FEEDBAC", "FEEDBACKX", "FEEDBACK_", "COMMAND", "F"}) {
      lcm.publish(c, &noise);
    }
    other_group.publish("FEEDBACK", &noise);
  }
  const odd_lcm::axis_feedback_t wanted = feedback(7);
  lcm.publish("FEEDBACK", &wanted);
}

TEST_F(LcmReceiverTest, TheKernelDropsOtherChannelsAndGroupsBeforeReceive) {
  LcmReceiver r(kUrl, {"FEEDBACK", "STATUS"});
  ASSERT_TRUE(r.kernelFiltered());
  publishAround(lcm_, 20);
  odd_lcm::axis_feedback_t got;
  ASSERT_TRUE(nextIs(r, 0, &got));
  EXPECT_EQ(got.plc_sequence, 7);
  EXPECT_EQ(r.counters().other_channels, 0);  // not one of the 100 woke it
  EXPECT_EQ(r.counters().malformed, 0);
  LcmReceiver::Message m;
  EXPECT_EQ(r.receive(0, &m), Result::kNothing);
}

TEST_F(LcmReceiverTest, WithoutTheKernelsFilterReceiveDropsTheSameItself) {
  LcmReceiver r(kUrl, {"FEEDBACK", "STATUS"}, LcmReceiver::Filter::kUserSpace);
  EXPECT_FALSE(r.kernelFiltered());
  publishAround(lcm_, 20);
  odd_lcm::axis_feedback_t got;
  ASSERT_TRUE(nextIs(r, 0, &got));
  EXPECT_EQ(got.plc_sequence, 7);
  EXPECT_EQ(r.counters().other_channels, 100);  // the other group's 20 never came
}

// Every length of a name, 1 to 63 characters, the kernel's filter compares in words, half-words
// and bytes: a message on the name arrives, none on its prefix, its extension or a name that
// differs in its last character; nor does a message on a later channel of the list go missing
// where it is too short for an earlier channel's comparison (an empty payload).
TEST_F(LcmReceiverTest, TheFilterTellsEveryLengthOfANameFromItsNeighbours) {
  const std::uint8_t payload[] = {42};
  for (std::size_t n = 1; n <= 63; ++n) {
    std::string name;
    for (std::size_t i = 0; i < n; ++i) name += static_cast<char>('A' + i % 26);
    std::string last = name;
    last.back() = '~';
    const std::string longest(63, 'z');
    LcmReceiver r(kUrl, {longest, name});
    ASSERT_TRUE(r.kernelFiltered());
    for (const std::string& other : {name.substr(0, n - 1), name + "A", name + "\x01", last}) {
      if (!other.empty()) lcm_.publish(other, payload, sizeof payload);
    }
    lcm_.publish(name, payload, 0);
    LcmReceiver::Message m;
    ASSERT_EQ(next(r, &m), Result::kMessage) << n << " characters";
    EXPECT_EQ(m.channel, 1) << n;
    EXPECT_EQ(m.size, 0u) << n;
    EXPECT_EQ(r.counters().other_channels, 0) << n << ": another name got through";
    EXPECT_EQ(r.receive(0, &m), Result::kNothing) << n;
  }
}

TEST_F(LcmReceiverTest, CountsTheFragmentsOfALargeMessageAndGoesOn) {
  LcmReceiver r(kUrl, {"STATUS"});
  odd_lcm::bridge_status_t large{};
  large.reason = std::string(100000, 'x');  // above 65499 bytes: LCM sends it in fragments
  lcm_.publish("STATUS", &large);
  odd_lcm::bridge_status_t small{};
  small.reason = "after";
  lcm_.publish("STATUS", &small);
  odd_lcm::bridge_status_t got;
  ASSERT_TRUE(nextIs(r, 0, &got));
  EXPECT_EQ(got.reason, "after");
  EXPECT_EQ(r.counters().fragments, 2);  // 100 kB in pieces of at most 65487
}

TEST_F(LcmReceiverTest, SharesThePortWithLcmsOwnSubscribersAndAnotherReceiver) {
  struct Seen {
    int n = 0;
    void on(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::axis_feedback_t*) { ++n; }
  } seen;
  lcm::LCM subscriber(kUrl);
  subscriber.subscribe("FEEDBACK", &Seen::on, &seen);
  LcmReceiver a(kUrl, {"FEEDBACK"}), b(kUrl, {"FEEDBACK"});
  const odd_lcm::axis_feedback_t f = feedback(3);
  lcm_.publish("FEEDBACK", &f);
  LcmReceiver::Message m;
  EXPECT_EQ(next(a, &m), Result::kMessage);
  EXPECT_EQ(next(b, &m), Result::kMessage);
  for (int i = 0; i < 50 && seen.n == 0; ++i) subscriber.handleTimeout(20);
  EXPECT_EQ(seen.n, 1);
}

TEST_F(LcmReceiverTest, ReturnsNothingAtTheTimeout) {
  LcmReceiver r(kUrl, {"QUIET"});
  LcmReceiver::Message m;
  EXPECT_EQ(r.receive(0, &m), Result::kNothing);
  EXPECT_EQ(r.receive(10, &m), Result::kNothing);
  EXPECT_EQ(r.counters().messages, 0);
}

TEST(LcmReceiverArguments, RefusesABadUrlOrChannelSayingWhich) {
  EXPECT_THROW(LcmReceiver("file:///tmp/x.lcm", {"A"}), std::invalid_argument);
  EXPECT_THROW(LcmReceiver(kUrl, {""}), std::invalid_argument);
  EXPECT_THROW(LcmReceiver(kUrl, {"A", "B", "A"}), std::invalid_argument);  // which one gets it?
  EXPECT_THROW(LcmReceiver("udpm://239.1.2.3", {"A"}), std::invalid_argument);  // no port
  try {
    LcmReceiver(kUrl, {"A", std::string(64, 'c')});
    ADD_FAILURE() << "a 64-character channel accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("is not 1 to 63 characters"), std::string::npos);
  }
}

}  // namespace
}  // namespace odd::common

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  // A private network namespace with a multicast-capable loopback: LCM stays in here.
  if (::unshare(CLONE_NEWNET) != 0) {
    odd::common::g_netns_error = std::string("unshare(CLONE_NEWNET): ") + std::strerror(errno) +
                                 " (needs root or CAP_SYS_ADMIN)";
  } else if (std::system("ip link set lo up && ip link set lo multicast on && "
                         "ip route add 224.0.0.0/4 dev lo") != 0) {
    odd::common::g_netns_error = "could not configure the loopback with ip(8)";
  }
  return RUN_ALL_TESTS();
}
