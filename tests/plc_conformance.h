// The PLC's side of docs/plc_protocol.md checked from the outside, over UDP, on any PLC
// stand-in: plc_emulator (tests/test_bridge_link.cpp) and physics_node (tests/ros/physics.test)
// pass the same cases. A PlcClient plays the bridge on the loopback.
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "offset_diff_drive/link/plc_protocol.h"

namespace odd::test {

/// The bridge's end of a link to a PLC on 127.0.0.1:port, one frame at a time.
class PlcClient {
 public:
  explicit PlcClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in local{};
    local.sin_family = AF_INET;
    local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local);
    plc_.sin_family = AF_INET;
    plc_.sin_port = htons(static_cast<std::uint16_t>(port));
    plc_.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  }
  ~PlcClient() { ::close(fd_); }
  PlcClient(const PlcClient&) = delete;
  PlcClient& operator=(const PlcClient&) = delete;

  std::uint32_t session = 0xC0FFEE01, sequence = 0;
  /// The frames' command timeout: 0.2 s, since this client and the stand-in share a loaded,
  /// non-real-time machine with the other tests (a 50 ms one latched TIMEOUT in a CI run).
  std::uint32_t timeout_us = 200000;
  /// The PLC session and feedback sequence the frames echo: learned from each reply, as the
  /// bridge does (the power-up rule: ENABLE counts only with the PLC's own session).
  std::uint32_t plc_session = 0, plc_sequence = 0;

  /// The next frame of this session (encoded).
  std::vector<std::uint8_t> frame(std::uint32_t flags, std::array<double, 3> v = {}) {
    link::CommandFrame f;
    f.session = session;
    f.sequence = ++sequence;
    f.timestamp_ns = static_cast<std::uint64_t>(
        std::chrono::steady_clock::now().time_since_epoch().count());
    f.flags = flags;
    f.timeout_us = timeout_us;
    f.echo_session = plc_session;
    f.echo_sequence = plc_sequence;
    f.velocity = v;
    std::vector<std::uint8_t> b(link::kCommandSize);
    link::encode(f, b.data());
    return b;
  }
  /// A frame's CRC made right again after an edit (so that a later check is what rejects it).
  static void reseal(std::vector<std::uint8_t>& b) {
    const std::uint32_t c = link::crc32(b.data(), link::kCommandSize - 4);
    for (int i = 0; i < 4; ++i)
      b[link::kCommandSize - 4 + i] = static_cast<std::uint8_t>(c >> (8 * i));
  }
  /// Sends b and waits up to `wait_ms` for a reply (decoded; nullopt for none or a bad one).
  std::optional<link::FeedbackFrame> exchange(const std::vector<std::uint8_t>& b,
                                              int wait_ms = 100) {
    drain();
    ::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<const sockaddr*>(&plc_), sizeof plc_);
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, wait_ms) <= 0) return std::nullopt;
    std::uint8_t buf[512];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    link::FeedbackFrame f;
    if (n < 0 || link::decode(buf, static_cast<std::size_t>(n), &f) != link::Receipt::kAccepted) {
      return std::nullopt;
    }
    plc_session = f.session;
    plc_sequence = f.sequence;
    return f;
  }
  std::optional<link::FeedbackFrame> command(std::uint32_t flags, std::array<double, 3> v = {}) {
    return exchange(frame(flags, v));
  }
  /// Disabled frames until the PLC answers (it adopts this session once the previous one, of
  /// another client, has been silent for its command timeout); false after `seconds`.
  bool connect(double seconds = 2.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (command(0)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(4));
    }
    return false;
  }
  /// Commands every 4 ms for `seconds`; returns the last reply.
  std::optional<link::FeedbackFrame> drive(double seconds, std::uint32_t flags,
                                           std::array<double, 3> v = {}) {
    std::optional<link::FeedbackFrame> last;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    auto next = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < end) {
      if (auto r = command(flags, v)) last = r;
      next += std::chrono::milliseconds(4);
      std::this_thread::sleep_until(next);
    }
    return last;
  }

 private:
  void drain() {
    std::uint8_t buf[512];
    while (::recv(fd_, buf, sizeof buf, MSG_DONTWAIT) >= 0) {
    }
  }
  int fd_ = -1;
  sockaddr_in plc_{};
};

