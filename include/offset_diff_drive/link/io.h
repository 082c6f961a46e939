// The clock and the datagram link the real-time loops run on: the bridge's (link/bridge.h,
// runLoop) and the PLC stand-in's (physics/standin_loop.h). CLOCK_MONOTONIC and a UDP socket in
// the processes, fakes in the tests.
#pragma once

#include <cstddef>
#include <cstdint>

namespace odd::link {

/// The loop's clock [ns]: CLOCK_MONOTONIC in the process, a fake in tests.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now() = 0;
  /// Sleeps until the absolute time t [ns] (returns at once if it has passed).
  virtual void sleepUntil(std::int64_t t) = 0;
};

/// The link to the other end: a UDP socket in the process, a fake in tests. Neither send nor
/// receive may block.
class Link {
 public:
  virtual ~Link() = default;
  /// To the other end: the configured peer (the bridge's PLC), or the sender of the datagram
  /// received last (a PLC answering whoever commands it).
  virtual void send(const std::uint8_t* data, std::size_t n) = 0;
  /// One waiting datagram into buf: returns false when none is waiting. *n gets its size (0 for
  /// an empty datagram), *from_peer whether it came from the configured peer (true when none is
  /// configured), *arrival_ns when it arrived (CLOCK_MONOTONIC [ns]; the kernel's receive time
  /// where available).
  virtual bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* n, bool* from_peer,
                       std::int64_t* arrival_ns) = 0;
  /// Waits until a datagram is waiting or the absolute time t_ns has come, whichever is first:
  /// for a loop that answers as datagrams come. The default returns at once, for a loop that
  /// sleeps on its clock instead (the bridge's).
  virtual void waitUntil(std::int64_t t_ns) { (void)t_ns; }
};

}  // namespace odd::link
