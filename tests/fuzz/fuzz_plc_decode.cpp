// libFuzzer target for the PLC protocol, version 2 (make fuzz; see the README). Any input must be
// rejected with a reason or decoded into a frame that re-encodes to the same bytes; the same
// input split into datagrams and fed through both ends' receivers and the bridge's core must
// keep every counter consistent (each datagram counted exactly once) and never send ENABLE
// without an enabling command.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/link/plc_protocol.h"
#include "offset_diff_drive/link/plc_side.h"

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

template <std::size_t N>
bool finite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool valid(const odd::plc::CommandFrame& f) {
  return f.session != 0 && finite(f.velocity);
}
bool valid(const odd::plc::FeedbackFrame& f) {
  return f.session != 0 && finite(f.position) && finite(f.velocity) && finite(f.torque) &&
         (!(f.flags & odd::plc::kFeedbackCasterValid) || std::isfinite(f.caster_angle));
}

// A frame that decodes must be valid, and encode -> decode -> encode must give the same bytes
// (the decoded input itself may differ only where the encoder is free: nowhere in version 2).
template <typename Frame, std::size_t Size>
void roundTrip(const std::uint8_t* data, std::size_t n) {
  Frame f;
  if (odd::plc::decode(data, n, &f) != odd::plc::Receipt::kAccepted) return;
  require(valid(f));
  std::uint8_t a[Size], b[Size];
  odd::plc::encode(f, a);
  require(std::memcmp(a, data, Size) == 0);
  Frame g;
  require(odd::plc::decode(a, Size, &g) == odd::plc::Receipt::kAccepted);
  odd::plc::encode(g, b);
  require(std::memcmp(a, b, Size) == 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  roundTrip<odd::plc::CommandFrame, odd::plc::kCommandSize>(data, size);
  roundTrip<odd::plc::FeedbackFrame, odd::plc::kFeedbackSize>(data, size);

  // The input as a stream of datagrams: a length byte (its top bit: from a foreign address),
  // then that many bytes, delivered to the PLC's side and to the bridge, one period each.
  odd::plc::PlcSide plc(0xC0FFEE, 20.0);
  odd::bridge::Config cfg;
  odd::bridge::Core core(cfg, 0xB1D);
  std::int64_t t = 1'000'000'000, datagrams = 0;
  for (std::size_t i = 0; i < size;) {
    const bool foreign = data[i] & 0x80;
    const std::size_t n = std::min<std::size_t>(data[i] & 0x7F ? (data[i] & 0x7F) * 2 : 0,
                                                size - i - 1);
    const std::uint8_t* d = data + i + 1;
    i += n + 1;
    ++datagrams;
    t += 4'000'000;
    plc.onDatagram(t, d, n, !foreign);
    plc.update(t);
    odd::bridge::FeedbackSample s;
    core.onDatagram(t, d, n, !foreign, &s);
    const odd::plc::CommandFrame f = core.tick(t, nullptr);
    require((f.flags & odd::plc::kFlagEnable) == 0);  // nothing ever enabled it
    require(f.velocity == (std::array<double, 3>{}));
  }
  std::int64_t counted = 0;
  for (std::int64_t c : plc.counters().by_receipt) counted += c;
  require(counted == datagrams);
  counted = 0;
  for (std::int64_t c : core.counters().feedback.by_receipt) counted += c;
  require(counted == datagrams);
  return 0;
}
