#include "offset_diff_drive/link/plc_protocol.h"

#include <cmath>
#include <cstring>

namespace odd::plc {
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

// The checks every frame type shares, in the documented order.
DecodeError checkFrame(const std::uint8_t* data, std::size_t n, std::size_t size,
                       const std::uint8_t* magic) {
  if (n < size) return DecodeError::kShort;
  if (n > size) return DecodeError::kLong;
  if (std::memcmp(data, magic, 4) != 0) return DecodeError::kBadMagic;
  Reader r(data + 4);
  if (r.u16() != kVersion) return DecodeError::kBadVersion;
  if (r.u16() != size) return DecodeError::kBadLength;
  if (crc32(data, size - 4) != readU32(data + size - 4)) return DecodeError::kBadCrc;
  return DecodeError::kOk;
}

template <std::size_t N>
bool finite(const std::array<double, N>& a) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

const char* toString(DecodeError e) {
  switch (e) {
    case DecodeError::kOk:
      return "ok";
    case DecodeError::kShort:
      return "short";
    case DecodeError::kLong:
      return "long";
    case DecodeError::kBadMagic:
      return "bad_magic";
    case DecodeError::kBadVersion:
      return "bad_version";
    case DecodeError::kBadLength:
      return "bad_length";
    case DecodeError::kBadCrc:
      return "bad_crc";
    case DecodeError::kBadValue:
      return "bad_value";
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
  w.u32(f.sequence);
  w.u32(f.flags);
  w.u64(f.timestamp_ns);
  w.u32(f.timeout_us);
  w.u32(0);  // reserved
  for (double v : f.velocity) w.f64(v);
  Writer(out + kCommandSize - 4).u32(crc32(out, kCommandSize - 4));
}

void encode(const FeedbackFrame& f, std::uint8_t* out) {
  Writer w(out);
  w.bytes(kFeedbackMagic, 4);
  w.u16(kVersion);
  w.u16(static_cast<std::uint16_t>(kFeedbackSize));
  w.u32(f.sequence);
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

DecodeError decode(const std::uint8_t* data, std::size_t n, CommandFrame* out) {
  const DecodeError e = checkFrame(data, n, kCommandSize, kCommandMagic);
  if (e != DecodeError::kOk) return e;
  Reader r(data + 8);
  CommandFrame f;
  f.sequence = r.u32();
  f.flags = r.u32();
  f.timestamp_ns = r.u64();
  f.timeout_us = r.u32();
  r.skip(4);
  for (double& v : f.velocity) v = r.f64();
  if (!finite(f.velocity)) return DecodeError::kBadValue;
  *out = f;
  return DecodeError::kOk;
}

DecodeError decode(const std::uint8_t* data, std::size_t n, FeedbackFrame* out) {
  const DecodeError e = checkFrame(data, n, kFeedbackSize, kFeedbackMagic);
  if (e != DecodeError::kOk) return e;
  Reader r(data + 8);
  FeedbackFrame f;
  f.sequence = r.u32();
  f.echo_sequence = r.u32();
  f.timestamp_ns = r.u64();
  f.cycle = r.u32();
  f.status = r.u32();
  f.faults = r.u32();
  f.flags = r.u32();
  for (double& v : f.position) v = r.f64();
  for (double& v : f.velocity) v = r.f64();
  for (double& v : f.torque) v = r.f64();
  f.caster_angle = r.f64();
  if (!finite(f.position) || !finite(f.velocity) || !finite(f.torque) ||
      !std::isfinite(f.caster_angle)) {
    return DecodeError::kBadValue;
  }
  *out = f;
  return DecodeError::kOk;
}

SequenceTracker::Verdict SequenceTracker::check(std::uint32_t s, std::uint32_t* lost) {
  *lost = 0;
  if (started_) {
    const std::int32_t d = static_cast<std::int32_t>(s - last_);
    if (d == 0) return Verdict::kDuplicate;
    if (d < 0) return Verdict::kOutOfOrder;
    *lost = static_cast<std::uint32_t>(d - 1);
  }
  started_ = true;
  last_ = s;
  return Verdict::kAccept;
}

}  // namespace odd::plc
