// Odometry from the PLC's measured axes (REP-105 odom -> base_link): the chassis heading by
// eq. 10 and the exact arc per period (stepAxes), the platform heading theta_p = theta_c + phi
// from the measured platform joint, and the caster angle measured or, without an encoder,
// integrated from its constraint equation. The pose is the exact arc of every interval; the
// twist is the mean over the last `velocity_window` intervals on the PLC's own clock (one
// interval's position difference carries every quantisation of the encoders and the clock).
// Open loop, the pose follows the commanded axis rates instead (diff_drive's open_loop).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "offset_diff_drive/kinematics.h"

namespace odd::drive {

struct OdometrySettings {
  /// |axis rate| [rad/s] above which a sample is an encoder spike (left, right, platform).
  Vector3 spike_rate{90.0, 90.0, 18.0};
  /// After this many spikes in a row the encoders are taken as they are (a re-baseline that
  /// does not move the pose) instead of rejecting them for ever.
  int rebaseline_after = 5;
  double initial_beta = -kPi / 2.0;  ///< [rad] the caster's assumed angle before any measurement
  /// Intervals the twist is the mean of (diff_drive's velocity_rolling_window_size): N intervals
  /// of the feedback period T delay it by about N T / 2 (10 at 4 ms: 20 ms).
  int velocity_window = 10;
  /// Calibration of the odometry alone (diff_drive's names): the wheel radius R and the wheel
  /// separation d2 the odometry uses are the parameter set's times these.
  double wheel_radius_multiplier = 1.0, wheel_separation_multiplier = 1.0;
  /// The pose from the commanded axis rates rather than the encoders (diff_drive's open_loop).
  bool open_loop = false;
  void validate() const;  ///< config::Error naming the field
};

enum class SampleResult { kBaseline, kAccepted, kNonFinite, kSpike, kNotNewer, kRebaselined };

struct OdometryCounters {
  std::int64_t accepted = 0, non_finite = 0, spikes = 0, not_newer = 0, rebaselines = 0;
};

class Odometry {
 public:
  Odometry(const RobotParams& p, const OdometrySettings& s);

  /// One feedback sample: PLC time t [s] (its own clock, so that the interval is the one the
  /// encoders measured), session (a new one re-baselines), the axis positions alpha_L, alpha_R,
  /// phi [rad] and the caster angle when the PLC measures it.
  SampleResult update(double t, std::uint32_t session, const Vector3& axes,
                      std::optional<double> caster);

  /// Open loop: the axes turned at `rates` [rad/s] (the command held by the PLC) from the last
  /// call until t [s] (the drive's clock); the pose and the twist follow them, not the encoders,
  /// whose samples (update) then only give the measured axis rates and the caster.
  void integrateCommand(double t, const Vector3& rates);
  bool openLoop() const { return s_.open_loop; }

  /// Puts the pose at (x, y, theta_p) [m, m, rad] in odom; the next samples continue from it
  /// without a jump (the encoders' reference is kept). reset() is set(0, 0, 0).
  void set(double x, double y, double theta_p);
  void reset() { set(0.0, 0.0, 0.0); }

  bool started() const { return started_; }
  /// All eight coordinates: pose in odom, the axes as measured, the caster.
  const Configuration& configuration() const { return q_; }
  double thetaP() const { return q_.q[kThetaP]; }
  double thetaC() const { return q_.thetaC(); }
  /// Velocity of p in odom [m/s] and theta_p_dot [rad/s]: the mean over the window.
  const Vec2& velocity() const { return v_; }
  double platformRate() const { return wp_; }
  /// The twist in base_link: (linear.x, linear.y, angular.z) [m/s, m/s, rad/s], the mean over
  /// the window of each interval's (its displacement turned into base_link at its mid-heading).
  const Vector3& twistBase() const { return twist_; }
  const Vector3& axisRates() const { return rates_; }  ///< measured over the last interval
  bool casterMeasured() const { return caster_measured_; }
  const OdometryCounters& counters() const { return counters_; }

 private:
  void baseline(double t, std::uint32_t session, const Vector3& axes,
                std::optional<double> caster);
  /// Moves the pose by the exact arc of `rates` held for dt and adds the interval to the window.
  void advance(const Vector3& rates, double dt);

  struct Interval {
    double dt = 0;          // [s]
    Vec2 d_odom{0, 0};      // displacement of p in odom [m]
    Vec2 d_base{0, 0};      // the same in base_link at the interval's mid-heading [m]
    double d_theta = 0;     // of the platform [rad]
  };

  RobotParams p_;  // with the calibration multipliers applied
  OdometrySettings s_;
  Configuration q_;
  bool started_ = false;
  double t_ = 0.0;
  std::uint32_t session_ = 0;
  Vector3 axes_ = Vector3::Zero();  // the last accepted encoder readings [rad]
  Vec2 v_ = Vec2::Zero();
  double wp_ = 0.0;
  Vector3 rates_ = Vector3::Zero();
  bool caster_measured_ = false;
  int spikes_in_row_ = 0;
  OdometryCounters counters_;
  std::vector<Interval> window_;  // a ring of velocity_window intervals
  std::size_t next_ = 0, filled_ = 0;
  Vector3 twist_ = Vector3::Zero();
  double command_t_ = 0.0;
  bool have_command_t_ = false;
};

}  // namespace odd::drive
