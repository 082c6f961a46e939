// Lock-free hand-over of the latest value from one thread to another (a triple buffer): the
// writer never waits and the reader never waits, so a real-time loop can sit on either side.
#pragma once

#include <atomic>
#include <cstdint>

namespace odd::link {

/// Single producer, single consumer; T must be copyable. Values the reader has not taken are
/// overwritten by newer ones (latest wins); `overwritten()` counts them.
template <typename T>
class LatestValue {
 public:
  /// Producer: publish a value (never blocks).
  void write(const T& v) {
    buffers_[back_] = v;
    // Swap the back buffer with the middle one, marking it fresh.
    const std::uint8_t old =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    if (old & kFresh) overwritten_.fetch_add(1, std::memory_order_relaxed);
    back_ = old & kIndex;
  }

  /// Consumer: take the newest value if there is one not yet taken (never blocks).
  bool read(T* out) {
    if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    *out = buffers_[front_];
    return true;
  }

  std::uint64_t overwritten() const { return overwritten_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint8_t kFresh = 0x4;
  static constexpr std::uint8_t kIndex = 0x3;
  T buffers_[3]{};
  std::uint8_t back_ = 0;   // producer's
  std::uint8_t front_ = 1;  // consumer's
  std::atomic<std::uint8_t> middle_{2};
  std::atomic<std::uint64_t> overwritten_{0};
};

}  // namespace odd::link
