// The PLC bridge's logic (DESIGN.md section 9, docs/plc_protocol.md "The bridge's side"): the
// check of LCM commands, the state machine with its stop categories and counters, and the
// real-time loop, behind clock and link interfaces so that tests replace them. No sockets, LCM or
// threads here; src/bridge/plc_bridge.cpp provides the real clock, the UDP link and LCM.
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
  double command_timeout = 0.1;        ///< [s] a command older than this is stale: the ramp
  double feedback_timeout = 0.1;       ///< [s] without valid feedback: fault
  double plc_timeout = 0.02;           ///< [s] sent to the PLC in every frame
  double deceleration = 20.0;          ///< [rad/s^2] of the fastest axis in every ramp
  std::array<double, 3> axis_limit{30.0, 30.0, 6.0};  ///< |rate| limits [rad/s]
  int stop_periods = 10;  ///< zero-velocity frames before the disable frame
  /// [rad/s] every measured axis rate below this (in fresh feedback): the axes are at rest, and
  /// a category 1 stop may disable the drives.
  double standstill_velocity = 0.05;
  /// [s] a category 1 stop disables this long after its first period held at zero even if the
  /// feedback does not show the axes at rest (or there is none): the bound of the hold.
  double standstill_timeout = 0.5;

  /// Throws std::invalid_argument naming the first bad value (NaN fails).
  void validate() const;
};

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
  kOld,        ///< an older sequence, or a superseded publisher session
};
constexpr int kCommandVerdictCount = 7;
const char* toString(CommandVerdict v);

struct CommandCounters {
  std::array<std::int64_t, kCommandVerdictCount> by_verdict{};  ///< [kAccepted]: accepted
  std::int64_t sessions = 0;  ///< publisher sessions seen
  std::int64_t count(CommandVerdict v) const { return by_verdict[static_cast<int>(v)]; }
};

/// Checks LCM commands (LCM thread). A new publisher session (a restarted drive node, whose
/// sequence starts again) restarts the sequence check rather than being locked out.
class CommandFilter {
 public:
  explicit CommandFilter(const Config& c);
  /// The verdict for command c arriving at now_ns (CLOCK_MONOTONIC [ns]). An accepted command
  /// with the reset flag is counted, and every accepted one carries the count in c->resets.
  CommandVerdict check(AxisCommand* c, bool reset, std::int64_t now_ns);
  const CommandCounters& counters() const { return counters_; }

 private:
  Config cfg_;
  plc::SessionTracker<std::int64_t> sessions_;
  CommandCounters counters_;
  std::int64_t resets_ = 0;
};

/// The bridge's states (docs/plc_protocol.md, state table). The values are bridge_status_t's.
enum class State : std::int8_t {
  kStarting = 0,
  kRunning = 1,
  kStale = 2,
  kFault = 3,
  kStopping = 4,
  kPlcFault = 5,
  kDisabled = 6,
};
const char* toString(State s);

struct Counters {
  std::int64_t frames_sent = 0;
  plc::ReceiverCounters feedback;  ///< per receiver rule, PLC sessions, sequence gaps
  std::int64_t feedback_missed_periods = 0;  ///< periods after the first feedback without one
  std::int64_t feedback_late = 0;  ///< accepted with the echoed frame sent over a period before
  std::int64_t stale_periods = 0;  ///< periods in the stale state
  std::int64_t deadline_misses = 0;
  std::int64_t receive_capped_periods = 0;  ///< periods that read kMaxDatagramsPerPeriod
};

/// Datagrams the loop reads at most per period (the PLC sends one; duplicates and strays a few).
constexpr int kMaxDatagramsPerPeriod = 8;

/// A snapshot for the status publisher.
struct Status {
  std::int64_t time_ns = 0;  ///< CLOCK_MONOTONIC [ns]
  State state = State::kStarting;
  const char* reason = "";
  Counters counters;
  std::uint32_t plc_session = 0;  ///< the PLC's current session (0: none yet)
  std::uint32_t plc_status = 0;   ///< the latest accepted feedback's status bits
  std::uint32_t plc_faults = 0;   ///< and its fault bits
  Percentiles lateness_total{}, lateness_second{};  ///< [us]
};

/// Accepted feedback for the LCM side.
struct FeedbackSample {
  std::int64_t received_ns = 0;  ///< CLOCK_MONOTONIC (the kernel's receive time) [ns]
  double latency_ms = -1.0;      ///< command sent -> echoed [ms], -1 if unknown
  plc::FeedbackFrame frame;
};

