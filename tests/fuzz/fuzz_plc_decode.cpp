// libFuzzer target for the PLC frame decoders (make fuzz; see the README). Any input must be
// either rejected with a reason or decoded into finite values that re-encode to the same bytes.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "offset_diff_drive/link/plc_protocol.h"

namespace {

template <std::size_t N>
void requireFinite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) std::abort();
  }
}

void requireFinite(const odd::plc::CommandFrame& f) {
  requireFinite(f.velocity);
}
void requireFinite(const odd::plc::FeedbackFrame& f) {
  requireFinite(f.position);
  requireFinite(f.velocity);
  requireFinite(f.torque);
  if (!std::isfinite(f.caster_angle)) std::abort();
}

// A frame that decodes must hold finite values, and encode -> decode -> encode must give the
// same bytes (reserved bytes are written as 0, so the input itself may differ there).
template <typename Frame, std::size_t Size>
void roundTrip(const std::uint8_t* data, std::size_t n) {
  Frame f;
  if (odd::plc::decode(data, n, &f) != odd::plc::DecodeError::kOk) return;
  requireFinite(f);
  std::uint8_t a[Size], b[Size];
  odd::plc::encode(f, a);
  Frame g;
  if (odd::plc::decode(a, Size, &g) != odd::plc::DecodeError::kOk) std::abort();
  odd::plc::encode(g, b);
  if (std::memcmp(a, b, Size) != 0) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  roundTrip<odd::plc::CommandFrame, odd::plc::kCommandSize>(data, size);
  roundTrip<odd::plc::FeedbackFrame, odd::plc::kFeedbackSize>(data, size);
  odd::plc::SequenceTracker t;
  std::uint32_t lost;
  for (std::size_t i = 0; i + 4 <= size; i += 4) {
    std::uint32_t s;
    std::memcpy(&s, data + i, 4);
    t.check(s, &lost);
  }
  return 0;
}
