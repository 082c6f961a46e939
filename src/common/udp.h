// Small UDP helpers shared by plc_bridge, plc_emulator and physics_node (IPv4, non-blocking),
// and the real clock and link their loops run on (link/io.h's interfaces).
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#include "clock.h"
#include "offset_diff_drive/link/io.h"

namespace odd::common {

inline sockaddr_in udpAddress(const std::string& ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, ip.c_str(), &a.sin_addr) != 1) {
    throw std::invalid_argument("not an IPv4 address: '" + ip + "'");
  }
  return a;
}

/// A non-blocking UDP socket bound to ip:port; throws std::runtime_error with errno's text.
inline int bindUdp(const std::string& ip, int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket: ") + std::strerror(errno));
  const sockaddr_in a = udpAddress(ip, port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("bind " + ip + ":" + std::to_string(port) + ": " + why);
  }
  return fd;
}

/// A UDP socket that closes itself: move-only, from UdpSocket::bound().
class UdpSocket {
 public:
  UdpSocket() = default;
  /// A non-blocking UDP socket bound to ip:port; throws as bindUdp() does.
  static UdpSocket bound(const std::string& ip, int port) {
    UdpSocket s;
    s.fd_ = bindUdp(ip, port);
    return s;
  }
  UdpSocket(UdpSocket&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  UdpSocket& operator=(UdpSocket&& o) noexcept {
    if (this != &o) {
      close();
      fd_ = o.fd_;
      o.fd_ = -1;
    }
    return *this;
  }
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;
  ~UdpSocket() { close(); }
  int fd() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }

 private:
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  int fd_ = -1;
};

inline bool same(const sockaddr_in& a, const sockaddr_in& b) {
  return a.sin_addr.s_addr == b.sin_addr.s_addr && a.sin_port == b.sin_port;
}

/// Asks the kernel to stamp each received datagram (SO_TIMESTAMPNS); false if refused.
inline bool enableReceiveTimestamps(int fd) {
  const int on = 1;
  return ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
}

/// One waiting datagram (non-blocking): its size (0 for an empty datagram), or -1 when none
/// is waiting. *from gets the sender; *arrival_ns when the datagram arrived, on CLOCK_MONOTONIC:
/// the kernel's stamp where enabled, so that a late reader does not mistake its own delay for
/// the sender's; else the time of this call.
inline ssize_t receiveDatagram(int fd, std::uint8_t* buf, std::size_t cap, sockaddr_in* from,
                               std::int64_t* arrival_ns) {
  iovec iov{buf, cap};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  msghdr msg{};
  msg.msg_name = from;
  msg.msg_namelen = sizeof *from;
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT);
  if (n < 0) return -1;
  const std::int64_t mono = monotonicNs();
  *arrival_ns = mono;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      // The stamp is CLOCK_REALTIME: move it to CLOCK_MONOTONIC by the clocks' offset now.
      timespec stamp, real;
      std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
      clock_gettime(CLOCK_REALTIME, &real);
      const std::int64_t age =
          (real.tv_sec - stamp.tv_sec) * 1'000'000'000LL + (real.tv_nsec - stamp.tv_nsec);
      // A stamp from before a wall-clock step is nonsense: only a plausible age is taken.
      if (age >= 0 && age < 1'000'000'000) *arrival_ns = mono - age;
    }
  }
  return n;
}

/// CLOCK_MONOTONIC, sleeping to absolute deadlines.
class MonotonicClock : public link::Clock {
 public:
  std::int64_t now() override { return monotonicNs(); }
  void sleepUntil(std::int64_t t) override {
    timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

/// A link on a bound socket (not owned), receive times from the kernel's stamps. It sends to a
/// fixed peer (the bridge's PLC: toPeer) or answers the sender of the datagram received last
/// (a PLC: answering, which counts a datagram as from_peer when it comes from `expected`, its
/// port 0 meaning any port, or from anyone when none is expected).
class UdpLink : public link::Link {
 public:
  static UdpLink toPeer(int fd, const sockaddr_in& peer) { return UdpLink(fd, peer, true); }
  static UdpLink answering(int fd, const std::optional<sockaddr_in>& expected) {
    UdpLink l(fd, expected.value_or(sockaddr_in{}), false);
    l.expect_ = expected.has_value();
    return l;
  }
  void send(const std::uint8_t* d, std::size_t n) override {
    const sockaddr_in& to = fixed_ ? peer_ : last_from_;
    ::sendto(fd_, d, n, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&to), sizeof to);
  }
  bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* size, bool* from_peer,
               std::int64_t* arrival_ns) override {
    sockaddr_in from{};
    const ssize_t n = common::receiveDatagram(fd_, buf, cap, &from, arrival_ns);
    if (n < 0) return false;
    // A datagram longer than the buffer is cut to it; it is then still longer than any frame.
    *size = static_cast<std::size_t>(n);
    last_from_ = from;
    if (fixed_) {
      *from_peer = same(from, peer_);
    } else {
      *from_peer = !expect_ || (from.sin_addr.s_addr == peer_.sin_addr.s_addr &&
                                (peer_.sin_port == 0 || from.sin_port == peer_.sin_port));
    }
    return true;
  }
  void waitUntil(std::int64_t t_ns) override {
    const std::int64_t wait = std::max<std::int64_t>(t_ns - monotonicNs(), 0);
    timespec ts{static_cast<time_t>(wait / 1'000'000'000), static_cast<long>(wait % 1'000'000'000)};
    pollfd p{fd_, POLLIN, 0};
    ::ppoll(&p, 1, &ts, nullptr);
  }

 private:
  UdpLink(int fd, const sockaddr_in& peer, bool fixed) : fd_(fd), peer_(peer), fixed_(fixed) {
    enableReceiveTimestamps(fd_);
  }
  int fd_;
  sockaddr_in peer_;
  bool fixed_;
  bool expect_ = false;
  sockaddr_in last_from_{};
};

}  // namespace odd::common
