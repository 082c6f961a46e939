#include "offset_diff_drive/link/timing_stats.h"

#include <algorithm>
#include <cmath>

namespace odd::link {

void TimingStats::record(double us) {
  if (!(us >= 0.0)) us = 0.0;  // early wake-ups (and NaN) count as on time
  const std::size_t bin = std::min(bins_.size() - 1, static_cast<std::size_t>(std::floor(us)));
  ++bins_[bin];
  min_ = count_ == 0 ? us : std::min(min_, us);
  max_ = count_ == 0 ? us : std::max(max_, us);
  ++count_;
}

void TimingStats::reset() {
  std::fill(bins_.begin(), bins_.end(), 0u);
  count_ = 0;
  min_ = max_ = 0;
}

Percentiles TimingStats::percentiles() const {
  Percentiles out{};
  if (count_ == 0) return out;
  out[0] = min_;
  out[4] = max_;
  const double q[3] = {0.5, 0.99, 0.999};
  std::uint64_t seen = 0;
  std::size_t bin = 0;
  for (int i = 0; i < 3; ++i) {
    const double rank = std::ceil(q[i] * static_cast<double>(count_));
    while (bin < bins_.size() && static_cast<double>(seen + bins_[bin]) < rank)
      seen += bins_[bin++];
    // The bin's upper edge, capped by the true maximum.
    out[1 + i] = std::min(max_, static_cast<double>(bin) + 1.0);
  }
  return out;
}

}  // namespace odd::link
