// Distribution of a duration (the loop's wake-up lateness) in fixed 1 us bins: no allocation
// after construction, O(1) to record, percentiles by a scan of the bins.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace odd::link {

/// min, p50, p99, p99.9, max [us].
using Percentiles = std::array<double, 5>;

class TimingStats {
 public:
  /// Bins of 1 us up to max_us; larger values go to the last bin (and into max exactly).
  explicit TimingStats(int max_us = 20000) : bins_(static_cast<std::size_t>(max_us) + 1, 0) {}

  void record(double us);
  void reset();
  std::uint64_t count() const { return count_; }
  Percentiles percentiles() const;

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t count_ = 0;
  double min_ = 0, max_ = 0;
};

}  // namespace odd::link
