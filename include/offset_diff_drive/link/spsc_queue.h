// A bounded lock-free queue from one thread to another (single producer, single consumer), for
// values that must each arrive, in order: the bridge's loop hands every accepted feedback frame
// to the LCM thread through one. Neither side ever waits; a full queue refuses the value and
// counts it, so a real-time loop can sit on the producer's side.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace odd::link {

/// N (a power of two) values of the copyable T, allocated with the queue.
template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

 public:
  /// Producer: appends v; false (and counted in refused()) when the queue is full.
  bool push(const T& v) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) == N) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    slots_[head % N] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer: takes the oldest value; false when the queue is empty.
  bool pop(T* out) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    *out = slots_[tail % N];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  std::uint64_t refused() const { return refused_.load(std::memory_order_relaxed); }
  static constexpr std::size_t capacity() { return N; }

 private:
  std::array<T, N> slots_{};
  alignas(64) std::atomic<std::size_t> head_{0};  // producer's
  alignas(64) std::atomic<std::size_t> tail_{0};  // consumer's
  std::atomic<std::uint64_t> refused_{0};
};

}  // namespace odd::link
