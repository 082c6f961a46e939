#include "offset_diff_drive/drive/feedback_pacing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace odd::drive {

namespace {
// Feedback is missing once 1.5 periods passed without it: a frame early and the next one late
// stay under half a period together (a quarter each) on a loaded machine, and a lost frame
// costs one self-paced step half a period late.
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
  return t >= nextDue(last_feedback, last_step);
}

int FeedbackPacing::waitMs(double t, double last_feedback, double last_step) const {
  // Less a microsecond before rounding up: t + 4 ms - t is 4.0000000000000036 ms in doubles,
  // and on a clock of seconds since boot the error grows with the uptime (8 ns after six years),
  // not a reason to wait 5. A wait that ends a microsecond short is followed by one of 1 ms;
  // select's waits end later than asked, not earlier.
  const double ms = std::ceil((nextDue(last_feedback, last_step) - t) * 1e3 - 1e-3);
  // At most the 1.5 periods after a frame (the node reads t after the last step and frame).
  const double longest = std::ceil(kMissingAfter * period_ * 1e3);
  return static_cast<int>(std::clamp(ms, 1.0, std::max(1.0, longest)));
}

OutputPacing::OutputPacing(double rate, double period) : period_(period) {
  if (!(period > 0) || !std::isfinite(period)) {
    throw std::invalid_argument("OutputPacing: the period must be positive and finite");
  }
  setRate(rate);
  owed_ = std::max(0.0, 1.0 - share_);  // the first period's output is due
}

void OutputPacing::setRate(double rate) {
  if (!(rate > 0) || !std::isfinite(rate)) {
    throw std::invalid_argument("OutputPacing: the rate must be positive and finite");
  }
  share_ = rate * period_;
}

bool OutputPacing::due() {
  owed_ += share_;
  // Within 1e-9 of a whole output is one: five fifths add up to 0.9999999999999999 or to
  // 1.0000000000000002 depending on the order.
  if (owed_ < 1.0 - 1e-9) return false;
  // At a period's rate or above, every period, and no debt to pay later.
  owed_ = std::clamp(owed_ - 1.0, 0.0, 1.0);
  return true;
}

}  // namespace odd::drive