/// The state machine: decides each period's command frame from the latest command and the
/// feedback seen; owns the counters. Allocation-free after construction.
class Core {
 public:
  /// session: this bridge's non-zero session identifier (random per process start).
  Core(const Config& c, std::uint32_t session);

  /// A datagram that arrived at now_ns; from_peer is false for any other address or port.
  /// Returns true (and fills *out) for accepted feedback.
  bool onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n, bool from_peer,
                  FeedbackSample* out);

  /// The command frame for the period starting at now_ns; cmd is the newest command handed over
  /// (nullptr: none new since the last call), already accepted by a CommandFilter.
  plc::CommandFrame tick(std::int64_t now_ns, const AxisCommand* cmd);

  void requestStop() { stop_requested_ = true; }
  /// True once the disable frame has been produced.
  bool finished() const { return finished_; }

  State state() const { return state_; }
  const char* reason() const { return reason_; }
  const Counters& counters() const { return counters_; }
  Counters& counters() { return counters_; }
  Status status(std::int64_t now_ns) const;
  const std::array<double, 3>& output() const { return output_; }
  std::uint32_t session() const { return session_; }

 private:
  void setState(State s, const char* why);
  /// One period of a ramp: sets STOPPING while the rates fall, keeps ENABLE as it was, and with
  /// disable_at_zero (a category 1 stop) clears it once they are zero and holdDone() says so;
  /// STOPPING stays set while the zero is held enabled. Returns the flags.
  std::uint32_t ramp(std::int64_t now_ns, double dt, bool disable_at_zero);
  /// Fresh feedback shows every axis below standstill_velocity.
  bool atRest(std::int64_t now_ns) const;
  /// The end of a category 1 stop, called each period its rates are zero: the drives may be
  /// disabled once the axes are at rest, or standstill_timeout after the first such period
  /// (with feedback lost, the time alone decides).
  bool holdDone(std::int64_t now_ns);
  /// One period of running: the command, or, coming out of any other state, the resume ramp
  /// (the command scaled by one factor rising at the deceleration from where the axes were).
  void resume(double dt);
  void onPlcStatus(const plc::FeedbackFrame& f);

  Config cfg_;
  std::uint32_t session_;
  State state_ = State::kStarting;
  const char* reason_ = "waiting for the PLC's first feedback";
  Counters counters_;
  plc::Receiver<plc::FeedbackFrame> receiver_;
  AxisCommand last_cmd_;
  bool have_cmd_ = false;
  std::int64_t resets_seen_ = 0;
  std::array<double, 3> output_{};  // rates sent last [rad/s]
  bool enabled_ = false;            // the last frame carried ENABLE
  bool ramped_ = false;             // the last ramp() reduced the rates
  bool was_running_ = false;        // the last period was running
  double resume_scale_ = 1.0;       // of the resume ramp (1: following the command)
  bool plc_restarted_ = false;      // a new PLC session since the last period
  bool have_feedback_ = false;
  bool feedback_since_tick_ = false;
  std::int64_t last_feedback_ns_ = 0;
  std::array<double, 3> measured_{};  // the axis rates of the latest accepted feedback [rad/s]
  std::int64_t hold_since_ns_ = -1;   // a category 1 stop's hold at zero began (-1: none)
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
  /// One waiting datagram into buf: returns false when none is waiting. *n gets its size (0 for
  /// an empty datagram), *from_peer whether it came from the configured PLC address and port,
  /// *arrival_ns when it arrived (CLOCK_MONOTONIC [ns]; the kernel's receive time where
  /// available).
  virtual bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* n, bool* from_peer,
                       std::int64_t* arrival_ns) = 0;
};

/// Hand-over points between the loop and the other threads.
struct Mailboxes {
  LatestValue<AxisCommand> command;      ///< LCM thread -> loop
  LatestValue<FeedbackSample> feedback;  ///< loop -> LCM thread
  LatestValue<Status> status;            ///< loop -> LCM thread, once a second and on a state change
};

/// The real-time loop: absolute deadlines on the period grid; each period it drains the link,
/// takes the newest command, sends one frame. A period that starts after its deadline has
/// passed (a miss) is counted and the grid kept: the next deadline is the next grid point in the
/// future, never a burst of catch-up frames. Returns when the core has finished (after `stop`
/// is set: the stop sequence, then a disable frame). No allocation, locking or logging inside.
void runLoop(Core& core, Clock& clock, Link& link, Mailboxes& mail, const std::atomic<bool>& stop,
             std::int64_t period_ns);

}  // namespace odd::bridge