/// Whether a PLC answers on 127.0.0.1:port within `seconds` (one that is still starting).
inline bool waitForPlc(int port, double seconds) {
  PlcClient c(port);
  c.session = 0x5EED0001;
  return c.connect(seconds);
}

/// How closely the stand-in's axes follow (0 for plc_emulator, which reports its target).
struct PlcUnderTest {
  int port = 0;
  double rate_tolerance = 0;  ///< [rad/s] of the measured velocities against the command
};

/// Each accepted command is answered with one feedback frame; each malformed or stale datagram
/// of the receiver table goes unanswered.
inline void checkAnswersValidFramesOnly(const PlcUnderTest& plc) {
  PlcClient c(plc.port);
  ASSERT_TRUE(c.connect()) << "no reply to valid command frames";
  const auto first = c.command(0);
  ASSERT_TRUE(first) << "no reply to a valid command frame";
  EXPECT_NE(first->session, 0u);
  EXPECT_EQ(first->echo_session, c.session);
  EXPECT_EQ(first->echo_sequence, c.sequence);
  EXPECT_EQ(first->status, 0u);  // never enabled
  struct Bad {
    const char* what;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Bad> bad;
  auto edited = [&](const char* what, auto edit, bool reseal) {
    std::vector<std::uint8_t> b = c.frame(0);
    edit(b);
    if (reseal) PlcClient::reseal(b);
    bad.push_back({what, b});
  };
  bad.push_back({"empty", {}});
  edited("short", [](auto& b) { b.resize(b.size() - 1); }, false);
  edited("long", [](auto& b) { b.push_back(0); }, false);
  edited("bad magic", [](auto& b) { b[0] ^= 0xFF; }, true);
  edited("bad version", [](auto& b) { b[4] = 1; }, true);
  edited("bad length", [](auto& b) { b[6] ^= 0x01; }, true);
  edited("bad CRC", [](auto& b) { b[40] ^= 0x10; }, false);
  edited("session 0", [](auto& b) { std::memset(b.data() + 8, 0, 4); }, true);
  edited("NaN velocity", [](auto& b) {
    const double nan = std::nan("");
    std::memcpy(b.data() + 40, &nan, 8);
  }, true);
  edited("timeout 0", [](auto& b) { std::memset(b.data() + 28, 0, 4); }, true);
  edited("timestamp from 2^63", [](auto& b) { b[23] |= 0x80; }, true);
  edited("version 2", [](auto& b) { b[4] = 2; }, true);
  for (const Bad& b : bad) {
    EXPECT_FALSE(c.exchange(b.bytes, 30)) << b.what << " was answered";
  }
  const std::vector<std::uint8_t> again = c.frame(0);
  ASSERT_TRUE(c.exchange(again));
  EXPECT_FALSE(c.exchange(again, 30)) << "a duplicate was answered";
  const std::vector<std::uint8_t> older = c.frame(0), newer = c.frame(0);
  const auto r = c.exchange(newer);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->echo_sequence, c.sequence);
  EXPECT_FALSE(c.exchange(older, 30)) << "an out-of-order frame was answered";
  // Another session while this one is live (a stray frame, a second bridge) is refused ...
  const std::uint32_t old_session = c.session;
  const std::vector<std::uint8_t> late = c.frame(0);
  PlcClient stray(plc.port);
  stray.session = c.session + 7;
  stray.timeout_us = c.timeout_us;
  EXPECT_FALSE(stray.exchange(stray.frame(0), 30)) << "another session displaced a live one";
  ASSERT_TRUE(c.command(0)) << "the live session was locked out";
  // ... and a restarted bridge is followed once the old session has been silent for its command
  // timeout (rule 11, 2); the old one's frames are refused from then on.
  std::this_thread::sleep_for(std::chrono::microseconds(c.timeout_us + 100000));
  c.session += 1;
  c.sequence = 0;
  const auto fresh = c.command(0);
  ASSERT_TRUE(fresh);
  EXPECT_EQ(fresh->echo_session, c.session);
  EXPECT_EQ(fresh->echo_sequence, 1u);
  EXPECT_FALSE(c.exchange(late, 30)) << "a frame of the superseded session 0x" << std::hex
                                     << old_session << " was answered";
  EXPECT_EQ(c.command(0)->sequence, fresh->sequence + 1);  // one feedback per accepted frame
}

