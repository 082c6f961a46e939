#include "offset_diff_drive/compensation.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "offset_diff_drive/params.h"
#include "offset_diff_drive/regions.h"

namespace odd {

GammaGoal gammaGoal(double d1, double omega, double c) {
  if (!(c > 0.0) || !std::isfinite(c) || !std::isfinite(omega) || !(d1 > 0.0)) {
    throw std::invalid_argument("gammaGoal: needs finite omega, c > 0 and d1 > 0");
  }
  const double ratio = d1 * omega / c;
  if (ratio > 1.0) return {kPi / 2.0, true};
  if (ratio < -1.0) return {-kPi / 2.0, true};
  return {wrapAngle(kPi - std::asin(ratio)), false};
}

double gammaForCurvature(double d1, double kappa, Drive drive) {
  const double pull = gammaGoal(d1, kappa, 1.0).value;
  return drive == Drive::kPull ? pull : wrapAngle(kPi - pull);
}

CompensationRegion::CompensationRegion(std::vector<CompensationBand> bands)
    : bands_(std::move(bands)) {
  if (bands_.empty()) throw config::Error("compensation region: needs at least one band");
  for (size_t i = 0; i < bands_.size(); ++i) {
    const CompensationBand& b = bands_[i];
    std::ostringstream where;
    where << "compensation region band " << i << ": ";
    if (!(b.speed_min >= 0.0 && b.speed_min < b.speed_max)) {
      where << "needs 0 <= speed_min < speed_max, got " << b.speed_min << ", " << b.speed_max;
      throw config::Error(where.str());
    }
    if (!(b.offset_min >= -kPi && b.offset_min <= b.offset_max && b.offset_max <= kPi)) {
      where << "needs -pi <= offset_min <= offset_max <= pi, got " << b.offset_min << ", "
            << b.offset_max;
      throw config::Error(where.str());
    }
  }
}

bool CompensationRegion::contains(double gamma, double c, double widen) const {
  const double offset = wrapAngle(gamma - kPi);
  for (const CompensationBand& b : bands_) {
    if (c >= b.speed_min && c < b.speed_max && offset >= b.offset_min - widen &&
        offset <= b.offset_max + widen) {
      return true;
    }
  }
  return false;
}

void CompensationSettings::validate() const {
  if (!(gain >= 0.0 && std::isfinite(gain))) {
    throw config::Error("compensation gain must be finite and >= 0, got " + std::to_string(gain));
  }
  if (!(min_speed >= 0.0 && std::isfinite(min_speed))) {
    throw config::Error("compensation min_speed must be finite and >= 0, got " +
                        std::to_string(min_speed));
  }
  if (!(hysteresis >= 0.0 && hysteresis <= kPi / 2.0)) {
    throw config::Error("compensation hysteresis must be in [0, 90] deg, got " +
                        std::to_string(rad2deg(hysteresis)) + " deg");
  }
}

const char* toString(CompensationStatus s) {
  switch (s) {
    case CompensationStatus::kApplied:
      return "applied";
    case CompensationStatus::kTurnTooTight:
      return "turn_too_tight";
    case CompensationStatus::kDisabled:
      return "disabled";
    case CompensationStatus::kStopped:
      return "stopped";
    case CompensationStatus::kOutsideRegion:
      return "outside_region";
  }
  return "unknown";
}

Compensated compensate(const CompensationSettings& s, double d1, double theta_c, const Vec2& v_in,
                       double omega, bool was_applied) {
  if (!v_in.allFinite() || !std::isfinite(theta_c) || !std::isfinite(omega)) {
    throw std::invalid_argument("compensate: non-finite input");
  }
  const double c = v_in.norm();
  const std::optional<double> gamma =
      velocityAngle(theta_c, v_in, std::max(s.min_speed, kMinSpeed));
  if (!gamma) return {v_in, 0.0, kPi, 0.0, 0.0, CompensationStatus::kStopped};

  const GammaGoal goal = gammaGoal(d1, omega, c);
  const double err = wrapAngle(*gamma - goal.value);
  Compensated out{v_in, *gamma, goal.value, err, *gamma, CompensationStatus::kDisabled};
  if (!s.enabled) return out;
  if (!s.region.contains(*gamma, c, was_applied ? s.hysteresis : 0.0)) {
    out.status = CompensationStatus::kOutsideRegion;
    return out;
  }
  out.v = rotate(v_in, -s.gain * err);  // eq. 25
  out.gamma_out = wrapAngle(*gamma - s.gain * err);
  out.status = goal.saturated ? CompensationStatus::kTurnTooTight : CompensationStatus::kApplied;
  return out;
}

}  // namespace odd
