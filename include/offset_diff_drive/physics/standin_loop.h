// physics_node's simulation thread without its thread, socket and ROS: it answers each accepted
// command frame at once (PlcStandin), steps the physics at absolute deadlines (StepPacer) and
// measures its pacing: the lateness of each batch of steps and the time they took, per window
// of about a second and over the run. The clock and the link are the bridge's interfaces
// (link/io.h), so the loop runs on a fake clock and link in tests.
#pragma once

#include <cstdint>
#include <functional>

#include "offset_diff_drive/link/io.h"
#include "offset_diff_drive/link/timing_stats.h"
#include "offset_diff_drive/physics/plc_standin.h"

namespace odd::physics {

/// The loop's pacing so far.
struct Pacing {
  link::Percentiles lateness_us{}, step_us{};  ///< of the last complete window
  double window_s = 0;                   ///< its length [s]
  double real_time_factor = 0;           ///< simulated over wall time in it
  std::int64_t skipped = 0, overruns = 0;  ///< StepPacer's, over the run
  double run_s = 0;                        ///< since the loop started [s]
};

class StandinLoop {
 public:
  /// At most this many datagrams are answered before the steps due: a flood cannot starve them.
  static constexpr int kMaxDatagramsPerPass = 16;
  /// Statistics windows close after this long [ns].
  static constexpr std::int64_t kWindowNs = 1'000'000'000;

  /// What the owner does around each batch of steps: before, the work it queued for the
  /// simulation (a service's reset_pose or apply_force); after, its snapshot for ROS. Either may
  /// be empty.
  struct Hooks {
    std::function<void(PlcStandin&)> before_steps;
    std::function<void(const PlcStandin&, const Pacing&)> after_steps;
  };

  /// The steps start at clock.now(), one every PhysicsSettings::step; more than max_lag_ns
  /// behind, the steps beyond are skipped (StepPacer).
  StandinLoop(PlcStandin& standin, link::Clock& clock, link::Link& link, std::int64_t max_lag_ns);

  /// One pass: waits for a datagram or the next step's deadline, answers what has come, then
  /// runs the steps that are due. Returns how many steps it ran.
  int once(const Hooks& hooks = {});

  const Pacing& pacing() const { return pacing_; }
  /// Over the run: the lateness of each batch of steps and its duration [us].
  const link::TimingStats& runLateness() const { return lateness_run_; }
  const link::TimingStats& runStepTime() const { return step_time_run_; }

 private:
  PlcStandin& standin_;
  link::Clock& clock_;
  link::Link& link_;
  std::int64_t start_, window_start_;
  StepPacer pacer_;
  double window_sim_ = 0;  // simulated seconds in this window
  link::TimingStats lateness_{5000}, step_time_{5000}, lateness_run_{20000}, step_time_run_{5000};
  Pacing pacing_;
  std::uint8_t buf_[512], reply_[link::kFeedbackSize];
};

}  // namespace odd::physics
