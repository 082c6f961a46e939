// Time parameterisation of a path length under speed and acceleration limits: constant ones
// (a trapezoid), or limits that vary along the path and with the speed (the dynamics').
#pragma once

#include <functional>
#include <vector>

namespace odd {

/// Arc length along a path as a function of time, from a given speed to rest at the end.
class SpeedProfile {
 public:
  virtual ~SpeedProfile() = default;
  virtual double duration() const = 0;   ///< [s]
  virtual double length() const = 0;     ///< [m]
  virtual double s(double t) const = 0;  ///< arc length at time t [m], clamped to [0, length]
  virtual double v(double t) const = 0;  ///< speed [m/s] (0 before 0 and after the end)
  /// False when the profile had to break its limits: it could not stop (or slow to a limit) in
  /// time from its initial speed.
  virtual bool withinLimits() const = 0;
};

/// Trapezoidal speed profile along a path of given length: from speed v0 to a peak (at most
/// v_max) at a_max, cruise, and decelerate at a_max to rest at the end. If the path is too short
/// to stop from v0 within a_max, it decelerates harder and `withinLimits()` is false.
class TrapezoidalProfile : public SpeedProfile {
 public:
  TrapezoidalProfile() = default;
  /// length [m] >= 0, v0 [m/s] >= 0, v_max [m/s] > 0, a_max [m/s^2] > 0; else
  /// std::invalid_argument (NaN included).
  TrapezoidalProfile(double length, double v0, double v_max, double a_max);

  double duration() const override { return t1_ + t2_ + t3_; }
  double length() const override { return length_; }
  double peakSpeed() const { return v_peak_; }  ///< [m/s]
  bool withinLimits() const override { return within_limits_; }

  double s(double t) const override;
  double v(double t) const override;
  double a(double t) const;  ///< tangential acceleration [m/s^2]

 private:
  double length_ = 0, v0_ = 0, v_peak_ = 0;
  double a1_ = 0;  // signed acceleration of the first phase
  double a3_ = 0;  // deceleration of the last phase (> 0)
  double t1_ = 0, t2_ = 0, t3_ = 0;
  bool within_limits_ = true;
};

/// A speed profile under limits that vary along the path and with the speed: the largest speed
/// at each sample (every ds at most) that a forward pass from v0 at the allowed acceleration and
/// a backward pass from rest at the end at the allowed deceleration both reach, and each point's
/// speed limit; v^2 is piecewise linear in s between the samples (constant accelerations: the
/// sample's, then a cruise no faster than the larger of the ends' limits, then the next sample's
/// deceleration), so
/// that constant limits give TrapezoidalProfile's motion exactly. The accelerations are taken at
/// the start of each step (at its end for the deceleration): limits varying within a step of ds
/// are met to first order in ds.
class BoundedProfile : public SpeedProfile {
 public:
  /// The speed limit [m/s] at arc length s [m].
  using SpeedAt = std::function<double(double s)>;
  /// The tangential acceleration and deceleration [m/s^2] allowed at arc length s [m] moving at
  /// speed v [m/s].
  struct Accelerations {
    double accel;
    double decel;
  };
  using AccelerationsAt = std::function<Accelerations(double s, double v)>;

  /// length [m] >= 0, v0 [m/s] >= 0, ds [m] > 0, all finite; else std::invalid_argument, as for
  /// a limit that is not positive and finite. From v0 above a point's limit, or too fast to
  /// stop, it brakes harder than allowed and withinLimits() is false.
  BoundedProfile(double length, double v0, double ds, const SpeedAt& v_max,
                 const AccelerationsAt& accelerations);

  double duration() const override { return t_.back(); }
  double length() const override { return s_.back(); }
  bool withinLimits() const override { return within_limits_; }
  double s(double t) const override;
  double v(double t) const override;
  /// The speed at each sample [m/s] and their arc lengths [m].
  const std::vector<double>& sampleSpeeds() const { return v_; }
  const std::vector<double>& sampleLengths() const { return s_; }

 private:
  // One step between samples: accelerate at a, cruise at top, decelerate at d.
  struct Step {
    double a, d, top;
    double t1, t2, t3;  // [s] the phases' durations
    double x1, x2;      // [m] the first two phases' lengths
  };
  double at(size_t i, double tau, bool speed) const;  // s or v at tau into step i

  std::vector<double> s_, v_, t_;  // the samples: arc length, speed, time
  std::vector<Step> steps_;
  bool within_limits_ = true;
};

}  // namespace odd
