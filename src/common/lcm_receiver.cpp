#include "lcm_receiver.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "offset_diff_drive/link/lcm_udpm.h"

namespace odd::common {

using link::LcmDatagram;

namespace {

[[noreturn]] void fail(int fd, const std::string& call) {
  const std::string why = std::strerror(errno);
  if (fd >= 0) ::close(fd);
  throw std::runtime_error("LCM receive socket: " + call + ": " + why);
}

}  // namespace

std::vector<sock_filter> lcmChannelFilter(const std::vector<std::string>& channels) {
  constexpr std::uint32_t kPayload = 8;  // the UDP header comes first
  constexpr std::uint32_t kKeep = 0xffffffffu, kDrop = 0;
  std::vector<sock_filter> p;
  auto load = [&](std::uint16_t size, std::uint32_t at) {
    p.push_back(BPF_STMT(BPF_LD | size | BPF_ABS, kPayload + at));
  };
  auto jumpIf = [&](std::uint16_t test, std::uint32_t k, std::uint8_t jt, std::uint8_t jf) {
    p.push_back(BPF_JUMP(BPF_JMP | test | BPF_K, k, jt, jf));
  };
  auto ret = [&](std::uint32_t k) { p.push_back(BPF_STMT(BPF_RET | BPF_K, k)); };

  load(BPF_W, 0);  // the magic (loads are big-endian, as LCM writes it)
  jumpIf(BPF_JEQ, link::kLcmMagicFragment, 0, 1);
  ret(kKeep);
  jumpIf(BPF_JEQ, link::kLcmMagicShort, 1, 0);
  ret(kDrop);
  // One block per channel: the datagram's length first (a load past its end would end the whole
  // program, dropping a short message on a later block's channel), then the name and the NUL
  // after it (so that "A" is not "AB") compared a word at a time, the end by a half-word and a
  // byte; too short or a difference jumps to the next block.
  for (const std::string& c : channels) {
    const std::string name = c + '\0';
    std::vector<std::pair<std::uint16_t, std::uint32_t>> pieces;  // (load size, value)
    for (std::size_t i = 0; i < name.size();) {
      const std::size_t n = name.size() - i >= 4 ? 4 : name.size() - i >= 2 ? 2 : 1;
      std::uint32_t v = 0;
      for (std::size_t k = 0; k < n; ++k) v = v << 8 | static_cast<std::uint8_t>(name[i + k]);
      pieces.emplace_back(n == 4 ? BPF_W : n == 2 ? BPF_H : BPF_B, v);
      i += n;
    }
    const std::size_t next = p.size() + 2 + 2 * pieces.size() + 1;  // the next block's start
    auto toNext = [&] { return static_cast<std::uint8_t>(next - (p.size() + 1)); };
    p.push_back(BPF_STMT(BPF_LD | BPF_W | BPF_LEN, 0));
    jumpIf(BPF_JGE, kPayload + link::kLcmShortHeaderSize + name.size(), 0, toNext());
    std::uint32_t at = link::kLcmShortHeaderSize;
    for (const auto& [size, value] : pieces) {
      load(size, at);
      jumpIf(BPF_JEQ, value, 0, toNext());
      at += size == BPF_W ? 4 : size == BPF_H ? 2 : 1;
    }
    ret(kKeep);
  }
  ret(kDrop);
  return p;
}

LcmReceiver::LcmReceiver(const std::string& url, std::vector<std::string> channels, Filter filter)
    : channels_(std::move(channels)), buf_(link::kLcmDatagramMax) {
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const std::string& c = channels_[i];
    if (c.empty() || c.size() > link::kLcmChannelMax || c.find('\0') != std::string::npos) {
      throw std::invalid_argument("LCM channel '" + c + "' is not 1 to " +
                                  std::to_string(link::kLcmChannelMax) + " characters");
    }
    if (std::find(channels_.begin(), channels_.begin() + i, c) != channels_.begin() + i) {
      throw std::invalid_argument("LCM channel '" + c + "' is given twice");
    }
  }
  const link::UdpmAddress a = link::parseUdpmUrl(url);
  sockaddr_in group{};
  group.sin_family = AF_INET;
  group.sin_port = htons(static_cast<std::uint16_t>(a.port));
  if (inet_pton(AF_INET, a.group.c_str(), &group.sin_addr) != 1) {
    throw std::invalid_argument("the group '" + a.group + "' is not an IPv4 address");
  }

  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail(fd_, "socket");
  const int one = 1;
  // Beside LCM's own sockets on this port (lcm-spy, the bridge): as LCM sets it.
  if (::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) {
    fail(fd_, "SO_REUSEADDR");
  }
  if (a.recv_buf_size > 0 &&
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &a.recv_buf_size, sizeof a.recv_buf_size) != 0) {
    fail(fd_, "SO_RCVBUF");
  }
  // Filtered from the first datagram on: attached before the socket is bound.
  if (filter == Filter::kKernel) {
    std::vector<sock_filter> program = lcmChannelFilter(channels_);
    const sock_fprog fprog{static_cast<unsigned short>(program.size()), program.data()};
    kernel_filtered_ = ::setsockopt(fd_, SOL_SOCKET, SO_ATTACH_FILTER, &fprog, sizeof fprog) == 0;
  }
  // Bound to the group's address (as LCM 1.4 binds on Linux; 1.3 binds any): only that group's
  // datagrams, not another group's on the same port.
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&group), sizeof group) != 0) {
    fail(fd_, "bind " + a.group + ":" + std::to_string(a.port));
  }
  ip_mreq join{};
  join.imr_multiaddr = group.sin_addr;
  join.imr_interface.s_addr = htonl(INADDR_ANY);
  if (::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &join, sizeof join) != 0) {
    fail(fd_, "IP_ADD_MEMBERSHIP " + a.group);
  }
}

LcmReceiver::~LcmReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

LcmReceiver::Result LcmReceiver::receive(int timeout_ms, Message* m) {
  pollfd pfd{fd_, POLLIN, 0};
  const int ready = ::poll(&pfd, 1, timeout_ms);
  if (ready < 0) return errno == EINTR ? Result::kNothing : Result::kFailed;
  if (ready == 0) return Result::kNothing;
  for (;;) {
    const ssize_t n = ::recv(fd_, buf_.data(), buf_.size(), MSG_DONTWAIT);
    if (n < 0) {
      return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? Result::kNothing
                                                                       : Result::kFailed;
    }
    const LcmDatagram d = link::parseLcmDatagram(buf_.data(), static_cast<std::size_t>(n));
    if (d.kind == LcmDatagram::Kind::kFragment) {
      ++counters_.fragments;
      continue;
    }
    if (d.kind == LcmDatagram::Kind::kMalformed) {
      ++counters_.malformed;
      continue;
    }
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      if (d.channel == channels_[i]) {
        ++counters_.messages;
        *m = Message{static_cast<int>(i), d.payload, d.payload_size};
        return Result::kMessage;
      }
    }
    ++counters_.other_channels;
  }
}

}  // namespace odd::common
