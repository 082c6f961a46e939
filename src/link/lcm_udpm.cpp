#include "offset_diff_drive/link/lcm_udpm.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace odd::link {
namespace {

constexpr const char* kScheme = "udpm://";
constexpr const char* kDefaultGroup = "239.255.76.67";  // LCM's, with its port
constexpr int kDefaultPort = 7667;

// A decimal integer in [lo, hi] spelled by all of text, or throws naming what. A leading zero
// is refused: LCM reads such a port (strtol's base 0) or octet (inet_aton) as octal.
int integerIn(const std::string& text, int lo, int hi, const std::string& what) {
  const bool digits = !text.empty() && text.size() <= 9 &&
                      text.find_first_not_of("0123456789") == std::string::npos;
  if (digits && text.size() > 1 && text[0] == '0') {
    throw std::invalid_argument(what + " '" + text +
                                "' has a leading zero (LCM would read it as octal)");
  }
  const int v = digits ? std::stoi(text) : -1;
  if (!digits || v < lo || v > hi) {
    throw std::invalid_argument(what + " '" + text + "' must be an integer in [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

// Four decimal octets; returns the first. (Not config::rules::ipv4: that one takes "076", which
// LCM's inet_aton reads as 62.)
int ipv4FirstOctet(const std::string& text) {
  int first = -1, parts = 0;
  std::size_t i = 0;
  while (parts < 4) {
    const std::size_t dot = parts < 3 ? text.find('.', i) : text.size();
    if (dot == std::string::npos) break;
    const int octet = integerIn(text.substr(i, dot - i), 0, 255, "the group's octet");
    if (parts == 0) first = octet;
    ++parts;
    i = dot + 1;
  }
  if (parts != 4) throw std::invalid_argument("the group '" + text + "' is not an IPv4 address");
  return first;
}

std::uint32_t bigEndian32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
}

}  // namespace

UdpmAddress parseUdpmUrl(const std::string& url) {
  const std::string full = url.empty() ? std::string(kScheme) + kDefaultGroup + ":" +
                                             std::to_string(kDefaultPort) + "?ttl=0"
                                       : url;
  if (full.rfind(kScheme, 0) != 0) {
    throw std::invalid_argument("'" + full + "' is not a udpm:// URL (LCM's UDP multicast)");
  }
  const std::string rest = full.substr(std::strlen(kScheme));
  const std::size_t q = rest.find('?');
  const std::string network = rest.substr(0, q);
  UdpmAddress a;
  a.group = kDefaultGroup;
  a.port = kDefaultPort;
  if (!network.empty()) {
    const std::size_t colon = network.find(':');
    if (colon == std::string::npos) {
      throw std::invalid_argument("the group " + network +
                                  " has no port (GROUP:PORT; LCM would send to port 0)");
    }
    a.group = network.substr(0, colon);
    a.port = integerIn(network.substr(colon + 1), 1, 65535, "the port");
  }
  const int first = ipv4FirstOctet(a.group);
  if (first < 224 || first > 239) {
    throw std::invalid_argument("the group " + a.group +
                                " is not a multicast address (224.0.0.0/4)");
  }
  for (std::size_t i = q; i != std::string::npos && i < rest.size();) {
    const std::size_t end = rest.find('&', i + 1);
    const std::string option = rest.substr(i + 1, end == std::string::npos ? end : end - i - 1);
    const std::size_t eq = option.find('=');
    const std::string key = option.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : option.substr(eq + 1);
    if (key == "ttl") {
      a.ttl = integerIn(value, 0, 255, "ttl");
    } else if (key == "recv_buf_size") {
      a.recv_buf_size = integerIn(value, 0, 1 << 30, "recv_buf_size");
    } else {
      throw std::invalid_argument("'" + key + "' is not an option of udpm (ttl, recv_buf_size)");
    }
    i = end;
  }
  return a;
}

std::string udpmUrlProblem(const std::string& url) {
  try {
    parseUdpmUrl(url);
    return "";
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
}

config::TextRule udpmUrlRule() {
  const std::string form = "udpm://GROUP:PORT[?ttl=N&recv_buf_size=B]";
  return {form, [form](const std::string& url) {
            const std::string why = udpmUrlProblem(url);
            return why.empty() ? why : "must be " + form + ": " + why;
          }};
}

config::TextRule lcmChannelRule() {
  const std::string rule =
      "1 to " + std::to_string(kLcmChannelMax) + " printable characters, no spaces";
  return {rule, [](const std::string& s) -> std::string {
            if (s.empty() || s.size() > kLcmChannelMax) {
              return "must be 1 to " + std::to_string(kLcmChannelMax) +
                     " characters (an LCM channel)";
            }
            for (char c : s) {
              if (c <= ' ' || c > '~') return "must be printable characters without spaces";
            }
            return "";
          }};
}

std::string distinctChannelsProblem(const std::string& command, const std::string& feedback,
                                    const std::string& status) {
  return command == feedback || command == status || feedback == status
             ? "'channel_command', 'channel_feedback' and 'channel_status' must differ"
             : "";
}

LcmDatagram parseLcmDatagram(const std::uint8_t* data, std::size_t n) {
  LcmDatagram d;
  if (n < kLcmShortHeaderSize) return d;
  const std::uint32_t magic = bigEndian32(data);
  if (magic == kLcmMagicFragment) {
    if (n < kLcmFragmentHeaderSize) return d;
    d.kind = LcmDatagram::Kind::kFragment;
    d.sequence = bigEndian32(data + 4);
    return d;
  }
  if (magic != kLcmMagicShort) return d;
  const char* name = reinterpret_cast<const char*>(data + kLcmShortHeaderSize);
  const std::size_t room = std::min(n - kLcmShortHeaderSize, kLcmChannelMax + 1);
  const void* nul = std::memchr(name, '\0', room);
  if (nul == nullptr || nul == name) return d;
  d.kind = LcmDatagram::Kind::kMessage;
  d.sequence = bigEndian32(data + 4);
  d.channel = std::string_view(name, static_cast<const char*>(nul) - name);
  d.payload = data + kLcmShortHeaderSize + d.channel.size() + 1;
  d.payload_size = n - kLcmShortHeaderSize - d.channel.size() - 1;
  return d;
}

}  // namespace odd::link
