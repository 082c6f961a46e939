// plc_emulator: a PLC stand-in speaking docs/plc_protocol.md, for tests and by hand. It answers
// every valid command frame with a feedback frame, integrates the commanded axis velocities into
// positions, stops the axes when the command timeout passes, and can be told to drop, delay,
// duplicate, reorder, corrupt or truncate its replies, to send from a foreign port, or to go
// silent. --record writes every accepted command (CLOCK_MONOTONIC ns, sequence, flags, rates).
#include <poll.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <deque>
#include <vector>

#include "offset_diff_drive/link/plc_protocol.h"
#include "udp.h"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

struct Faults {
  int drop_every = 0, duplicate_every = 0, reorder_every = 0, corrupt_every = 0, truncate_every = 0;
  double delay_ms = 0, silent_after = -1;
  int foreign_every = 0;  // also send every n-th reply from another port
};

bool every(int n, std::uint64_t k) {
  return n > 0 && k % static_cast<std::uint64_t>(n) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string address = "127.0.0.1", record;
  int port = 30001, foreign_port = 30009;
  double duration = -1;
  Faults f;
  CLI::App app{"plc_emulator: a PLC stand-in on UDP (docs/plc_protocol.md)"};
  app.add_option("--address", address, "IPv4 address to listen on");
  app.add_option("--port", port, "UDP port to listen on");
  app.add_option("--record", record, "write each accepted command to this file");
  app.add_option("--duration", duration, "exit after this many seconds");
  app.add_option("--drop-every", f.drop_every, "drop every n-th reply");
  app.add_option("--duplicate-every", f.duplicate_every, "send every n-th reply twice");
  app.add_option("--reorder-every", f.reorder_every, "hold every n-th reply back behind the next");
  app.add_option("--corrupt-every", f.corrupt_every, "flip a bit in every n-th reply");
  app.add_option("--truncate-every", f.truncate_every, "cut every n-th reply short");
  app.add_option("--delay-ms", f.delay_ms, "delay every reply [ms]");
  app.add_option("--silent-after", f.silent_after, "stop replying after this many seconds");
  app.add_option("--foreign-every", f.foreign_every,
                 "also send every n-th reply from another port");
  app.add_option("--foreign-port", foreign_port, "port of those foreign replies");
  CLI11_PARSE(app, argc, argv);

  int fd = -1, foreign = -1;
  try {
    fd = odd::udp::bind(address, port);
    if (f.foreign_every > 0) foreign = odd::udp::bind(address, foreign_port);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_emulator: %s\n", e.what());
    return 2;
  }
  FILE* rec = record.empty() ? nullptr : std::fopen(record.c_str(), "w");
  if (!record.empty() && !rec) {
    std::fprintf(stderr, "plc_emulator: cannot write '%s'\n", record.c_str());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const std::int64_t start = odd::udp::monotonicNs();
  std::int64_t last_update = start, last_valid = -1;
  std::uint32_t timeout_us = 0;
  odd::plc::SequenceTracker seq;
  odd::plc::FeedbackFrame fb;
  std::array<double, 3> commanded{};
  std::uint64_t replies = 0, accepted = 0, rejected = 0;
  struct Pending {
    std::int64_t due;
    std::vector<std::uint8_t> bytes;
    sockaddr_in to;
    bool foreign;
  };
  std::deque<Pending> out;
  std::vector<std::uint8_t> held;  // a reply held back to reorder
  sockaddr_in held_to{};

  while (!g_stop && (duration < 0 || odd::udp::monotonicNs() - start < duration * 1e9)) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 1);
    const std::int64_t now = odd::udp::monotonicNs();
    // Integrate the axes; stop them when the command timeout has passed.
    const double dt = (now - last_update) * 1e-9;
    last_update = now;
    const bool timed_out = last_valid < 0 || now - last_valid > std::int64_t(timeout_us) * 1000;
    for (int i = 0; i < 3; ++i) {
      fb.velocity[i] = timed_out ? 0.0 : commanded[i];
      fb.position[i] += fb.velocity[i] * dt;
    }
    std::uint8_t buf[512];
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n =
        ::recvfrom(fd, buf, sizeof buf, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &len);
    if (n > 0) {
      odd::plc::CommandFrame c;
      std::uint32_t lost;
      if (odd::plc::decode(buf, static_cast<std::size_t>(n), &c) != odd::plc::DecodeError::kOk ||
          seq.check(c.sequence, &lost) != odd::plc::SequenceTracker::Verdict::kAccept) {
        ++rejected;
      } else {
        ++accepted;
        last_valid = now;
        timeout_us = c.timeout_us;
        commanded = (c.flags & odd::plc::kFlagEnable) ? c.velocity : std::array<double, 3>{};
        if (rec) {
          std::fprintf(rec, "%lld %u %u %.9g %.9g %.9g\n", static_cast<long long>(now), c.sequence,
                       c.flags, c.velocity[0], c.velocity[1], c.velocity[2]);
          std::fflush(rec);
        }
        fb.sequence++;
        fb.echo_sequence = c.sequence;
        fb.timestamp_ns = static_cast<std::uint64_t>(now);
        fb.cycle = static_cast<std::uint32_t>((now - start) / 1'000'000);
        fb.status = (c.flags & odd::plc::kFlagEnable ? odd::plc::kStatusEnabled : 0u);
        const bool silent = f.silent_after >= 0 && now - start > f.silent_after * 1e9;
        ++replies;
        if (!silent && !every(f.drop_every, replies)) {
          std::vector<std::uint8_t> b(odd::plc::kFeedbackSize);
          odd::plc::encode(fb, b.data());
          if (every(f.corrupt_every, replies)) b[40] ^= 0x01;
          if (every(f.truncate_every, replies)) b.resize(b.size() - 7);
          const std::int64_t due = now + static_cast<std::int64_t>(f.delay_ms * 1e6);
          if (every(f.reorder_every, replies) && held.empty()) {
            held = b;
            held_to = from;
          } else {
            out.push_back({due, b, from, false});
            if (!held.empty()) {  // the held one goes after this newer one
              out.push_back({due, held, held_to, false});
              held.clear();
            }
            if (every(f.duplicate_every, replies)) out.push_back({due, b, from, false});
            if (every(f.foreign_every, replies)) out.push_back({due, b, from, true});
          }
        }
      }
    }
    while (!out.empty() && out.front().due <= now) {
      const Pending& q = out.front();
      ::sendto(q.foreign ? foreign : fd, q.bytes.data(), q.bytes.size(), 0,
               reinterpret_cast<const sockaddr*>(&q.to), sizeof q.to);
      out.pop_front();
    }
  }
  std::printf("plc_emulator: %llu commands accepted, %llu rejected, %llu replies\n",
              static_cast<unsigned long long>(accepted), static_cast<unsigned long long>(rejected),
              static_cast<unsigned long long>(replies));
  if (rec) std::fclose(rec);
  ::close(fd);
  return 0;
}
