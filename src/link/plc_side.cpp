#include "offset_diff_drive/link/plc_side.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "offset_diff_drive/link/ramp.h"

namespace odd::link {

PlcSide::PlcSide(std::uint32_t session, double deceleration)
    : session_(session), deceleration_(deceleration), receiver_(session) {
  if (session == 0) throw std::invalid_argument("plc: the session must not be 0");
  if (!(deceleration > 0.0 && std::isfinite(deceleration))) {
    throw std::invalid_argument("plc: 'deceleration' must be finite and > 0");
  }
}

bool PlcSide::onDatagram(std::int64_t now_ns, const std::uint8_t* data, std::size_t n,
                         bool from_peer) {
  CommandFrame f;
  if (receiver_.receive(now_ns, data, n, from_peer, &f) != Receipt::kAccepted) return false;
  update(now_ns);  // a timeout that passed before this frame still counts
  last_ = f;
  have_command_ = true;
  last_valid_ns_ = now_ns;
  // Rule 11, 2: this bridge session is followed until it has been silent for its own timeout.
  receiver_.setSilence(std::int64_t(f.timeout_us) * 1000);
  const bool asks = f.flags & kFlagEnable;
  // The power-up rule: ENABLE counts only from a frame that echoes this PLC's session.
  enable_ = asks && f.echo_session == session_;
  if (asks && !enable_) ++enable_refused_;
  // Cleared by a frame without ENABLE, and only once its own stop has brought the axes to rest:
  // a disabled frame during the ramp must not switch the drives off at speed.
  if (timeout_ && !asks && atRest()) timeout_ = false;
  if (fault_ && fault_cause_ == 0 && (f.flags & kFlagReset)) {
    fault_ = false;
    fault_bits_ = 0;
  }
  if (following()) {
    target_ = f.velocity;
  } else if (!timeout_) {
    target_ = {};  // disabled or faulted: held at zero
  }
  return true;
}

bool PlcSide::atRest() const {
  return target_ == std::array<double, 3>{} && axes_at_rest_;
}

const std::array<double, 3>& PlcSide::update(std::int64_t now_ns) {
  // Time never runs back: a frame judged at its (earlier) arrival does not undo a ramp step.
  const double dt = last_update_ns_ < 0 ? 0.0 : std::max<std::int64_t>(now_ns - last_update_ns_, 0) * 1e-9;
  last_update_ns_ = std::max(last_update_ns_, now_ns);
  // Armed only while the drives follow: a PLC left disabled (a clean stop) has nothing to stop.
  if (have_command_ && following() &&
      now_ns - last_valid_ns_ > std::int64_t(last_.timeout_us) * 1000) {
    timeout_ = true;
    ++timeouts_;
  }
  if (fault_) {
    target_ = {};
  } else if (timeout_) {
    link::rampTowardsZero(target_, deceleration_ * dt);  // its own category 1 stop
  }
  return target_;
}

void PlcSide::setFaultCause(std::uint32_t bits) {
  fault_cause_ = bits;
  if (bits != 0) {
    fault_ = true;
    fault_bits_ |= bits;
    target_ = {};
  }
}

std::uint32_t PlcSide::status() const {
  std::uint32_t s = 0;
  if (following()) s |= kStatusEnabled;
  if (timeout_) s |= kStatusTimeout;
  if (fault_) s |= kStatusFault;
  return s;
}

FeedbackFrame PlcSide::reply(std::int64_t now_ns, std::uint32_t cycle) {
  FeedbackFrame f;
  f.session = session_;
  f.sequence = ++sequence_;
  f.echo_session = have_command_ ? last_.session : 0;
  f.echo_sequence = have_command_ ? last_.sequence : 0;
  f.timestamp_ns = static_cast<std::uint64_t>(now_ns);
  f.cycle = cycle;
  f.status = status();
  f.faults = fault_bits_;
  return f;
}

}  // namespace odd::link
