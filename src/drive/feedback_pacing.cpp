#include "offset_diff_drive/drive/feedback_pacing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd::drive {

namespace {
// Feedback is missing once 1.5 periods passed without it: its jitter on a loaded machine stays
// under half a period, and a lost frame costs one self-paced step half a period late.
constexpr double kMissingAfter = 1.5;
}  // namespace

FeedbackPacing::FeedbackPacing(double period) : period_(period) {
  if (!(period > 0) || !std::isfinite(period)) {
    throw std::invalid_argument("FeedbackPacing: the period must be positive and finite");
  }
}

double FeedbackPacing::nextDue(double last_feedback, double last_step) const {
  return std::max(last_feedback + kMissingAfter * period_, last_step + period_);
}

bool FeedbackPacing::due(double t, double last_feedback, double last_step) const {
  return t - last_feedback > kMissingAfter * period_ && t - last_step >= period_;
}

int FeedbackPacing::waitMs(double t, double last_feedback, double last_step) const {
  // (less a nanosecond: t + 4 ms - t is 4.0000000000000036 ms in doubles, not a reason to wait 5)
  const double ms = std::ceil((nextDue(last_feedback, last_step) - t) * 1e3 - 1e-6);
  return ms < 1 ? 1 : ms > 1e6 ? 1000000 : static_cast<int>(ms);
}

}  // namespace odd::drive
