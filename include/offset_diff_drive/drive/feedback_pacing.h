// When drive_node steps without the PLC's feedback (docs/ros.md, drive_node's period): each
// feedback frame paces one period; where none came for 1.5 periods (the bridge or the PLC is
// absent, or a reply was lost) the node steps by itself, once a period. Its LCM thread sleeps
// until such a step can be due, not for one period: feedback comes every period, late about as
// often as early, and a fixed one-period wait woke the thread in vain before almost every
// second frame.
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

}  // namespace odd::drive
