// The UDP protocol to the PLC, version 1 (docs/plc_protocol.md): encoders, decoders that reject
// every malformed frame with a reason, and sequence tracking. No sockets here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace odd::plc {

constexpr std::uint16_t kVersion = 1;
constexpr std::size_t kCommandSize = 60;    ///< [bytes]
constexpr std::size_t kFeedbackSize = 124;  ///< [bytes]

// Command flags.
constexpr std::uint32_t kFlagEnable = 1u << 0;
constexpr std::uint32_t kFlagStopping = 1u << 1;
constexpr std::uint32_t kFlagFault = 1u << 2;
// Feedback status bits.
constexpr std::uint32_t kStatusEnabled = 1u << 0;
constexpr std::uint32_t kStatusTimeout = 1u << 1;
constexpr std::uint32_t kStatusFault = 1u << 2;
// Feedback flags.
constexpr std::uint32_t kFeedbackCasterValid = 1u << 0;

struct CommandFrame {
  std::uint32_t sequence = 0;
  std::uint32_t flags = 0;
  std::uint64_t timestamp_ns = 0;    ///< sender's CLOCK_MONOTONIC [ns]
  std::uint32_t timeout_us = 0;      ///< command timeout [us]
  std::array<double, 3> velocity{};  ///< left, right [rad/s], platform [rad/s]
};

struct FeedbackFrame {
  std::uint32_t sequence = 0;
  std::uint32_t echo_sequence = 0;  ///< last valid command sequence received
  std::uint64_t timestamp_ns = 0;   ///< PLC clock [ns]
  std::uint32_t cycle = 0;          ///< PLC cycle counter
  std::uint32_t status = 0;
  std::uint32_t faults = 0;
  std::uint32_t flags = 0;
  std::array<double, 3> position{};  ///< [rad]
  std::array<double, 3> velocity{};  ///< [rad/s]
  std::array<double, 3> torque{};    ///< [N m]
  double caster_angle = 0.0;         ///< [rad], valid with kFeedbackCasterValid
};

/// Why a frame was rejected (kOk: accepted). Order is the order of the checks.
enum class DecodeError : std::uint8_t {
  kOk = 0,
  kShort,
  kLong,
  kBadMagic,
  kBadVersion,
  kBadLength,
  kBadCrc,
  kBadValue,
};
constexpr int kDecodeErrorCount = 8;
const char* toString(DecodeError e);

/// CRC-32 (IEEE 802.3, as zlib's crc32) of n bytes.
std::uint32_t crc32(const std::uint8_t* data, std::size_t n);

/// Writes the frame into out (exactly kCommandSize / kFeedbackSize bytes).
void encode(const CommandFrame& f, std::uint8_t* out);
void encode(const FeedbackFrame& f, std::uint8_t* out);

/// Decodes n bytes; on any error *out is left unchanged.
DecodeError decode(const std::uint8_t* data, std::size_t n, CommandFrame* out);
DecodeError decode(const std::uint8_t* data, std::size_t n, FeedbackFrame* out);

/// Classifies incoming sequence numbers (signed 32-bit difference, so wrapping is fine).
class SequenceTracker {
 public:
  enum class Verdict : std::uint8_t { kAccept, kDuplicate, kOutOfOrder };
  /// The verdict for sequence s; accepted sequences become the new reference and *lost gets
  /// the number of sequences skipped (0 when s follows on).
  Verdict check(std::uint32_t s, std::uint32_t* lost);
  bool started() const { return started_; }

 private:
  bool started_ = false;
  std::uint32_t last_ = 0;
};

}  // namespace odd::plc
