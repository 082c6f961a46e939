// LCM's udpm wire format (src/link/lcm_udpm.cpp): the provider URL with each range tried just
// outside, and datagrams built byte by byte as lcm_udpm.c writes them. Against LCM's own
// encoder and sockets: tests/test_lcm_receiver.cpp.
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

#include "offset_diff_drive/link/lcm_udpm.h"

namespace odd::link {
namespace {

TEST(UdpmUrl, ReadsGroupPortAndOptions) {
  const UdpmAddress a = parseUdpmUrl("udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(a.group, "239.255.76.67");
  EXPECT_EQ(a.port, 7667);
  EXPECT_EQ(a.ttl, 0);
  EXPECT_EQ(a.recv_buf_size, 0);
  const UdpmAddress b = parseUdpmUrl("udpm://224.0.0.1:1?recv_buf_size=2097152&ttl=255");
  EXPECT_EQ(b.group, "224.0.0.1");
  EXPECT_EQ(b.port, 1);
  EXPECT_EQ(b.ttl, 255);
  EXPECT_EQ(b.recv_buf_size, 2097152);
  EXPECT_EQ(parseUdpmUrl("udpm://239.255.255.255:65535").port, 65535);
}

// LCM fills in its group and port where both are left out; a group without its port LCM
// leaves at port 0 (parse_mc_addr_and_port), where nothing can be sent: refused below.
TEST(UdpmUrl, FillsInLcmsDefaultsAsLcmDoes) {
  for (const char* url : {"", "udpm://", "udpm://?ttl=0"}) {
    const UdpmAddress a = parseUdpmUrl(url);
    EXPECT_EQ(a.group, "239.255.76.67") << url;
    EXPECT_EQ(a.port, 7667) << url;
  }
}

TEST(UdpmUrl, RefusesEachValueJustOutsideItsRangeSayingWhat) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"file:///tmp/log.lcm", "is not a udpm:// URL"},
      {"udpm:/239.255.76.67:7667", "is not a udpm:// URL"},
      {"udpm://223.255.255.255:7667", "not a multicast address"},
      {"udpm://240.0.0.0:7667", "not a multicast address"},
      {"udpm://239.255.76:7667", "not an IPv4 address"},
      {"udpm://239.255.76.67.1:7667", "octet"},
      {"udpm://239.255.76.256:7667", "octet '256'"},
      {"udpm://239.255.76.67:0", "the port '0' must be an integer in [1, 65535]"},
      {"udpm://239.255.76.67:65536", "the port '65536'"},
      {"udpm://239.255.76.67:", "the port ''"},
      {"udpm://239.255.76.67:76x", "the port '76x'"},
      {"udpm://239.255.76.67:7667?ttl=256", "ttl '256' must be an integer in [0, 255]"},
      {"udpm://239.255.76.67:7667?ttl=-1", "ttl '-1'"},
      {"udpm://239.255.76.67:7667?ttl=", "ttl ''"},
      {"udpm://239.255.76.67:7667?recv_buf_size=1073741825", "recv_buf_size"},
      {"udpm://239.255.76.67:7667?tll=1", "'tll' is not an option of udpm"},
      {"udpm://239.255.76.67:7667?ttl=0&", "'' is not an option"},
      {"udpm://239.1.2.3", "has no port"},
      {"udpm://239.1.2.3?ttl=0", "has no port"},
      // LCM reads these as octal (strtol's base 0, inet_aton): 4023, 239.255.62.67.
      {"udpm://239.255.76.67:07667", "the port '07667' has a leading zero"},
      {"udpm://239.255.076.67:7667", "'076' has a leading zero"},
      {"udpm://239.255.76.67:7667?ttl=01", "ttl '01' has a leading zero"},
  };
  for (const auto& [url, why] : bad) {
    EXPECT_THROW(parseUdpmUrl(url), std::invalid_argument) << url;
    const std::string problem = udpmUrlProblem(url);
    EXPECT_NE(problem.find(why), std::string::npos) << url << ": " << problem;
  }
  EXPECT_EQ(udpmUrlProblem("udpm://239.255.76.67:7667?ttl=1"), "");
  EXPECT_EQ(udpmUrlProblem("udpm://239.0.0.1:7667?ttl=0"), "");  // a zero alone is one
}

