// When drive_node steps without the PLC's feedback (docs/ros.md, drive_node's period): each
// feedback frame paces one period; where none came for 1.5 periods (the bridge or the PLC is
// absent, or a reply was lost) the node steps by itself, once a period. Its LCM thread sleeps
// until such a step can be due, not for one period: feedback comes every period, late about as
// often as early, and a fixed one-period wait woke the thread in vain before almost every
// second frame.
//
// Its outputs (odometry, tf, joint_states, chassis_state) go out from the same thread at
// publish_rate (OutputPacing), as diff_drive_controller publishes from its update(): a timer of
// their own woke two more threads 50 times a second.
#pragma once

namespace odd::drive {

class FeedbackPacing {
 public:
  /// period [s] > 0; std::invalid_argument otherwise.
  explicit FeedbackPacing(double period);

  /// Whether a step without feedback is due at t [s], the last feedback frame having come at
  /// last_feedback and the last step (by feedback, cmd_vel or itself) at last_step.
  bool due(double t, double last_feedback, double last_step) const;

  /// [ms] for the LCM thread to wait at t for a frame: until a step without feedback can first
  /// be due, rounded up (a wait ends no earlier than asked), at least 1 and at most 1.5
  /// periods (so that the thread sees a stop request within them).
  int waitMs(double t, double last_feedback, double last_step) const;

 private:
  double nextDue(double last_feedback, double last_step) const;
  double period_;
};

/// A rate kept by counting the periods the thread steps: due at every period that completes
/// another 1/rate of them (rate x period per period, carried over), so that each interval is a
/// whole number of periods (at 50 Hz of 4 ms, every fifth; at 30 Hz, 8 or 9), the mean rate is
/// the rate, feedback's jitter moves no output to another period, and a stall of the thread
/// makes no burst after it. At a rate of one output a period or more, every period.
class OutputPacing {
 public:
  /// rate [Hz] and period [s] positive and finite; std::invalid_argument otherwise.
  OutputPacing(double rate, double period);
  void setRate(double rate);  ///< from the next period on
  /// One period stepped: whether the outputs are due with it. The first one is.
  bool due();

 private:
  double period_, share_ = 0;  // [-] of an output a period: rate x period
  double owed_ = 0;            // [-] outputs due, carried over
};

}  // namespace odd::drive
