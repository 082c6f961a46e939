// The clocks of the processes (plc_bridge, plc_emulator, the nodes): CLOCK_MONOTONIC for every
// age and deadline, the wall clock for LCM's utime fields, as LCM tools expect.
#pragma once

#include <time.h>

#include <cstdint>

namespace odd::common {

/// CLOCK_MONOTONIC [ns].
inline std::int64_t monotonicNs() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// The wall clock (CLOCK_REALTIME) [us].
inline std::int64_t wallUs() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

/// The wall clock [us] at the CLOCK_MONOTONIC instant mono_ns (by the clocks' offset now).
inline std::int64_t wallUsAt(std::int64_t mono_ns) {
  return wallUs() - (monotonicNs() - mono_ns) / 1000;
}

}  // namespace odd::common
