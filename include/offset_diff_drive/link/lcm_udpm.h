// LCM's UDP multicast transport ("udpm") as it is on the wire, for a receiver of its own
// (src/common/lcm_receiver.h): the provider URL and the datagrams. No sockets here.
//
// A message whose channel's name, NUL and payload take up to 65499 bytes (on Linux every
// message but the largest) is one datagram: "LC02", a sequence number (both big-endian 32-bit),
// the channel's name NUL-terminated, the payload. Longer ones come as "LC03" fragments (a
// 20-byte header, the channel in the first one only), which parseLcmDatagram tells apart
// without reassembling.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "offset_diff_drive/config/schema.h"

namespace odd::link {

constexpr std::uint32_t kLcmMagicShort = 0x4c433032;     ///< "LC02": a whole message
constexpr std::uint32_t kLcmMagicFragment = 0x4c433033;  ///< "LC03": a fragment
constexpr std::size_t kLcmShortHeaderSize = 8;           ///< [bytes] magic, sequence number
constexpr std::size_t kLcmFragmentHeaderSize = 20;       ///< [bytes] and size, offset, numbers
constexpr std::size_t kLcmChannelMax = 63;      ///< [characters] LCM's longest channel name
constexpr std::size_t kLcmDatagramMax = 65535;  ///< [bytes] a UDP datagram's payload at most

/// Where a udpm URL points.
struct UdpmAddress {
  std::string group;      ///< the IPv4 multicast group, a.b.c.d in 224.0.0.0/4
  int port = 0;           ///< [1, 65535]
  int ttl = 0;            ///< [0, 255] the sender's; 0 keeps the traffic on this machine
  int recv_buf_size = 0;  ///< [bytes] the receive socket's SO_RCVBUF; 0: the system's
};

/// "udpm://GROUP:PORT?ttl=N&recv_buf_size=B" (the options optional, in any order; LCM's own
/// group and port, 239.255.76.67:7667, where both are left out: "", "udpm://", "udpm://?ttl=0").
/// Throws std::invalid_argument saying what is wrong: another provider, a group outside
/// 224.0.0.0/4, a group without its port (LCM would send to port 0), a port outside [1, 65535],
/// a number with a leading zero (LCM reads it as octal), an option LCM's udpm does not have, a
/// value out of its range.
UdpmAddress parseUdpmUrl(const std::string& url);

/// parseUdpmUrl's complaint about url, "" when it is a udpm URL.
std::string udpmUrlProblem(const std::string& url);

/// The schemas' rules for what common/lcm_receiver reads (drive_node, plc_bridge): `lcm_url`,
/// a channel's name (1 to 63 printable characters, no spaces), and the three channels apart
/// ("" when they differ; the receiver hands a message to the first channel of its name).
config::TextRule udpmUrlRule();
config::TextRule lcmChannelRule();
std::string distinctChannelsProblem(const std::string& command, const std::string& feedback,
                                    const std::string& status);

/// What one datagram of the group holds.
struct LcmDatagram {
  enum class Kind {
    kMessage,   ///< a whole message: channel and payload
    kFragment,  ///< a piece of a message above 65499 bytes (LC03)
    kMalformed  ///< neither: too short, another magic, no NUL within 64 bytes, empty name
  };
  Kind kind = Kind::kMalformed;
  std::uint32_t sequence = 0;             ///< the sender's message counter (kMessage, kFragment)
  std::string_view channel;               ///< (kMessage) into the datagram
  const std::uint8_t* payload = nullptr;  ///< (kMessage) into the datagram
  std::size_t payload_size = 0;
};

/// Reads one datagram of n bytes; the views point into data.
LcmDatagram parseLcmDatagram(const std::uint8_t* data, std::size_t n);

}  // namespace odd::link
