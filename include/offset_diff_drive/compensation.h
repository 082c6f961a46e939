// Compensation of the pull-region drift (paper section 4.2, eqs. 22-25).
#pragma once

#include <limits>
#include <vector>

#include "offset_diff_drive/angles.h"

namespace odd {

/// Eq. 22 and whether it had to saturate.
struct GammaGoal {
  double value;    ///< gamma_goal [rad], in (-pi, pi]
  bool saturated;  ///< |d1 omega / c| > 1: no pull solution; value is neutral steering
};

/// Eq. 22: gamma_goal = pi - asin(d1 omega / c) for a path turning at omega [rad/s] (CCW
/// positive) at speed c [m/s] > 0. A turn tighter than d1 (|d1 omega / c| > 1) has no pull
/// solution; the goal then saturates at neutral steering (pi/2 for omega > 0, -pi/2 for
/// omega < 0) and `saturated` says so. Throws std::invalid_argument for c <= 0 or non-finite input.
GammaGoal gammaGoal(double d1, double omega, double c);

/// The way the robot drives: wheels behind the platform axis (push, stable) or ahead of it
/// (pull, the paper's case).
enum class Drive { kPull, kPush };

/// "pull" or "push", as the parameters spell it.
inline const char* toString(Drive drive) {
  return drive == Drive::kPull ? "pull" : "push";
}

/// The direction of pure pull (theta_c + pi) or pure push (theta_c) motion [rad] for the chassis
/// heading theta_c [rad] (not wrapped).
inline double driveHeading(double theta_c, Drive drive) {
  return theta_c + (drive == Drive::kPull ? kPi : 0.0);
}

/// Eq. 22 by the path's curvature kappa [1/m] (omega = c kappa): the angle of the velocity from
/// the chassis axis at which the chassis turns with the path, pi - asin(d1 kappa) pulling and its
/// mirror asin(d1 kappa) pushing; saturated at neutral steering for |d1 kappa| > 1.
double gammaForCurvature(double d1, double kappa, Drive drive = Drive::kPull);

/// One band of the compensation region: velocity directions whose offset from pure pull,
/// wrap(gamma - pi), lies in [offset_min, offset_max] [rad], for speeds in [speed_min, speed_max)
/// [m/s]. The pull region is offsets in (-pi/2, pi/2); a band may reach into the push region.
struct CompensationBand {
  double speed_min = 0.0;
  double speed_max = std::numeric_limits<double>::infinity();
  double offset_min = -kPi / 2.0;
  double offset_max = kPi / 2.0;
};

/// The user-set set of velocity directions (relative to the chassis) where compensation applies;
/// it may depend on speed. A union of bands.
class CompensationRegion {
 public:
  /// The whole pull region at every speed.
  CompensationRegion() : bands_{CompensationBand{}} {}

  /// Throws config::Error for an empty list, speed_min < 0, speed_min >= speed_max, offsets outside
  /// [-pi, pi] or offset_min > offset_max (NaN fails every check).
  explicit CompensationRegion(std::vector<CompensationBand> bands);

  /// gamma [rad] of the input velocity relative to the chassis, c its speed [m/s]; `widen`
  /// [rad] >= 0 moves every band's offset edges outwards by that much (the hysteresis).
  bool contains(double gamma, double c, double widen = 0.0) const;

  const std::vector<CompensationBand>& bands() const { return bands_; }

 private:
  std::vector<CompensationBand> bands_;
};

struct CompensationSettings {
  bool enabled = false;
  double gain = 2.0;        ///< k of eq. 25: 0 none, 1 stops the drift, 2 mirrors (eqs. 23/24)
  double min_speed = 1e-6;  ///< [m/s] below this the input passes unchanged (gamma undefined)
  CompensationRegion region;
  /// [rad] Once applied, the correction stays on while the input lies within this much outside
  /// a band's edges, so that an error growing past the edge does not switch it off exactly when
  /// it is needed most; entering still needs the band itself. 0: the bands' edges alone.
  double hysteresis = 0.0;

  /// Throws config::Error for a non-finite or negative gain or min_speed, or a hysteresis outside
  /// [0, pi/2].
  void validate() const;
};

enum class CompensationStatus {
  kApplied,        ///< eq. 25 applied
  kTurnTooTight,   ///< applied, with gamma_goal saturated at neutral steering
  kDisabled,       ///< compensation off
  kStopped,        ///< input speed below min_speed: passed unchanged
  kOutsideRegion,  ///< input direction outside the compensation region: passed unchanged
};

const char* toString(CompensationStatus s);

/// True when eq. 25 was applied (with or without a saturated goal).
inline bool isApplied(CompensationStatus s) {
  return s == CompensationStatus::kApplied || s == CompensationStatus::kTurnTooTight;
}

struct Compensated {
  Vec2 v;             ///< corrected velocity of p, world frame [m/s]
  double gamma_in;    ///< gamma of the input [rad] (0 when stopped)
  double gamma_goal;  ///< [rad] (pi when stopped)
  double gamma_err;   ///< wrap(gamma_in - gamma_goal) [rad] (0 when stopped)
  double gamma_out;   ///< gamma of the corrected velocity v [rad] (0 when stopped)
  CompensationStatus status;
  bool applied() const { return isApplied(status); }
};

/// Eq. 25: v_corrected = Rot(-k gamma_err) v_in when the input's direction lies in the
/// compensation region (widened by the hysteresis when `was_applied`, the last period's
/// applied()); otherwise v_in unchanged. theta_c [rad] chassis heading, v_in [m/s] world frame,
/// omega [rad/s] the path's turn rate. Non-finite input throws std::invalid_argument.
Compensated compensate(const CompensationSettings& s, double d1, double theta_c, const Vec2& v_in,
                       double omega, bool was_applied = false);

}  // namespace odd
