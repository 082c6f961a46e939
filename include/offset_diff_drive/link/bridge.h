// The PLC bridge's logic (DESIGN.md section 9): its state machine, counters and real-time loop,
// behind clock and link interfaces so that tests replace them. No sockets, LCM or threads here;
// src/bridge/plc_bridge.cpp provides the real clock, the UDP link and the LCM thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "offset_diff_drive/link/latest_value.h"
#include "offset_diff_drive/link/plc_protocol.h"
#include "offset_diff_drive/link/timing_stats.h"

namespace odd::bridge {

struct Config {
  std::int64_t period_ns = 4'000'000;  ///< command period [ns]
  double command_timeout = 0.1;        ///< [s] without a fresh LCM command: ramp to zero
  double feedback_timeout = 0.1;       ///< [s] without valid feedback: fault
  double plc_timeout = 0.02;           ///< [s] sent to the PLC in every frame
  double deceleration = 20.0;          ///< [rad/s^2] ramp to zero on a stale command
  std::array<double, 3> axis_limit{30.0, 30.0, 6.0};  ///< |rate| limits [rad/s]
  int stop_periods = 10;  ///< zero-velocity frames before the disable frame

  /// Throws std::invalid_argument naming the first bad value (NaN fails).
  void validate() const;
};

/// A command as handed over from the LCM thread.
struct AxisCommand {
  std::int64_t received_ns = 0;  ///< CLOCK_MONOTONIC when it arrived [ns]
  std::int64_t sequence = 0;
  std::array<double, 3> rate{};  ///< left, right, platform [rad/s]
  bool enable = false;
  bool reset = false;  ///< clear a latched feedback fault
};

enum class State : std::int8_t { kStarting = 0, kRunning, kStale, kFault, kStopping };
const char* toString(State s);

struct Counters {
  std::int64_t frames_sent = 0;
  std::int64_t feedback_received = 0;
  std::int64_t feedback_lost = 0;
  std::int64_t feedback_late = 0;
  std::int64_t feedback_invalid = 0;
  std::int64_t feedback_duplicate = 0;
  std::int64_t feedback_out_of_order = 0;
  std::int64_t foreign_frames = 0;
  std::int64_t stale_periods = 0;
  std::int64_t rejected_commands = 0;
  std::int64_t deadline_misses = 0;
  std::array<std::int64_t, plc::kDecodeErrorCount> invalid_by_reason{};
};

/// A snapshot for the status publisher.
struct Status {
  std::int64_t time_ns = 0;
  State state = State::kStarting;
  const char* reason = "";
  Counters counters;
  Percentiles lateness_total{}, lateness_second{};  ///< [us]
};

/// Accepted feedback for the LCM side.
struct FeedbackSample {
  std::int64_t received_ns = 0;
  double latency_ms = -1.0;  ///< command sent -> echoed [ms], -1 if unknown
  plc::FeedbackFrame frame;
};

/// The state machine: decides each period's command frame from the latest command and the
/// feedback seen; owns the counters. Everything here is allocation-free after construction.
class Core {
 public:
  explicit Core(const Config& c);

  /// A datagram that arrived at now_ns; from_peer is false for any other address or port.
  /// Returns true (and fills *out) for accepted feedback.
  bool onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n, bool from_peer,
                  FeedbackSample* out);

  /// The command frame for the period starting at now_ns; cmd is the newest command handed over
  /// (nullptr: none new since the last call).
  plc::CommandFrame tick(std::int64_t now_ns, const AxisCommand* cmd);

  void requestStop() { stop_requested_ = true; }
  /// True once the disable frame has been produced.
  bool finished() const { return finished_; }

  State state() const { return state_; }
  const char* reason() const { return reason_; }
  const Counters& counters() const { return counters_; }
  Counters& counters() { return counters_; }
  const std::array<double, 3>& output() const { return output_; }

 private:
  void setState(State s, const char* why);

  Config cfg_;
  State state_ = State::kStarting;
  const char* reason_ = "no command yet";
  Counters counters_;
  AxisCommand last_cmd_;
  bool have_cmd_ = false;
  std::array<double, 3> output_{};  // rates sent last [rad/s]
  std::int64_t last_feedback_ns_ = -1;
  std::int64_t first_tick_ns_ = -1;
  std::int64_t last_tick_ns_ = -1;
  bool fault_latched_ = false;
  plc::SequenceTracker feedback_seq_;
  std::uint32_t sequence_ = 0;
  static constexpr int kSentRing = 256;  // send times by sequence, for the echo latency
  std::array<std::int64_t, kSentRing> sent_ns_{};
  bool stop_requested_ = false;
  int stop_left_ = -1;
  bool finished_ = false;
};

/// The loop's clock: CLOCK_MONOTONIC in the process, a fake in tests.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now() = 0;
  /// Sleeps until the absolute time t [ns] (returns at once if it has passed).
  virtual void sleepUntil(std::int64_t t) = 0;
};

/// The link to the PLC: a UDP socket in the process, a fake in tests. Neither call may block.
class Link {
 public:
  virtual ~Link() = default;
  virtual void send(const std::uint8_t* data, std::size_t n) = 0;
  /// One waiting datagram into buf (returns its size, 0 if none); *from_peer tells whether it
  /// came from the configured PLC address and port, *arrival_ns when it arrived
  /// (CLOCK_MONOTONIC [ns]; the kernel's receive time where available).
  virtual std::size_t receive(std::uint8_t* buf, std::size_t cap, bool* from_peer,
                              std::int64_t* arrival_ns) = 0;
};

/// Hand-over points between the loop and the other threads.
struct Mailboxes {
  LatestValue<AxisCommand> command;      ///< LCM thread -> loop
  LatestValue<FeedbackSample> feedback;  ///< loop -> LCM thread
  LatestValue<Status> status;            ///< loop -> LCM thread, once a second
};

/// The real-time loop: absolute deadlines on the period grid; each period it drains the link,
/// takes the newest command, sends one frame. A period that starts after its deadline has
/// passed (a miss) is counted and the grid kept: the next deadline is the next grid point in the
/// future, never a burst of catch-up frames. Returns when the core has finished (after `stop`
/// is set: zero frames, then a disable frame). No allocation, locking or logging inside.
void runLoop(Core& core, Clock& clock, Link& link, Mailboxes& mail, const std::atomic<bool>& stop,
             std::int64_t period_ns);

}  // namespace odd::bridge
