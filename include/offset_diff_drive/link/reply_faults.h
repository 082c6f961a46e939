// A misbehaving link between a PLC and the bridge, as a decorator on the PLC's replies: each
// reply becomes no datagram (dropped, or the PLC silent), one (delayed, corrupted, truncated), or
// several (duplicated, one more from a foreign port, an empty one after it, a held-back one
// after a newer one). plc_emulator's flags and physics_node's drop_fraction and
// corrupt_fraction are these settings; both PLC stand-ins pass their replies through it. No
// sockets and no clock: the caller gives the times and sends what comes out when it is due.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace odd::link {

/// Every n-th reply (counting each reply the PLC makes, from 1; 0: never), a fraction of them
/// (drawn from `seed`), a delay and a silent window.
struct ReplyFaults {
  int drop_every = 0;       ///< not sent
  int duplicate_every = 0;  ///< sent twice
  int reorder_every = 0;    ///< held back and sent after the next
  int corrupt_every = 0;    ///< one bit flipped (kCorruptByte): only the CRC can tell
  int truncate_every = 0;   ///< cut short by kTruncateBytes
  int empty_every = 0;      ///< followed by an empty datagram
  int foreign_every = 0;    ///< also sent from the foreign socket
  double drop_fraction = 0.0;     ///< [0, 1] not sent
  double corrupt_fraction = 0.0;  ///< [0, 1] one bit flipped
  std::uint64_t seed = 1;         ///< of the fractions' draws
  double delay_ms = 0.0;          ///< [ms] >= 0, every reply
  double silent_after = -1.0;     ///< [s] since the start, no replies from then (< 0: never)
  double silent_for = -1.0;       ///< [s] replies again after this long (< 0: never again)

  /// config::Error naming the field (in `section`'s words): a negative count or delay, a fraction
  /// outside [0, 1], anything not finite.
  void validate(const char* section) const;
};

/// The byte a corruption flips (a bit of a position in the feedback frame) and how much a
/// truncation cuts off.
constexpr std::size_t kCorruptByte = 50;
constexpr std::size_t kTruncateBytes = 7;

/// One datagram to send and when (CLOCK_MONOTONIC [ns]).
struct Outgoing {
  std::int64_t due_ns = 0;
  std::vector<std::uint8_t> bytes;
  bool foreign = false;  ///< from the foreign socket rather than the PLC's own
};

class FaultyReplies {
 public:
  /// Throws config::Error for settings that validate() refuses.
  explicit FaultyReplies(const ReplyFaults& f, const char* section = "plc_emulator");

  /// The PLC's reply at now_ns, t_s [s] since the start (for the silent window): what it
  /// becomes is appended to *out, in the order it is to be sent. Returns false when nothing of
  /// it goes out now (dropped, silent, or held back to be reordered).
  bool pass(double t_s, std::int64_t now_ns, const std::uint8_t* reply, std::size_t n,
            std::vector<Outgoing>* out);
  /// Forgets a reply held back (the PLC restarted).
  void clear() { held_.clear(); }

  const ReplyFaults& settings() const { return f_; }
  std::uint64_t replies() const { return replies_; }      ///< passed in
  std::uint64_t dropped() const { return dropped_; }      ///< not sent (silent included)
  std::uint64_t corrupted() const { return corrupted_; }  ///< sent with a flipped bit

 private:
  ReplyFaults f_;
  std::mt19937_64 rng_;
  std::vector<std::uint8_t> held_;
  std::uint64_t replies_ = 0, dropped_ = 0, corrupted_ = 0;
};

}  // namespace odd::link
