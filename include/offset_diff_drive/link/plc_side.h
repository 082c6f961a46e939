// The PLC's end of the protocol (docs/plc_protocol.md, "The PLC's side"): the receiver rules,
// the power-up rule, the TIMEOUT and FAULT latches, what the drives are to follow, and the
// header of each reply. plc_emulator and physics_node's PLC (physics/plc_standin.h) put their
// axes behind it; no sockets here.
#pragma once

#include <array>
#include <cstdint>

#include "offset_diff_drive/link/plc_protocol.h"

namespace odd::link {

class PlcSide {
 public:
  /// session: the PLC program's non-zero session; deceleration [rad/s^2] of the fastest axis in
  /// its own category 1 stop on TIMEOUT (finite, > 0; else std::invalid_argument).
  PlcSide(std::uint32_t session, double deceleration);

  /// A datagram from the bridge at now_ns (CLOCK_MONOTONIC [ns]). Returns true when it was
  /// accepted: then a reply is due (reply()).
  bool onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n,
                  bool from_peer = true);

  /// Advances to now_ns: trips TIMEOUT when the last frame's timeout has passed while the
  /// drives follow, and ramps the axes down while it is latched. Returns the rates the drives
  /// are to follow [rad/s].
  const std::array<double, 3>& update(std::int64_t now_ns);

  /// A drive fault with these bits (category 0: the drives are off at once); bits = 0 says the
  /// cause is gone, after which a RESET frame clears the latched FAULT.
  void setFaultCause(std::uint32_t bits);

  /// The feedback frame answering the last accepted command: session, the next sequence, the
  /// echo, status and fault bits, timestamp and cycle. The caller fills the measurements.
  FeedbackFrame reply(std::int64_t now_ns, std::uint32_t cycle);

  std::uint32_t status() const;
  const std::array<double, 3>& target() const { return target_; }
  const ReceiverCounters& counters() const { return receiver_.counters(); }
  std::int64_t timeouts() const { return timeouts_; }  ///< times TIMEOUT tripped
  /// Frames with ENABLE refused by the power-up rule (they echoed another PLC session).
  std::int64_t enableRefused() const { return enable_refused_; }
  /// Whether the axes are at rest, so that a frame without ENABLE clears TIMEOUT: the PLC's own
  /// stop has brought its target to zero and the drives report standstill (setAxesAtRest).
  bool atRest() const;
  /// The drives' standstill as the PLC's owner judges it (plc_standin: every axis below its
  /// threshold for a while); true by default, for axes that follow their target exactly.
  void setAxesAtRest(bool at_rest) { axes_at_rest_ = at_rest; }
  std::uint32_t session() const { return session_; }
  const CommandFrame& lastCommand() const { return last_; }  ///< the last accepted one

 private:
  bool following() const { return enable_ && !timeout_ && !fault_; }

  std::uint32_t session_;
  double deceleration_;
  Receiver<CommandFrame> receiver_;
  CommandFrame last_;        // the last accepted command
  bool have_command_ = false;
  std::int64_t last_valid_ns_ = 0, last_update_ns_ = -1;
  bool enable_ = false;
  bool timeout_ = false;     // latched TIMEOUT
  bool fault_ = false;       // latched FAULT
  bool axes_at_rest_ = true;
  std::uint32_t fault_cause_ = 0, fault_bits_ = 0;
  std::array<double, 3> target_{};
  std::uint32_t sequence_ = 0;
  std::int64_t timeouts_ = 0, enable_refused_ = 0;
};

}  // namespace odd::link
