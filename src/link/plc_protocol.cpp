#include "offset_diff_drive/link/plc_protocol.h"

#include <cmath>
#include <cstring>
#include <random>

namespace odd::link {
namespace {

constexpr std::uint8_t kCommandMagic[4] = {'O', 'D', 'D', 'C'};
constexpr std::uint8_t kFeedbackMagic[4] = {'O', 'D', 'D', 'F'};

struct CrcTable {
  std::uint32_t v[256];
  constexpr CrcTable() : v() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      v[i] = c;
    }
  }
};
constexpr CrcTable kCrc;

// Little-endian writers and readers, independent of the host's byte order.
class Writer {
 public:
  explicit Writer(std::uint8_t* p) : p_(p) {}
  void bytes(const std::uint8_t* b, std::size_t n) {
    std::memcpy(p_, b, n);
    p_ += n;
  }
  void u16(std::uint16_t v) { uint(v, 2); }
  void u32(std::uint32_t v) { uint(v, 4); }
  void u64(std::uint64_t v) { uint(v, 8); }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }

 private:
  void uint(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::uint8_t* p_;
};

class Reader {
 public:
  explicit Reader(const std::uint8_t* p) : p_(p) {}
  void skip(std::size_t n) { p_ += n; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  double f64() {
    const std::uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, 8);
    return v;
  }

 private:
  std::uint64_t uint(int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(*p_++) << (8 * i);
    return v;
  }
  const std::uint8_t* p_;
};

std::uint32_t readU32(const std::uint8_t* p) {
  return Reader(p).u32();
}

// The checks every frame type shares, in the documented order (rules 2-8): the header before
// the size, so that a frame of another version is reported as such whatever its length.
Receipt checkFrame(const std::uint8_t* data, std::size_t n, std::size_t size,
                   const std::uint8_t* magic) {
  if (n < kHeaderSize) return Receipt::kShort;
  if (std::memcmp(data, magic, 4) != 0) return Receipt::kBadMagic;
  Reader r(data + 4);
  if (r.u16() != kVersion) return Receipt::kBadVersion;
  if (n < size) return Receipt::kShort;
  if (n > size) return Receipt::kLong;
  if (r.u16() != size) return Receipt::kBadLength;
  if (crc32(data, size - 4) != readU32(data + size - 4)) return Receipt::kBadCrc;
  return Receipt::kAccepted;
}

template <std::size_t N>
bool finite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

const char* toString(Receipt r) {
  switch (r) {
    case Receipt::kAccepted:
      return "accepted";
    case Receipt::kForeign:
      return "foreign";
    case Receipt::kShort:
      return "short";
    case Receipt::kLong:
      return "long";
    case Receipt::kBadMagic:
      return "bad_magic";
    case Receipt::kBadVersion:
      return "bad_version";
    case Receipt::kBadLength:
      return "bad_length";
    case Receipt::kBadCrc:
      return "bad_crc";
    case Receipt::kBadValue:
      return "bad_value";
    case Receipt::kOldSession:
      return "old_session";
    case Receipt::kDuplicate:
      return "duplicate";
    case Receipt::kOutOfOrder:
      return "out_of_order";
  }
  return "unknown";
}

