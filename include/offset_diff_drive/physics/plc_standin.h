// The PLC and its robot, simulated (physics_node, docs/physics.md): the PLC's end of the protocol
// (odd::link::PlcSide: the same codec, receiver rules, counters, TIMEOUT and FAULT latches) in
// front of the ODE robot, whose axes the drives' PI loops (odd::AxisLoops, their proportional
// term solved within each physics step) turn as the PLC commands. Feedback frames carry the
// simulated encoders. No sockets and no clock here: the caller passes CLOCK_MONOTONIC times and
// owns the pacing (StepPacer).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "offset_diff_drive/axis_loops.h"
#include "offset_diff_drive/link/plc_side.h"
#include "offset_diff_drive/link/reply_faults.h"
#include "offset_diff_drive/physics/ode_robot.h"

namespace odd::physics {

/// The drive fault bit a PLC stand-in raises when its model faults (an exploding state).
constexpr std::uint32_t kFaultPhysicsModel = 1u << 31;

struct StandinSettings {
  double deceleration = 20.0;  ///< [rad/s^2] of the PLC's own stop on TIMEOUT (> 0)
  bool caster_encoder = true;  ///< the caster angle in the feedback with CASTER_VALID
  /// Fault injection on the replies (the drills), plc_emulator's: of its settings the fraction
  /// not sent and the fraction sent with one bit flipped (the receiver counts it bad_crc),
  /// drawn from its seed. The rest would delay or multiply a reply, which the stand-in, answering
  /// each command at once with one frame, does not do.
  link::ReplyFaults faults;
  /// config::Error naming the field: deceleration not finite and > 0, a fraction outside [0, 1],
  /// a fault other than the two fractions.
  void validate() const;
};

/// A force on a body for a while (apply_force): at the body's centre of mass plus `offset`
/// (world-aligned [m]), `force` in the world frame [N], for `duration` [s] of simulated time.
struct TimedForce {
  Body body = Body::kChassis;
  Vec3 offset = Vec3::Zero(), force = Vec3::Zero();
  double duration = 0;  ///< [s] (> 0)
  double until = 0;     ///< [s] of simulated time; set by PlcStandin::applyForce
};

class PlcStandin {
 public:
  /// The end of the PLC's own stop: every axis below kStandstill [rad/s] for kStandstillTime [s].
  static constexpr double kStandstill = 0.01;
  static constexpr double kStandstillTime = 0.1;

  /// The robot at rest in `start`, the PLC just powered up with session `session` (non-zero).
  /// Throws config::Error naming a bad parameter, physics setting or standin setting.
  PlcStandin(const RobotParams& p, const PhysicsSettings& s, const StandinSettings& st,
             const Configuration& start, std::uint32_t session);

  /// A datagram from the bridge that arrived at arrival_ns (CLOCK_MONOTONIC [ns]); from_peer:
  /// it came from the configured bridge (or none is configured). An accepted command is answered
  /// at once: the reply is written to `reply` and its size returned (kFeedbackSize); 0 when
  /// there is nothing to send (a rejected datagram, or a reply the fault injection drops).
  std::size_t onDatagram(std::int64_t arrival_ns, const std::uint8_t* data, std::size_t n,
                         bool from_peer, std::uint8_t* reply);

  /// One PLC cycle at now_ns: the PLC's latches and ramps, the drives' loops and one physics
  /// step of PhysicsSettings::step. Paused, only the PLC runs (its timeout keeps counting).
  void step(std::int64_t now_ns);

  void setPaused(bool paused) { paused_ = paused; }
  bool paused() const { return paused_; }
  /// Throws config::Error for a non-finite force or offset or a duration not > 0.
  void applyForce(const TimedForce& f);
  /// The robot at rest in c; the wheel encoders continue where they were (absolute encoders do
  /// not jump), the platform's reads the new angle. Clears a model fault's cause (the PLC's
  /// FAULT stays latched until the bridge's RESET, as on the robot).
  void resetPose(const Configuration& c);
  void addPatch(const FrictionPatch& f) { robot_.addPatch(f); }

  const OdeRobot& robot() const { return robot_; }
  const link::PlcSide& plc() const { return plc_; }
  const Vector3& torque() const { return torque_; }  ///< of the drives in the last step [N m]
  /// The encoders: left, right wheel [rad], platform phi [rad].
  std::array<double, 3> encoders() const;
  std::uint64_t cycles() const { return cycles_; }
  /// Replies sent (corrupted ones included), withheld by the injection, sent with a flipped bit.
  std::uint64_t replies() const { return link_.replies() - link_.dropped(); }
  std::uint64_t dropped() const { return link_.dropped(); }
  std::uint64_t corrupted() const { return link_.corrupted(); }

 private:
  /// The drives' servos that follow the PLC's target; unpowered ones (limit 0) where the PLC
  /// has them off.
  AxisServos drives(const std::array<double, 3>& target);

  RobotParams p_;
  StandinSettings st_;
  OdeRobot robot_;
  link::PlcSide plc_;
  AxisLoops loops_;
  Vector3 torque_ = Vector3::Zero();
  bool stopped_ = false;  // the PLC's own stop on TIMEOUT is done: drives off
  double standstill_ = 0;  // [s] the axes have stood still in it
  std::array<double, 2> wheel_offset_{};  // [rad] keeping the wheel encoders through a reset
  std::vector<TimedForce> forces_;
  bool paused_ = false;
  link::FaultyReplies link_;
  std::uint64_t cycles_ = 0;
};

/// Absolute deadlines every period from a start: how many steps are due at a time, how late the
/// first one is; when the caller falls more than max_lag behind, the steps beyond are skipped
/// (counted) rather than run in a burst, so that simulated time falls behind the wall clock
/// (the real-time factor says so) instead of racing to catch up.
class StepPacer {
 public:
  /// period_ns > 0, max_lag_ns >= period_ns (else std::invalid_argument).
  StepPacer(std::int64_t start_ns, std::int64_t period_ns, std::int64_t max_lag_ns);
  std::int64_t deadline() const { return deadline_; }  ///< of the next step [ns]
  /// The steps due at now_ns (0 when it is early); *lateness_ns gets now - the first's deadline.
  /// The deadline moves past them.
  int due(std::int64_t now_ns, std::int64_t* lateness_ns);
  std::int64_t skipped() const { return skipped_; }  ///< steps given up
  std::int64_t overruns() const { return overruns_; }  ///< calls with more than one step due

 private:
  std::int64_t deadline_, period_, max_lag_;
  std::int64_t skipped_ = 0, overruns_ = 0;
};

}  // namespace odd::physics
