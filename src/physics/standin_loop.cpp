#include "offset_diff_drive/physics/standin_loop.h"

#include <algorithm>
#include <cmath>

namespace odd::physics {

StandinLoop::StandinLoop(PlcStandin& standin, link::Clock& clock, link::Link& link,
                         std::int64_t max_lag_ns)
    : standin_(standin),
      clock_(clock),
      link_(link),
      start_(clock.now()),
      window_start_(start_),
      pacer_(start_, static_cast<std::int64_t>(std::llround(standin.robot().settings().step * 1e9)),
             max_lag_ns) {}

int StandinLoop::once(const Hooks& hooks) {
  // Commands are answered as they come; the steps wait for their deadline.
  link_.waitUntil(pacer_.deadline());
  for (int k = 0; k < kMaxDatagramsPerPass; ++k) {
    std::size_t n = 0;
    bool from_peer = false;
    std::int64_t arrival = 0;
    if (!link_.receive(buf_, sizeof buf_, &n, &from_peer, &arrival)) break;
    const std::size_t r =
        standin_.onDatagram(std::min(arrival, clock_.now()), buf_, n, from_peer, reply_);
    if (r > 0) link_.send(reply_, r);
  }
  const std::int64_t now = clock_.now();
  std::int64_t late = 0;
  const int due = pacer_.due(now, &late);
  if (due == 0) return 0;
  lateness_.record(late * 1e-3);
  lateness_run_.record(late * 1e-3);
  if (hooks.before_steps) hooks.before_steps(standin_);
  for (int i = 0; i < due; ++i) {
    const double t0 = standin_.robot().time();
    standin_.step(now);
    window_sim_ += standin_.robot().time() - t0;
  }
  const std::int64_t done = clock_.now();
  step_time_.record((done - now) * 1e-3);
  step_time_run_.record((done - now) * 1e-3);
  pacing_.run_s = (done - start_) * 1e-9;
  if (done - window_start_ >= kWindowNs) {  // close the window
    pacing_.lateness_us = lateness_.percentiles();
    pacing_.step_us = step_time_.percentiles();
    pacing_.window_s = (done - window_start_) * 1e-9;
    pacing_.real_time_factor = window_sim_ / pacing_.window_s;
    lateness_.reset();
    step_time_.reset();
    window_start_ = done;
    window_sim_ = 0;
  }
  pacing_.skipped = pacer_.skipped();
  pacing_.overruns = pacer_.overruns();
  if (hooks.after_steps) hooks.after_steps(standin_, pacing_);
  return due;
}

}  // namespace odd::physics
