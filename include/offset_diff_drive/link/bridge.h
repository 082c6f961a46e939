// The PLC bridge's logic (docs/plc_protocol.md, "The bridge's side"): the check of LCM commands,
// the state machine with its stop categories and counters, and the real-time loop, behind clock
// and link interfaces so that tests replace them. No sockets, LCM or threads here;
// src/programs/plc_bridge.cpp provides the real clock, the UDP link and LCM.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "offset_diff_drive/config/schema.h"
#include "offset_diff_drive/link/io.h"
#include "offset_diff_drive/link/latest_value.h"
#include "offset_diff_drive/link/plc_protocol.h"
#include "offset_diff_drive/link/spsc_queue.h"
#include "offset_diff_drive/link/timing_stats.h"

namespace odd::link {

/// The loop's configuration; its keys, ranges and defaults are bridgeConfigSchema()'s (the table in
/// docs/plc_protocol.md, "Configuration of the bridge").
struct BridgeConfig {
  std::int64_t period_ns = 4'000'000;  ///< command period [ns] (written in ms: period_ms)
  double command_timeout = 0.1;        ///< [s] a command older than this is stale: the ramp
  double feedback_timeout = 0.1;       ///< [s] without valid feedback: fault
  double plc_timeout = 0.02;           ///< [s] sent to the PLC in every frame
  double deceleration = 20.0;          ///< [rad/s^2] of the fastest axis in every ramp
  /// [rad/s^2] the largest change per second of any axis while running: the last line against
  /// a step in the commands (drive_node's own limits are below it).
  double acceleration = 50.0;
  std::array<double, 3> axis_limit{30.0, 30.0, 6.0};  ///< |rate| limits [rad/s]
  int stop_periods = 10;  ///< held zero frames at least before the disable frame on a signal
  /// [rad/s] every measured axis rate below this (in fresh feedback): the axes are at rest, and
  /// a category 1 stop may disable the drives.
  double standstill_velocity = 0.05;
  /// [s] a category 1 stop disables after ceil(this / period) held frames even if the feedback
  /// does not show the axes at rest (or there is none): the bound of the hold.
  double standstill_timeout = 0.5;

  /// Throws config::Error naming the first value out of its range (NaN fails) or a broken rule.
  void validate() const;
};

/// The keys of BridgeConfig with their ranges (used by BridgeConfig::validate() and plc_bridge's
/// settings).
const config::Schema<BridgeConfig>& bridgeConfigSchema();

/// A command as the LCM thread hands it to the loop.
struct AxisCommand {
  std::int64_t stamp_ns = 0;     ///< publisher's CLOCK_MONOTONIC when published [ns]: its age
  std::int64_t received_ns = 0;  ///< the bridge's CLOCK_MONOTONIC when it arrived [ns]
  std::int64_t session = 0;      ///< publisher's session (non-zero)
  std::int64_t sequence = 0;     ///< +1 per command within the session
  std::array<double, 3> rate{};  ///< left, right, platform [rad/s]
  bool enable = false;
  /// Reset requests accepted so far (the LCM side counts them). The loop acts on an increase,
  /// so a reset is not lost when a newer command overwrites it before the loop reads it.
  std::int64_t resets = 0;
};

/// The checks of an LCM command before it may reach the loop, in this order.
enum class CommandVerdict : std::uint8_t {
  kAccepted = 0,
  kNonFinite,  ///< a rate not finite
  kRange,      ///< beyond the axis limits
  kBadTime,    ///< timestamp 0 or from the future (not this computer's CLOCK_MONOTONIC)
  kExpired,    ///< older than command_timeout on arrival
  kDuplicate,  ///< the same sequence as the last accepted one
  kOld,        ///< an older sequence, session 0, or another session while the current is live
};
constexpr int kCommandVerdictCount = 7;
const char* toString(CommandVerdict v);

struct CommandCounters {
  std::array<std::int64_t, kCommandVerdictCount> by_verdict{};  ///< [kAccepted]: accepted
  std::int64_t sessions = 0;  ///< publisher sessions seen
  std::int64_t count(CommandVerdict v) const { return by_verdict[static_cast<int>(v)]; }
};

/// Checks LCM commands (LCM thread). Another publisher session is accepted (a restarted drive
/// node, whose sequence starts again) once the current one's last accepted command is older than
/// command_timeout; before that it is kOld, so that two publishers never take turns.
class CommandFilter {
 public:
  explicit CommandFilter(const BridgeConfig& c);
  /// The verdict for command c arriving at now_ns (CLOCK_MONOTONIC [ns]). An accepted command
  /// with the reset flag is counted, and every accepted one carries the count in c->resets.
  CommandVerdict check(AxisCommand* c, bool reset, std::int64_t now_ns);
  const CommandCounters& counters() const { return counters_; }