/// The power-up rule: a frame with ENABLE that does not echo the PLC's own session (one made
/// before the bridge knew of a restart) is answered but not followed.
inline void checkEnablesOnlyOnItsOwnSession(const PlcUnderTest& plc) {
  PlcClient c(plc.port);
  c.session = 0xC0FFEE40;
  ASSERT_TRUE(c.connect());
  const std::uint32_t own = c.plc_session;
  c.plc_session = own ^ 0x5A5A5A5A;  // the session of a PLC before its restart
  const auto refused = c.command(link::kFlagEnable, {1.0, 1.0, 0.0});
  ASSERT_TRUE(refused) << "a valid frame with a stale echo was not answered";
  EXPECT_EQ(refused->status & link::kStatusEnabled, 0u) << "enabled on another session's echo";
  c.plc_session = own;
  const auto moving = c.drive(0.3, link::kFlagEnable, {1.0, 1.0, 0.0});
  ASSERT_TRUE(moving);
  EXPECT_EQ(moving->status, link::kStatusEnabled);
  c.drive(0.3, 0);  // at rest, drives off: silence then is no TIMEOUT
  std::this_thread::sleep_for(std::chrono::microseconds(2 * c.timeout_us));
  const auto after = c.command(0);
  ASSERT_TRUE(after);
  EXPECT_EQ(after->status & link::kStatusTimeout, 0u) << "TIMEOUT armed on a disabled PLC";
}

/// Enabled frames are followed (status ENABLED, the velocities, the encoders advancing);
/// without frames the PLC stops the axes itself and latches TIMEOUT, which an enabled frame
/// does not clear and a disabled one at rest does; only then does ENABLE move the axes again.
inline void checkFollowsAndTimesOut(const PlcUnderTest& plc) {
  PlcClient c(plc.port);
  c.session = 0xC0FFEE20;
  const std::array<double, 3> v = {2.0, 2.0, 0.0};
  ASSERT_TRUE(c.connect());
  c.drive(0.1, 0);
  const auto moving = c.drive(1.5, link::kFlagEnable, v);
  ASSERT_TRUE(moving);
  EXPECT_EQ(moving->status, link::kStatusEnabled);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(moving->velocity[i], v[i], plc.rate_tolerance) << i;
  EXPECT_GT(moving->position[0], 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // silent: beyond the 0.2 s
  const auto stopped = c.command(link::kFlagEnable, v);
  ASSERT_TRUE(stopped);
  EXPECT_EQ(stopped->status, link::kStatusTimeout);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(stopped->velocity[i], 0.0, plc.rate_tolerance) << i;
  const auto still = c.drive(0.2, link::kFlagEnable, v);
  ASSERT_TRUE(still);
  EXPECT_EQ(still->status, link::kStatusTimeout) << "an enabled frame cleared TIMEOUT";
  const auto cleared = c.command(0);
  ASSERT_TRUE(cleared);
  EXPECT_EQ(cleared->status, 0u) << "a disabled frame at rest did not clear TIMEOUT";
  const auto again = c.drive(1.0, link::kFlagEnable, v);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, link::kStatusEnabled);
  EXPECT_NEAR(again->velocity[0], v[0], plc.rate_tolerance);
  c.drive(0.5, 0);  // leave it at rest, drives off
}

}  // namespace odd::test
