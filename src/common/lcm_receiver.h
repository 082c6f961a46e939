// LCM messages received in the thread that asks for them: drive_node's feedback and the
// bridge's status, every 4 ms.
//
// LCM's own udpm provider reads every datagram of the group in a thread of its own and hands
// each one it has a subscriber for to the handling thread through a pipe: two wake-ups a
// message, and one for every datagram on the group, the process's own commands included. This
// reads in the caller's thread, and a socket filter makes the kernel drop the datagrams of other
// channels before it wakes anyone. It sends nothing: publish with LCM itself (an lcm::LCM that
// subscribes to nothing never starts its receive thread). Messages LCM fragments (a channel's
// name, NUL and payload above 65499 bytes) are counted and dropped: the channels it serves carry
// a few hundred bytes.
#pragma once

#include <linux/filter.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace odd::common {

class LcmReceiver {
 public:
  struct Message {
    int channel = -1;                    ///< its index in the constructor's channels
    const std::uint8_t* data = nullptr;  ///< the payload, valid until the next receive()
    std::size_t size = 0;                ///< [bytes]
  };
  struct Counters {
    std::int64_t messages = 0;        ///< handed out by receive()
    std::int64_t other_channels = 0;  ///< on a channel not asked for (none with the filter)
    std::int64_t fragments = 0;       ///< LC03 pieces of messages above 65499 bytes, dropped
    std::int64_t malformed = 0;       ///< neither LCM message nor fragment, dropped
  };
  enum class Result { kMessage, kNothing, kFailed };
  /// Where the other channels' datagrams are dropped: in the kernel (where it refuses the
  /// filter, in receive()), or in receive() only (to compare).
  enum class Filter { kKernel, kUserSpace };

  /// Joins the group of a udpm URL (odd::link::parseUdpmUrl; std::invalid_argument for a bad
  /// one, for a channel's name not 1 to 63 characters and for a name given twice) for these
  /// channels; throws std::runtime_error naming the socket call that failed.
  LcmReceiver(const std::string& url, std::vector<std::string> channels,
              Filter filter = Filter::kKernel);
  ~LcmReceiver();
  LcmReceiver(const LcmReceiver&) = delete;
  LcmReceiver& operator=(const LcmReceiver&) = delete;

  /// Waits up to timeout_ms (0: not at all) for a datagram; kMessage with *m for a message on
  /// one of the channels, kNothing when none came (also when only datagrams it drops came, so
  /// possibly before the timeout), kFailed when the socket failed (errno tells why).
  Result receive(int timeout_ms, Message* m);

  /// Whether the kernel filters by channel (the socket filter attached); without it the other
  /// channels' datagrams reach receive(), which drops them all the same.
  bool kernelFiltered() const { return kernel_filtered_; }
  const Counters& counters() const { return counters_; }

  /// The message decoded as an lcm-gen type T, true where it decodes whole (its hash T's).
  template <typename T>
  static bool decode(const Message& m, T* out) {
    const int n = static_cast<int>(m.size);
    return out->decode(m.data, 0, n) == n;
  }

 private:
  int fd_ = -1;
  std::vector<std::string> channels_;
  std::vector<std::uint8_t> buf_;
  bool kernel_filtered_ = false;
  Counters counters_;
};

/// The socket filter (classic BPF, run by the kernel on each datagram, its UDP header at offset
/// 0): keeps an LCM message whose channel is one of these names and every fragment (which
/// receive() counts), drops everything else.
std::vector<sock_filter> lcmChannelFilter(const std::vector<std::string>& channels);

}  // namespace odd::common
