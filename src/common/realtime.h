// The real-time set-up of a process's loop thread (plc_bridge's link loop, physics_node's
// simulation thread): what was asked, and what the kernel granted, read back.
#pragma once

#include <cstddef>
#include <string>

namespace odd::common {

struct ThreadReport {
  bool fifo = false;  ///< the thread runs under SCHED_FIFO
  int priority = 0;   ///< its priority then (0 otherwise)
  std::string notes;  ///< what was refused and why, "; "-separated ("" when all was granted)
};

/// In the calling thread: a timer slack of 1 ns (wake at a deadline, not 50 us after it),
/// SCHED_FIFO at `priority` (0: none asked), affinity to `cpu` (-1: any), and `stack_bytes` of
/// its stack touched now, so that the loop does not fault pages in later.
ThreadReport setUpThread(int priority, int cpu, std::size_t stack_bytes = 256 * 1024);

}  // namespace odd::common