std::uint32_t crc32(const std::uint8_t* data, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = kCrc.v[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void encode(const CommandFrame& f, std::uint8_t* out) {
  Writer w(out);
  w.bytes(kCommandMagic, 4);
  w.u16(kVersion);
  w.u16(static_cast<std::uint16_t>(kCommandSize));
  w.u32(f.session);
  w.u32(f.sequence);
  w.u64(f.timestamp_ns);
  w.u32(f.flags);
  w.u32(f.timeout_us);
  w.u32(f.echo_session);
  w.u32(f.echo_sequence);
  for (double v : f.velocity) w.f64(v);
  Writer(out + kCommandSize - 4).u32(crc32(out, kCommandSize - 4));
}

void encode(const FeedbackFrame& f, std::uint8_t* out) {
  Writer w(out);
  w.bytes(kFeedbackMagic, 4);
  w.u16(kVersion);
  w.u16(static_cast<std::uint16_t>(kFeedbackSize));
  w.u32(f.session);
  w.u32(f.sequence);
  w.u32(f.echo_session);
  w.u32(f.echo_sequence);
  w.u64(f.timestamp_ns);
  w.u32(f.cycle);
  w.u32(f.status);
  w.u32(f.faults);
  w.u32(f.flags);
  for (double v : f.position) w.f64(v);
  for (double v : f.velocity) w.f64(v);
  for (double v : f.torque) w.f64(v);
  w.f64(f.caster_angle);
  Writer(out + kFeedbackSize - 4).u32(crc32(out, kFeedbackSize - 4));
}

Receipt decode(const std::uint8_t* data, std::size_t n, CommandFrame* out) {
  const Receipt e = checkFrame(data, n, kCommandSize, kCommandMagic);
  if (e != Receipt::kAccepted) return e;
  Reader r(data + 8);
  CommandFrame f;
  f.session = r.u32();
  f.sequence = r.u32();
  f.timestamp_ns = r.u64();
  f.flags = r.u32() & kCommandFlagsDefined;
  f.timeout_us = r.u32();
  f.echo_session = r.u32();
  f.echo_sequence = r.u32();
  for (double& v : f.velocity) v = r.f64();
  if (f.session == 0 || f.timestamp_ns >= kTimestampLimit || !finite(f.velocity) ||
      f.timeout_us < kTimeoutMinUs || f.timeout_us > kTimeoutMaxUs) {
    return Receipt::kBadValue;
  }
  *out = f;
  return Receipt::kAccepted;
}

Receipt decode(const std::uint8_t* data, std::size_t n, FeedbackFrame* out) {
  const Receipt e = checkFrame(data, n, kFeedbackSize, kFeedbackMagic);
  if (e != Receipt::kAccepted) return e;
  Reader r(data + 8);
  FeedbackFrame f;
  f.session = r.u32();
  f.sequence = r.u32();
  f.echo_session = r.u32();
  f.echo_sequence = r.u32();
  f.timestamp_ns = r.u64();
  f.cycle = r.u32();
  f.status = r.u32() & kStatusDefined;
  f.faults = r.u32();
  f.flags = r.u32() & kFeedbackFlagsDefined;
  for (double& v : f.position) v = r.f64();
  for (double& v : f.velocity) v = r.f64();
  for (double& v : f.torque) v = r.f64();
  f.caster_angle = r.f64();
  // The caster angle is meaningful, and so checked, only with CASTER_VALID (rule 9).
  const bool caster_ok = !(f.flags & kFeedbackCasterValid) || std::isfinite(f.caster_angle);
  if (f.session == 0 || f.timestamp_ns >= kTimestampLimit || !finite(f.position) ||
      !finite(f.velocity) || !finite(f.torque) || !caster_ok) {
    return Receipt::kBadValue;
  }
  *out = f;
  return Receipt::kAccepted;
}

std::int64_t ReceiverCounters::rejected() const {
  std::int64_t n = 0;
  for (int i = 1; i < kReceiptCount; ++i) n += by_receipt[i];
  return n;
}

template <typename Frame>
Receipt Receiver<Frame>::receive(std::int64_t now_ns, const std::uint8_t* data, std::size_t n,
                                 bool from_peer, Frame* out) {
  new_session_ = false;
  Receipt r = Receipt::kForeign;
  Frame f;
  std::uint64_t gaps = 0;
  if (from_peer && (r = decode(data, n, &f)) == Receipt::kAccepted) {
    // Rule 11, 3: the frame answers one of our frames that the current session never answered.
    const bool ours = own_session_ != 0 && f.echo_session == own_session_;
    const bool newer =
        ours && (!have_echo_ || static_cast<std::int32_t>(f.echo_sequence - newest_echo_) > 0);
    using V = SessionTracker<std::uint32_t>::Verdict;
    switch (sessions_.check(f.session, f.sequence, now_ns, newer, &gaps)) {
      case V::kOldSession:
        r = Receipt::kOldSession;
        break;
      case V::kDuplicate:
        r = Receipt::kDuplicate;
        break;
      case V::kOutOfOrder:
        r = Receipt::kOutOfOrder;
        break;
      case V::kNewSession:
        new_session_ = true;
        have_echo_ = false;
        ++counters_.sessions;
        break;
      case V::kAccept:
        counters_.sequence_gaps += static_cast<std::int64_t>(gaps);
        break;
    }
    if (r == Receipt::kAccepted && ours &&
        (!have_echo_ || static_cast<std::int32_t>(f.echo_sequence - newest_echo_) > 0)) {
      have_echo_ = true;
      newest_echo_ = f.echo_sequence;
    }
  }
  ++counters_.by_receipt[static_cast<int>(r)];
  if (r == Receipt::kAccepted) *out = f;
  return r;
}

template class Receiver<CommandFrame>;
template class Receiver<FeedbackFrame>;

std::uint32_t randomSession() {
  std::random_device rd;
  std::uint32_t s = 0;
  while (s == 0) s = static_cast<std::uint32_t>(rd());
  return s;
}

}  // namespace odd::link