 private:
  BridgeConfig cfg_;
  link::SessionTracker<std::int64_t> sessions_;
  CommandCounters counters_;
  std::int64_t resets_ = 0;
};

/// The bridge's states (docs/plc_protocol.md, state table). The values are bridge_status_t's.
enum class BridgeState : std::int8_t {
  kStarting = 0,
  kRunning = 1,
  kStale = 2,
  kFault = 3,
  kStopping = 4,
  kPlcFault = 5,
  kDisabled = 6,
};
const char* toString(BridgeState s);

struct BridgeCounters {
  std::int64_t frames_sent = 0;
  /// Accepted feedback frames the loop could not hand to the LCM thread (its queue was full).
  std::int64_t feedback_unpublished = 0;
  link::ReceiverCounters feedback;           ///< per receiver rule, PLC sessions, sequence gaps
  std::int64_t feedback_missed_periods = 0;  ///< periods after the first feedback without one
  std::int64_t feedback_late = 0;  ///< accepted with the echoed frame sent over a period before
  std::int64_t stale_periods = 0;  ///< periods in the stale state
  std::int64_t deadline_misses = 0;
  std::int64_t receive_capped_periods = 0;  ///< periods that read kMaxDatagramsPerPeriod
};

/// Datagrams the loop reads at most per period (the PLC sends one; duplicates and strays a few).
constexpr int kMaxDatagramsPerPeriod = 8;

/// A snapshot for the status publisher.
struct BridgeStatus {
  std::int64_t time_ns = 0;  ///< CLOCK_MONOTONIC [ns]
  BridgeState state = BridgeState::kStarting;
  const char* reason = "";
  BridgeCounters counters;
  std::uint32_t plc_session = 0;  ///< the PLC's current session (0: none yet)
  std::uint32_t plc_status = 0;   ///< the latest accepted feedback's status bits
  std::uint32_t plc_faults = 0;   ///< and its fault bits
  Percentiles lateness_total{}, lateness_second{};  ///< [us]
};

/// Accepted feedback for the LCM side.
struct FeedbackSample {
  std::int64_t received_ns = 0;  ///< CLOCK_MONOTONIC (the kernel's receive time) [ns]
  double latency_ms = -1.0;      ///< command sent -> echoed [ms], -1 if unknown
  link::FeedbackFrame frame;
};

/// The state machine: decides each period's command frame from the latest command and the
/// feedback seen; owns the counters. Allocation-free after construction.
class BridgeMachine {
 public:
  /// session: this bridge's non-zero session identifier (random per process start).
  BridgeMachine(const BridgeConfig& c, std::uint32_t session);

  /// A datagram that arrived at now_ns; from_peer is false for any other address or port.
  /// Returns true (and fills *out) for accepted feedback.
  bool onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n, bool from_peer,
                  FeedbackSample* out);

  /// The command frame for the period starting at now_ns; cmd is the newest command handed over
  /// (nullptr: none new since the last call), already accepted by a CommandFilter.
  link::CommandFrame tick(std::int64_t now_ns, const AxisCommand* cmd);

  void requestStop() { stop_requested_ = true; }
  /// True once the disable frame has been produced.
  bool finished() const { return finished_; }

  BridgeState state() const { return state_; }
  const char* reason() const { return reason_; }
  const BridgeCounters& counters() const { return counters_; }
  BridgeCounters& counters() { return counters_; }
  BridgeStatus status(std::int64_t now_ns) const;
  const std::array<double, 3>& output() const { return output_; }
  std::uint32_t session() const { return session_; }

