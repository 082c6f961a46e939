// plc_emulator's PLC without its sockets: the PLC's end of the protocol (PlcSide: sessions, the
// power-up rule, TIMEOUT and FAULT latches) over axes that follow their target exactly, whose
// encoders integrate it, and the PLC's own misbehaviour on request: answering twice, restarting
// with a new session, a stray frame of its first session, a drive fault for a while. The link's
// misbehaviour is FaultyReplies'. The caller passes CLOCK_MONOTONIC times, sends what due()
// returns to the bridge, and owns the pacing.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "offset_diff_drive/link/plc_side.h"
#include "offset_diff_drive/link/reply_faults.h"

namespace odd::link {

struct EmulatorSettings {
  double deceleration = 20.0;          ///< [rad/s^2] its own TIMEOUT stop (> 0)
  double caster_angle = std::nan("");  ///< [rad] reported with CASTER_VALID; NaN: no encoder
  int twice_every = 0;  ///< answer every n-th accepted command with two frames (0: never)
  std::vector<double> restart_after;  ///< [s] restarts: a new session, sequences anew
  double stray_after = -1;  ///< [s] then the first reply of the first session once more
  double fault_after = -1, fault_for = -1;  ///< [s] a drive fault from, and for (< 0: never)
  std::uint32_t fault_bits = 0x1;
  link::ReplyFaults faults;
  /// config::Error naming the field: deceleration not > 0, a negative count, a bad fault setting.
  void validate() const;
};

class EmulatedPlc {
 public:
  /// Powered up at start_ns with a random session; notice(line) is told of each restart and
  /// the stray frame (plc_emulator prints them). Throws config::Error for bad settings.
  EmulatedPlc(const EmulatorSettings& s, std::int64_t start_ns,
              std::function<void(const std::string&)> notice = {});

  /// Time passes to now_ns: a restart that is due, the fault window.
  void tick(std::int64_t now_ns);
  /// A datagram that arrived at arrival_ns (<= now_ns, the kernel's stamp): its command, when
  /// accepted, which is answered (the replies queued for due()).
  std::optional<CommandFrame> onDatagram(std::int64_t arrival_ns, std::int64_t now_ns,
                                         const std::uint8_t* data, std::size_t n);
  /// The encoders integrated to now_ns, a stray frame that is due; then the datagrams due by
  /// now_ns, in the order to send them.
  std::vector<link::Outgoing> due(std::int64_t now_ns);

  const PlcSide& plc() const { return *plc_; }
  std::uint32_t session() const { return plc_->session(); }
  const std::array<double, 3>& position() const { return position_; }  ///< encoders [rad]
  std::size_t restarts() const { return restarts_; }
  const link::FaultyReplies& link() const { return link_; }
  /// Accepted, rejected, bridge sessions and sequence gaps over every session, and this one's
  /// timeouts and status: plc_emulator's closing line.
  std::string summary() const;

 private:
  void advance(std::int64_t u);  // the encoders to time u
  void queue(const std::vector<std::uint8_t>& bytes, std::int64_t due);

  EmulatorSettings s_;
  std::function<void(const std::string&)> notice_;
  std::unique_ptr<PlcSide> plc_;
  link::FaultyReplies link_;
  std::int64_t start_ns_, program_start_ns_, last_update_ns_;
  std::size_t restarts_ = 0;
  std::array<double, 3> position_{}, velocity_{};  // absolute encoders: kept through a restart
  std::vector<std::uint8_t> first_reply_;          // of the first session, for stray_after
  bool stray_sent_ = false;
  std::deque<link::Outgoing> out_;
  ReceiverCounters before_restart_;
};

}  // namespace odd::link
