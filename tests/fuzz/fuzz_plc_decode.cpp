// libFuzzer target for the PLC protocol, version 3 (make fuzz; see the README). Any input must be
// rejected with a reason or decoded into a frame that re-encodes to the same bytes (but for the
// reserved bits, which the receiver clears). The input is then read as a script of events for
// the bridge's state machine (BridgeMachine), a live PLC (PlcSide) answering its frames, and a
// second PLC side: raw datagrams, frames sealed with a valid header and CRC (so that the session
// rules are reached, not only the checks before them), LCM commands and periods. After every event:
// - every datagram is counted exactly once, under one reason;
// - the bridge never sends ENABLE without an accepted enabling command, a frame without ENABLE
//   carries +0.0 on every axis, and no rate changes between frames by more than the larger of
//   acceleration and deceleration times the period (except to zero);
// - a PLC side is ENABLED only after a frame with ENABLE that echoed its own session, and never
//   in TIMEOUT without having been enabled;
// - the bridge adopts a PLC session exactly when docs/plc_protocol.md's rule 11 says (restated
//   here independently: none current, the current one silent, or the frame answers a newer frame
//   of ours than the current session ever did).
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/link/plc_protocol.h"
#include "offset_diff_drive/link/plc_side.h"

namespace {

// A broken invariant: the check and its line, then abort (libFuzzer keeps the input).
#define require(ok)                                                            \
  do {                                                                         \
    if (!(ok)) {                                                               \
      std::fprintf(stderr, "fuzz: '%s' broken at line %d\n", #ok, __LINE__);  \
      std::abort();                                                            \
    }                                                                          \
  } while (0)

template <std::size_t N>
bool finite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

bool valid(const odd::link::CommandFrame& f) {
  return f.session != 0 && finite(f.velocity) && f.timestamp_ns < odd::link::kTimestampLimit &&
         f.timeout_us >= odd::link::kTimeoutMinUs && f.timeout_us <= odd::link::kTimeoutMaxUs &&
         (f.flags & ~odd::link::kCommandFlagsDefined) == 0;
}
bool valid(const odd::link::FeedbackFrame& f) {
  return f.session != 0 && finite(f.position) && finite(f.velocity) && finite(f.torque) &&
         f.timestamp_ns < odd::link::kTimestampLimit &&
         (!(f.flags & odd::link::kFeedbackCasterValid) || std::isfinite(f.caster_angle)) &&
         (f.status & ~odd::link::kStatusDefined) == 0 &&
         (f.flags & ~odd::link::kFeedbackFlagsDefined) == 0;
}

void putU32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t getU32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

// The input with its reserved bits cleared and the CRC made right again: what a decode and an
// encode give back.
template <std::size_t Size>
void clearReserved(std::uint8_t* b, std::initializer_list<std::pair<int, std::uint32_t>> fields) {
  for (const auto& [offset, defined] : fields) putU32(b + offset, getU32(b + offset) & defined);
  putU32(b + Size - 4, odd::link::crc32(b, Size - 4));
}

template <typename Frame, std::size_t Size>
void roundTrip(const std::uint8_t* data, std::size_t n,
               std::initializer_list<std::pair<int, std::uint32_t>> reserved) {
  Frame f;
  if (odd::link::decode(data, n, &f) != odd::link::Receipt::kAccepted) return;
  require(valid(f));
  std::uint8_t a[Size], b[Size], in[Size];
  odd::link::encode(f, a);
  std::memcpy(in, data, Size);
  clearReserved<Size>(in, reserved);
  require(std::memcmp(a, in, Size) == 0);
  Frame g;
  require(odd::link::decode(a, Size, &g) == odd::link::Receipt::kAccepted);
  odd::link::encode(g, b);
  require(std::memcmp(a, b, Size) == 0);
}

// A frame built from the script's bytes with a right header and CRC.
template <std::size_t Size>
void seal(std::uint8_t* b, const char* magic) {
  std::memcpy(b, magic, 4);
  b[4] = static_cast<std::uint8_t>(odd::link::kVersion);
  b[5] = 0;
  b[6] = static_cast<std::uint8_t>(Size);
  b[7] = 0;
  putU32(b + Size - 4, odd::link::crc32(b, Size - 4));
}

struct Reader {
  const std::uint8_t* data;
  std::size_t size, at = 0;
  bool done() const { return at >= size; }
  std::uint8_t byte() { return at < size ? data[at++] : 0; }
  void bytes(std::uint8_t* out, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out[i] = byte();
  }
};

constexpr std::uint32_t kBridge = 0xB1D, kLive = 0x11FE, kOther = 0xC0FFEE;
constexpr std::int64_t kPeriod = 4'000'000;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using odd::link::FeedbackFrame;
  roundTrip<odd::link::CommandFrame, odd::link::kCommandSize>(
      data, size, {{24, odd::link::kCommandFlagsDefined}});
  roundTrip<FeedbackFrame, odd::link::kFeedbackSize>(
      data, size, {{36, odd::link::kStatusDefined}, {44, odd::link::kFeedbackFlagsDefined}});

  odd::link::BridgeConfig cfg;
  odd::link::BridgeMachine machine(cfg, kBridge);
  odd::link::CommandFilter filter(cfg);
  odd::link::PlcSide live(kLive, 20.0), other(kOther, 20.0);
  std::int64_t t = 1'000'000'000, to_bridge = 0, to_other = 0, to_live = 0, cmd_seq = 0;
  bool enabling_accepted = false;
  std::array<double, 3> prev_out{};
  std::uint32_t prev_echo = 0;
  // The rule-11 bookkeeping, kept here apart from the receiver's.
  std::uint32_t current = 0, newest_echo = 0;
  bool have_echo = false;
  std::int64_t current_last = 0;
  const std::int64_t silence = static_cast<std::int64_t>(cfg.feedback_timeout * 1e9);

  auto toBridge = [&](const std::uint8_t* d, std::size_t n, bool from_peer) {
    FeedbackFrame f;
    const bool decodes = from_peer && odd::link::decode(d, n, &f) == odd::link::Receipt::kAccepted;
    const std::int64_t before = machine.counters().feedback.sessions;
    odd::link::FeedbackSample s;
    const bool accepted = machine.onDatagram(t, d, n, from_peer, &s);
    ++to_bridge;
    if (!decodes) return;
    const bool ours = f.echo_session == kBridge;
    const bool newer =
        ours && (!have_echo || static_cast<std::int32_t>(f.echo_sequence - newest_echo) > 0);
    const bool other_session = current == 0 || f.session != current;
    const bool adopt = other_session && (current == 0 || t - current_last >= silence || newer);
    require((machine.counters().feedback.sessions > before) == adopt);
    if (adopt) {
      current = f.session;
      have_echo = false;
    }
    if (accepted) {
      require(f.session == current);
      current_last = std::max(current_last, t);
      if (ours && (!have_echo || static_cast<std::int32_t>(f.echo_sequence - newest_echo) > 0)) {
        have_echo = true;
        newest_echo = f.echo_sequence;
      }
    }
    require(machine.status(t).plc_session == current);
  };
  bool live_enabled = false, other_enabled = false;  // ever
  auto checkPlc = [](const odd::link::PlcSide& p, std::uint32_t own, bool* ever) {
    if (p.status() & odd::link::kStatusEnabled) {
      require(p.lastCommand().flags & odd::link::kFlagEnable);
      require(p.lastCommand().echo_session == own);
      *ever = true;
    }
    if (p.status() & odd::link::kStatusTimeout) require(*ever);  // armed only while enabled
  };

  Reader in{data, size};
  while (!in.done()) {
    const std::uint8_t op = in.byte();
    switch (op & 3) {
      case 0: {  // a raw datagram to both ends (bit 2: from a foreign address)
        std::uint8_t d[200];
        const std::size_t n = std::min<std::size_t>(in.byte(), sizeof d);
        in.bytes(d, n);
        toBridge(d, n, !(op & 4));
        other.onDatagram(t, d, n, !(op & 4));
        ++to_other;
        break;
      }
      case 1: {  // a sealed feedback frame to the bridge (bit 2: it echoes the bridge's session)
        std::uint8_t b[odd::link::kFeedbackSize];
        in.bytes(b, sizeof b);
        if (op & 4) putU32(b + 16, kBridge);
        seal<odd::link::kFeedbackSize>(b, "ODDF");
        toBridge(b, sizeof b, true);
        break;
      }
      case 2: {  // a sealed command frame to the other PLC side (bit 2: it echoes its session)
        std::uint8_t b[odd::link::kCommandSize];
        in.bytes(b, sizeof b);
        if (op & 4) putU32(b + 32, kOther);
        seal<odd::link::kCommandSize>(b, "ODDC");
        other.onDatagram(t, b, sizeof b, true);
        ++to_other;
        break;
      }
      case 3: {  // a period: an LCM command (bit 2; bit 3 enables), the frame to the live PLC,
                 // its reply to the bridge (unless bit 4); time moves by the period (bit 5: x30)
        t += (op & 32) ? 30 * kPeriod : kPeriod;
        odd::link::AxisCommand c;
        bool have = false;  // only accepted commands reach the loop, as in plc_bridge
        if (op & 4) {
          c.stamp_ns = c.received_ns = t;
          c.session = 7;
          c.sequence = ++cmd_seq;
          for (double& r : c.rate) r = (static_cast<int>(in.byte()) - 128) * 0.05;
          c.enable = op & 8;
          have = filter.check(&c, in.byte() & 1, t) == odd::link::CommandVerdict::kAccepted;
          enabling_accepted = enabling_accepted || (have && c.enable);
        }
        const odd::link::CommandFrame f = machine.tick(t, have ? &c : nullptr);
        if (f.flags & odd::link::kFlagEnable) {
          require(enabling_accepted);
        } else {
          for (double v : f.velocity) {
            std::uint64_t bits;
            std::memcpy(&bits, &v, 8);
            require(bits == 0);  // +0.0
          }
        }
        // Between frames echoing the same PLC session (a restarted PLC's axes are at rest, and
        // the output rises from zero for it).
        if (f.velocity != std::array<double, 3>{} && f.echo_session == prev_echo) {
          const double dt = ((op & 32) ? 30 : 1) * kPeriod * 1e-9;
          const double bound = std::max(cfg.acceleration, cfg.deceleration) * dt + 1e-9;
          for (int i = 0; i < 3; ++i) require(std::abs(f.velocity[i] - prev_out[i]) <= bound);
        }
        prev_out = f.velocity;
        prev_echo = f.echo_session;
        std::uint8_t b[odd::link::kCommandSize];
        odd::link::encode(f, b);
        live.onDatagram(t, b, sizeof b, true);
        live.update(t);
        ++to_live;
        if (!(op & 16)) {
          std::uint8_t r[odd::link::kFeedbackSize];
          FeedbackFrame fb = live.reply(t, 0);
          odd::link::encode(fb, r);
          toBridge(r, sizeof r, true);
        }
        break;
      }
    }
    checkPlc(live, kLive, &live_enabled);
    checkPlc(other, kOther, &other_enabled);
    other.update(t);
    checkPlc(other, kOther, &other_enabled);
  }
  auto total = [](const odd::link::ReceiverCounters& k) {
    std::int64_t n = 0;
    for (std::int64_t c : k.by_receipt) n += c;
    return n;
  };
  require(total(machine.counters().feedback) == to_bridge);
  require(total(other.counters()) == to_other);
  require(total(live.counters()) == to_live);
  return 0;
}
