// The UDP protocol to the PLC, version 3 (docs/plc_protocol.md): encoders, decoders that reject
// every malformed frame with a reason, and the receiver rules (sessions, sequences) with their
// counters, shared by both ends of the link. No sockets here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <algorithm>
#include <type_traits>

namespace odd::link {

constexpr std::uint16_t kVersion = 3;
constexpr std::size_t kHeaderSize = 8;      ///< [bytes] magic, version, length: checked first
constexpr std::size_t kCommandSize = 68;    ///< [bytes]
constexpr std::size_t kFeedbackSize = 132;  ///< [bytes]
/// The command timeout field's range [us] (rule 9): 1 ms to 10 s.
constexpr std::uint32_t kTimeoutMinUs = 1000;
constexpr std::uint32_t kTimeoutMaxUs = 10'000'000;
/// Timestamps are below 2^63 [ns] (rule 9).
constexpr std::uint64_t kTimestampLimit = std::uint64_t{1} << 63;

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
// The defined bits of each field; receivers clear the rest (reserved).
constexpr std::uint32_t kCommandFlagsDefined = kFlagEnable | kFlagStopping | kFlagFault | kFlagReset;
constexpr std::uint32_t kStatusDefined = kStatusEnabled | kStatusTimeout | kStatusFault;
constexpr std::uint32_t kFeedbackFlagsDefined = kFeedbackCasterValid;

struct CommandFrame {
  std::uint32_t session = 0;         ///< the bridge's session (non-zero)
  std::uint32_t sequence = 0;
  std::uint64_t timestamp_ns = 0;    ///< sender's CLOCK_MONOTONIC [ns], below 2^63
  std::uint32_t flags = 0;           ///< kFlag* bits
  std::uint32_t timeout_us = 0;      ///< command timeout [us], kTimeoutMinUs..kTimeoutMaxUs
  std::uint32_t echo_session = 0;    ///< the PLC session the bridge follows (0: none yet)
  std::uint32_t echo_sequence = 0;   ///< the last feedback sequence it accepted (0: none)
  std::array<double, 3> velocity{};  ///< left, right [rad/s], platform [rad/s]
};

struct FeedbackFrame {
  std::uint32_t session = 0;  ///< the PLC's session (non-zero)
  std::uint32_t sequence = 0;
  std::uint32_t echo_session = 0;   ///< session of the command frame this one answers
  std::uint32_t echo_sequence = 0;  ///< its sequence
  std::uint64_t timestamp_ns = 0;   ///< PLC clock [ns], below 2^63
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

/// Decodes n bytes: kAccepted, or the first failing check of rules 2-9 (kShort ... kBadValue).
/// Reserved bits are cleared. On any error *out is left unchanged.
Receipt decode(const std::uint8_t* data, std::size_t n, CommandFrame* out);
Receipt decode(const std::uint8_t* data, std::size_t n, FeedbackFrame* out);

/// Rules 10-14 of docs/plc_protocol.md: the peer's session and sequence. T is std::uint32_t for
/// the UDP frames and std::int64_t for the LCM commands; differences are taken modulo 2^bits and
/// read as signed, so wrapping is fine. A session other than the current one is adopted when
/// there is none yet, when the current one has been silent for silence_ns (set by the owner), or
/// when the caller has the evidence that it is newer (rule 11, 3); else it is kOldSession.
template <typename T>
class SessionTracker {
 public:
  enum class Verdict : std::uint8_t { kAccept, kNewSession, kOldSession, kDuplicate, kOutOfOrder };
  /// The verdict for a frame that arrived at now_ns; accepted frames (kAccept, kNewSession)
  /// become the new reference and *gaps gets the number of sequences skipped (0 when it follows
  /// on or starts a session).
  Verdict check(T session, T sequence, std::int64_t now_ns, bool newer, std::uint64_t* gaps) {
    using U = std::make_unsigned_t<T>;
    using S = std::make_signed_t<T>;
    *gaps = 0;
    if (!have_ || session != session_) {
      if (have_ && !newer && now_ns - last_ns_ < silence_ns_) return Verdict::kOldSession;
      have_ = true;
      session_ = session;
      last_ = sequence;
      last_ns_ = now_ns;
      return Verdict::kNewSession;
    }
    const S d = static_cast<S>(static_cast<U>(sequence) - static_cast<U>(last_));
    if (d == 0) return Verdict::kDuplicate;
    if (d < 0) return Verdict::kOutOfOrder;
    *gaps = static_cast<std::uint64_t>(d) - 1;
    last_ = sequence;
    last_ns_ = std::max(last_ns_, now_ns);
    return Verdict::kAccept;
  }
  /// How long the current session must have been silent before another is adopted [ns].
  void setSilence(std::int64_t ns) { silence_ns_ = ns; }
  T session() const { return have_ ? session_ : T{0}; }  ///< current peer session, 0: none yet
  T lastSequence() const { return last_; }              ///< of its last accepted frame

 private:
  bool have_ = false;
  T session_ = 0, last_ = 0;
  std::int64_t last_ns_ = 0, silence_ns_ = 0;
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
  /// own_session: this end's session, which the peer's frames echo (rule 11, 3).
  explicit Receiver(std::uint32_t own_session = 0) : own_session_(own_session) {}
  /// A datagram that arrived at now_ns (CLOCK_MONOTONIC [ns]); from_peer: it came from the
  /// configured peer's address and port. On kAccepted *out holds the frame and newSession()
  /// tells whether it started a peer session.
  Receipt receive(std::int64_t now_ns, const std::uint8_t* data, std::size_t n, bool from_peer,
                  Frame* out);
  /// The silence after which another session is adopted (rule 11, 2) [ns].
  void setSilence(std::int64_t ns) { sessions_.setSilence(ns); }
  bool newSession() const { return new_session_; }
  std::uint32_t peerSession() const { return sessions_.session(); }
  std::uint32_t peerSequence() const { return sessions_.lastSequence(); }
  const ReceiverCounters& counters() const { return counters_; }

 private:
  std::uint32_t own_session_;
  SessionTracker<std::uint32_t> sessions_;
  ReceiverCounters counters_;
  bool new_session_ = false;
  bool have_echo_ = false;     // the current peer session has echoed own_session_
  std::uint32_t newest_echo_ = 0;  // the newest of our sequences it echoed
};

extern template class Receiver<CommandFrame>;
extern template class Receiver<FeedbackFrame>;

/// A random non-zero session identifier (from the operating system's entropy source).
std::uint32_t randomSession();

}  // namespace odd::link
