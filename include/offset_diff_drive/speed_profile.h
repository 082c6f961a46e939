// Time parameterisation of a path length under speed and acceleration limits.
#pragma once

namespace odd {

/// Trapezoidal speed profile along a path of given length: from speed v0 to a peak (at most
/// v_max) at a_max, cruise, and decelerate at a_max to rest at the end. If the path is too short
/// to stop from v0 within a_max, it decelerates harder and `withinLimits()` is false.
class TrapezoidalProfile {
 public:
  TrapezoidalProfile() = default;
  /// length [m] >= 0, v0 [m/s] >= 0, v_max [m/s] > 0, a_max [m/s^2] > 0; else
  /// std::invalid_argument (NaN included).
  TrapezoidalProfile(double length, double v0, double v_max, double a_max);

  double duration() const { return t1_ + t2_ + t3_; }  ///< [s]
  double length() const { return length_; }            ///< [m]
  double peakSpeed() const { return v_peak_; }         ///< [m/s]
  bool withinLimits() const { return within_limits_; }

  double s(double t) const;  ///< arc length at time t [m], clamped to [0, length]
  double v(double t) const;  ///< speed [m/s] (0 before 0 and after the end)
  double a(double t) const;  ///< tangential acceleration [m/s^2]

 private:
  double length_ = 0, v0_ = 0, v_peak_ = 0;
  double a1_ = 0;  // signed acceleration of the first phase
  double a3_ = 0;  // deceleration of the last phase (> 0)
  double t1_ = 0, t2_ = 0, t3_ = 0;
  bool within_limits_ = true;
};

}  // namespace odd