TEST(LcmSchemaRules, ChannelsOfOneTo63PrintableCharactersAllDifferent) {
  const config::TextRule channel = lcmChannelRule();
  EXPECT_EQ(channel.check("ODD_AXIS_FEEDBACK"), "");
  EXPECT_EQ(channel.check(std::string(63, 'c')), "");
  EXPECT_NE(channel.check(std::string(64, 'c')).find("1 to 63 characters"), std::string::npos);
  EXPECT_NE(channel.check(""), "");
  EXPECT_NE(channel.check("A B"), "");
  EXPECT_EQ(distinctChannelsProblem("C", "F", "S"), "");
  for (const auto& [c, f, s] :
       std::vector<std::array<const char*, 3>>{{"C", "C", "S"}, {"C", "F", "C"}, {"C", "F", "F"}}) {
    EXPECT_NE(distinctChannelsProblem(c, f, s).find("must differ"), std::string::npos);
  }
}

// A datagram as lcm_udpm.c sends a short message: magic, sequence number, name, NUL, payload.
std::vector<std::uint8_t> shortMessage(std::uint32_t seq, const std::string& channel,
                                       const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> d = {'L', 'C', '0', '2'};
  for (int s = 24; s >= 0; s -= 8) d.push_back(static_cast<std::uint8_t>(seq >> s));
  d.insert(d.end(), channel.begin(), channel.end());
  d.push_back(0);
  d.insert(d.end(), payload.begin(), payload.end());
  return d;
}

TEST(LcmDatagram, ReadsAShortMessage) {
  const std::vector<std::uint8_t> d = shortMessage(0x01020304, "ODD_FEEDBACK", {9, 8, 7});
  const LcmDatagram m = parseLcmDatagram(d.data(), d.size());
  ASSERT_EQ(m.kind, LcmDatagram::Kind::kMessage);
  EXPECT_EQ(m.sequence, 0x01020304u);
  EXPECT_EQ(m.channel, "ODD_FEEDBACK");
  ASSERT_EQ(m.payload_size, 3u);
  EXPECT_EQ(m.payload, d.data() + 8 + 12 + 1);
  EXPECT_EQ(m.payload[0], 9);
  const std::vector<std::uint8_t> empty = shortMessage(1, "A", {});  // an empty payload is one
  EXPECT_EQ(parseLcmDatagram(empty.data(), empty.size()).kind, LcmDatagram::Kind::kMessage);
  EXPECT_EQ(parseLcmDatagram(empty.data(), empty.size()).payload_size, 0u);
}

TEST(LcmDatagram, TakesNamesUpToLcmsLongestAndNoLonger) {
  const std::string longest(kLcmChannelMax, 'c');
  const std::vector<std::uint8_t> ok = shortMessage(1, longest, {1});
  EXPECT_EQ(parseLcmDatagram(ok.data(), ok.size()).channel, longest);
  const std::vector<std::uint8_t> over = shortMessage(1, longest + "c", {1});
  EXPECT_EQ(parseLcmDatagram(over.data(), over.size()).kind, LcmDatagram::Kind::kMalformed);
}

TEST(LcmDatagram, TellsFragmentsAndMalformedDatagramsApart) {
  std::vector<std::uint8_t> fragment = {'L', 'C', '0', '3', 0, 0, 0, 7};
  fragment.resize(kLcmFragmentHeaderSize, 0);
  const LcmDatagram f = parseLcmDatagram(fragment.data(), fragment.size());
  EXPECT_EQ(f.kind, LcmDatagram::Kind::kFragment);
  EXPECT_EQ(f.sequence, 7u);
  EXPECT_EQ(parseLcmDatagram(fragment.data(), kLcmFragmentHeaderSize - 1).kind,
            LcmDatagram::Kind::kMalformed);

  const std::vector<std::uint8_t> m = shortMessage(1, "A", {});
  EXPECT_EQ(parseLcmDatagram(m.data(), 7).kind, LcmDatagram::Kind::kMalformed);  // no header
  EXPECT_EQ(parseLcmDatagram(m.data(), 9).kind, LcmDatagram::Kind::kMalformed);  // no NUL
  std::vector<std::uint8_t> magic = m;
  magic[3] = '1';  // "LC01", no LCM's
  EXPECT_EQ(parseLcmDatagram(magic.data(), magic.size()).kind, LcmDatagram::Kind::kMalformed);
  const std::vector<std::uint8_t> unnamed = shortMessage(1, "", {1, 2});
  EXPECT_EQ(parseLcmDatagram(unnamed.data(), unnamed.size()).kind, LcmDatagram::Kind::kMalformed);
}

}  // namespace
}  // namespace odd::link
