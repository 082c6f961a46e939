// The UDP protocol to the PLC, version 2 (docs/plc_protocol.md): encoders, decoders that reject
// every malformed frame with a reason, and the receiver rules (sessions, sequences) with their
// counters, shared by both ends of the link. No sockets here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace odd::plc {

constexpr std::uint16_t kVersion = 2;
constexpr std::size_t kCommandSize = 60;    ///< [bytes]
constexpr std::size_t kFeedbackSize = 132;  ///< [bytes]

// Command flags.
constexpr std::uint32_t kFlagEnable = 1u << 0;
constexpr std::uint32_t kFlagStopping = 1u << 1;
constexpr std::uint32_t kFlagFault = 1u << 2;
constexpr std::uint32_t kFlagReset = 1u << 3;
// Feedback status bits.
constexpr std::uint32_t kStatusEnabled = 1u << 0;
constexpr std::uint32_t kStatusTimeout = 1u << 1;
constexpr std::uint32_t kStatusFault = 1u << 2;
// Feedback flags.
constexpr std::uint32_t kFeedbackCasterValid = 1u << 0;

struct CommandFrame {
  std::uint32_t session = 0;         ///< the bridge's session (non-zero)
  std::uint32_t sequence = 0;
  std::uint64_t timestamp_ns = 0;    ///< sender's CLOCK_MONOTONIC [ns]
  std::uint32_t flags = 0;           ///< kFlag* bits
  std::uint32_t timeout_us = 0;      ///< command timeout [us]
  std::array<double, 3> velocity{};  ///< left, right [rad/s], platform [rad/s]
};

struct FeedbackFrame {
  std::uint32_t session = 0;  ///< the PLC's session (non-zero)
  std::uint32_t sequence = 0;
  std::uint32_t echo_session = 0;   ///< session of the last valid command accepted (0: none)
  std::uint32_t echo_sequence = 0;  ///< its sequence
  std::uint64_t timestamp_ns = 0;   ///< PLC clock [ns]
  std::uint32_t cycle = 0;          ///< PLC cycle counter
  std::uint32_t status = 0;         ///< kStatus* bits
  std::uint32_t faults = 0;         ///< drive-specific fault bits
  std::uint32_t flags = 0;          ///< kFeedback* bits
  std::array<double, 3> position{};  ///< [rad]
  std::array<double, 3> velocity{};  ///< [rad/s]
  std::array<double, 3> torque{};    ///< [N m]
  double caster_angle = 0.0;         ///< [rad], meaningful only with kFeedbackCasterValid
};

/// The outcome of receiving one datagram, in the order of the checks of docs/plc_protocol.md
/// (kAccepted first). The values index ReceiverCounters::by_receipt.
enum class Receipt : std::uint8_t {
  kAccepted = 0,
  kForeign,
  kShort,
  kLong,
  kBadMagic,
  kBadVersion,
  kBadLength,
  kBadCrc,
  kBadValue,
  kOldSession,
  kDuplicate,
  kOutOfOrder,
};
constexpr int kReceiptCount = 12;
/// The counter name of docs/plc_protocol.md ("accepted", "foreign", "short", ...).
const char* toString(Receipt r);

/// CRC-32 (IEEE 802.3, as zlib's crc32) of n bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n);

/// Writes the frame into out (exactly kCommandSize / kFeedbackSize bytes).
void encode(const CommandFrame& f, std::uint8_t* out);
void encode(const FeedbackFrame& f, std::uint8_t* out);

/// Decodes n bytes: kAccepted, or the first failing check of rules 2-8 (kShort ... kBadValue).
/// On any error *out is left unchanged.
Receipt decode(const std::uint8_t* data, std::size_t n, CommandFrame* out);
Receipt decode(const std::uint8_t* data, std::size_t n, FeedbackFrame* out);

/// Rules 9-13 of docs/plc_protocol.md: the peer's session and sequence. T is std::uint32_t for
/// the UDP frames and std::int64_t for the LCM commands; differences are taken modulo 2^bits and
/// read as signed, so wrapping is fine.
template <typename T>
class SessionTracker {
 public:
  enum class Verdict : std::uint8_t { kAccept, kNewSession, kOldSession, kDuplicate, kOutOfOrder };
  /// The verdict for a frame; accepted frames (kAccept, kNewSession) become the new reference
  /// and *gaps gets the number of sequences skipped (0 when it follows on or starts a session).
  Verdict check(T session, T sequence, std::uint64_t* gaps) {
    using U = std::make_unsigned_t<T>;
    using S = std::make_signed_t<T>;
    *gaps = 0;
    if (session != session_) {
      if (previous_ != 0 && session == previous_) return Verdict::kOldSession;
      previous_ = session_;
      session_ = session;
      last_ = sequence;
      return Verdict::kNewSession;
    }
    const S d = static_cast<S>(static_cast<U>(sequence) - static_cast<U>(last_));
    if (d == 0) return Verdict::kDuplicate;
    if (d < 0) return Verdict::kOutOfOrder;
    *gaps = static_cast<std::uint64_t>(d) - 1;
    last_ = sequence;
    return Verdict::kAccept;
  }
  T session() const { return session_; }  ///< current peer session, 0: none yet

 private:
  T session_ = 0, previous_ = 0;
  T last_ = 0;
};

struct ReceiverCounters {
  std::array<std::int64_t, kReceiptCount> by_receipt{};  ///< per Receipt; [kAccepted]: accepted
  std::int64_t sessions = 0;       ///< peer sessions seen (1 after the first accepted frame)
  std::int64_t sequence_gaps = 0;  ///< sequences skipped within sessions (rule 13)
  std::int64_t count(Receipt r) const { return by_receipt[static_cast<int>(r)]; }
  std::int64_t rejected() const;  ///< every datagram not accepted
};

/// One end's receiver: every rule of the table in docs/plc_protocol.md and its counters.
/// Frame is CommandFrame (the PLC's side) or FeedbackFrame (the bridge's side).
template <typename Frame>
class Receiver {
 public:
  /// from_peer: the datagram came from the configured peer's address and port. On kAccepted
  /// *out holds the frame and newSession() tells whether it started a peer session.
  Receipt receive(const std::uint8_t* data, std::size_t n, bool from_peer, Frame* out);
  bool newSession() const { return new_session_; }
  std::uint32_t peerSession() const { return sessions_.session(); }
  const ReceiverCounters& counters() const { return counters_; }

 private:
  SessionTracker<std::uint32_t> sessions_;
  ReceiverCounters counters_;
  bool new_session_ = false;
};

extern template class Receiver<CommandFrame>;
extern template class Receiver<FeedbackFrame>;

/// A random non-zero session identifier (from the operating system's entropy source).
std::uint32_t randomSession();

}  // namespace odd::plc