 private:
  void setState(BridgeState s, const char* why);
  /// One period of a ramp: the rates fall at the deceleration (STOPPING while they fall, and in
  /// the frame that reaches zero), ENABLE kept as it was; with disable_at_zero (a category 1 stop)
  /// the zero is held with ENABLE and STOPPING until holdDone(), then ENABLE goes. Returns the
  /// flags.
  std::uint32_t ramp(std::int64_t now_ns, double dt, bool disable_at_zero);
  /// Fresh feedback shows every axis below standstill_velocity.
  bool atRest(std::int64_t now_ns) const;
  /// Whether this period's frame of a hold at zero is the disable frame: after at least
  /// min_held held frames and, with need_rest, the axes at rest or the hold's bound of frames
  /// reached. Otherwise the frame is held (counted).
  bool holdDone(std::int64_t now_ns, int min_held, bool need_rest);
  /// One period of running: the output approaches the command, at the deceleration coming out
  /// of another state (the resume ramp) until it reaches it, at the acceleration bound after.
  void follow(double dt);
  void onPlcStatus(const link::FeedbackFrame& f);

  BridgeConfig cfg_;
  std::uint32_t session_;
  BridgeState state_ = BridgeState::kStarting;
  const char* reason_ = "waiting for the PLC's first feedback";
  BridgeCounters counters_;
  link::Receiver<link::FeedbackFrame> receiver_;
  AxisCommand last_cmd_;
  bool have_cmd_ = false;
  std::int64_t resets_seen_ = 0;
  std::array<double, 3> output_{};  // rates sent last [rad/s]
  bool enabled_ = false;            // the last frame carried ENABLE
  bool ramped_ = false;             // the last ramp() reduced the rates
  bool was_running_ = false;        // the last period was running
  bool resuming_ = false;           // the resume ramp has not reached the command yet
  bool plc_restarted_ = false;      // a new PLC session since the last period
  bool have_feedback_ = false;
  bool feedback_since_tick_ = false;
  std::int64_t last_feedback_ns_ = 0;
  std::array<double, 3> measured_{};  // the axis rates of the latest accepted feedback [rad/s]
  int held_frames_ = 0;               // frames of the current hold at zero sent so far
  int hold_limit_ = 1;                // ceil(standstill_timeout / period), at least 1
  bool held_ = false;                 // holdDone() was called in this period
  std::int64_t last_tick_ns_ = -1;
  bool feedback_fault_ = false;  // latched: feedback lost
  bool plc_fault_ = false;       // latched: the PLC reported FAULT or TIMEOUT
  const char* plc_fault_reason_ = "";
  std::uint32_t plc_status_ = 0, plc_faults_ = 0;
  bool reset_request_ = false;  // send RESET in the next plc_fault frame
  bool reset_sent_ = false;     // RESET went out in frame reset_sequence_: await its answer
  std::uint32_t reset_sequence_ = 0;
  std::uint32_t sequence_ = 0;
  static constexpr int kSentRing = 256;  // send times by sequence, for the echo latency
  std::array<std::int64_t, kSentRing> sent_ns_{};
  bool stop_requested_ = false;
  bool finished_ = false;
};

/// Accepted feedback frames the loop can hand over before the LCM thread must have taken some:
/// 256 periods at one reply a period, 32 at the most the loop reads (kMaxDatagramsPerPeriod).
constexpr std::size_t kFeedbackQueue = 256;

/// Hand-over points between the loop and the other threads.
struct Mailboxes {
  LatestValue<AxisCommand> command;  ///< LCM thread -> loop: the newest command
  SpscQueue<FeedbackSample, kFeedbackQueue> feedback;  ///< loop -> LCM thread: every one, in order
  LatestValue<BridgeStatus> status;  ///< loop -> LCM thread: at start, once a second, on a change
};

/// The real-time loop: absolute deadlines on the period grid; each period it drains the link
/// (every accepted feedback frame into mail.feedback), takes the newest command, sends one frame. A
/// period that starts after its deadline has passed (a miss) is counted and the grid kept: the next
/// deadline is the next grid point in the future, never a burst of catch-up frames. Returns when
/// the machine has finished (after `stop` is set: the stop sequence, then a disable frame). No
/// allocation, locking or logging inside.
void runBridgeLoop(BridgeMachine& machine, Clock& clock, Link& link, Mailboxes& mail,
                   const std::atomic<bool>& stop, std::int64_t period_ns);

}  // namespace odd::link
