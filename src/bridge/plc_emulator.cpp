// plc_emulator: a PLC stand-in speaking docs/plc_protocol.md (version 3), for tests and by hand.
// The PLC's rules are odd::plc::PlcSide (sessions, the power-up rule, TIMEOUT and FAULT
// latches); this program integrates the axes it commands and can be told to misbehave: drop,
// delay, duplicate, reorder, corrupt or truncate its replies, send from a foreign port, go
// silent, answer twice, restart (a new session, any number of times), send a stray frame of its
// first session or raise a drive fault. --record writes every accepted command frame.
#include <poll.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <memory>
#include <vector>

#include "offset_diff_drive/link/plc_side.h"
#include "ros_args.h"
#include "../common/udp.h"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

struct Faults {
  int drop_every = 0, duplicate_every = 0, reorder_every = 0, corrupt_every = 0, truncate_every = 0;
  int empty_every = 0;    // also send an empty datagram after every n-th reply
  int twice_every = 0;    // answer every n-th command twice: two valid replies, two sequences
  int foreign_every = 0;  // also send every n-th reply from another port
  double delay_ms = 0, silent_after = -1, silent_for = -1;
  std::vector<double> restart_after;  // PLC restarts: new session, sequences and cycle anew
  double stray_after = -1;  // then the first reply of the first session once more (a stray)
  double fault_after = -1, fault_for = -1;
  std::uint32_t fault_bits = 0x1;
};

bool every(int n, std::uint64_t k) {
  return n > 0 && k % static_cast<std::uint64_t>(n) == 0;
}

bool inWindow(double t, double start, double length) {
  return start >= 0 && t >= start && (length < 0 || t < start + length);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  std::string address = "127.0.0.1", record;
  int port = 30001, foreign_port = 30009;
  double duration = -1, deceleration = 20.0, caster_angle = std::nan("");
  Faults f;
  CLI::App app{"plc_emulator: a PLC stand-in on UDP (docs/plc_protocol.md, version 3)"};
  app.add_option("--address", address, "IPv4 address to listen on");
  app.add_option("--port", port, "UDP port to listen on (and to answer from)");
  app.add_option("--record", record,
                 "write each accepted command to this file: CLOCK_MONOTONIC [ns], session, "
                 "sequence, flags, three rates [rad/s]");
  app.add_option("--duration", duration, "exit after this many seconds");
  app.add_option("--deceleration", deceleration, "its own TIMEOUT stop [rad/s^2]");
  app.add_option("--caster-angle", caster_angle,
                 "report this caster angle [rad] with CASTER_VALID (default: no caster encoder: "
                 "NaN, CASTER_VALID clear)");
  app.add_option("--drop-every", f.drop_every, "drop every n-th reply");
  app.add_option("--duplicate-every", f.duplicate_every, "send every n-th reply twice");
  app.add_option("--reorder-every", f.reorder_every, "hold every n-th reply back behind the next");
  app.add_option("--corrupt-every", f.corrupt_every, "flip a bit in every n-th reply");
  app.add_option("--truncate-every", f.truncate_every, "cut every n-th reply short");
  app.add_option("--empty-every", f.empty_every, "also send an empty datagram every n-th reply");
  app.add_option("--twice-every", f.twice_every,
                 "answer every n-th command with two feedback frames (each its own sequence), as "
                 "a PLC that sends twice, or a late reply sharing a period with the next, would");
  app.add_option("--delay-ms", f.delay_ms, "delay every reply [ms]");
  app.add_option("--silent-after", f.silent_after, "stop replying after this many seconds");
  app.add_option("--silent-for", f.silent_for, "reply again after this many silent seconds");
  app.add_option("--foreign-every", f.foreign_every,
                 "also send every n-th reply from another port");
  app.add_option("--foreign-port", foreign_port, "port of those foreign replies");
  app.add_option("--restart-after", f.restart_after,
                 "restart after this many seconds: a new session, sequences from 1, drives off "
                 "(repeat the flag for several restarts)");
  app.add_option("--stray-after", f.stray_after,
                 "after this many seconds send the first reply of the first session again, as a "
                 "stray frame from sessions back would arrive");
  app.add_option("--fault-after", f.fault_after, "raise a drive fault after this many seconds");
  app.add_option("--fault-for", f.fault_for,
                 "the fault's cause goes away after this many seconds (default: never)");
  app.add_option("--fault-bits", f.fault_bits, "the drive fault's bits");
  std::vector<std::string> args = odd::withoutRosArguments(argc, argv);
  std::reverse(args.begin(), args.end());  // CLI11 takes a vector in reverse order
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  int fd = -1, foreign = -1;
  try {
    fd = odd::udp::bind(address, port);
    odd::udp::enableReceiveTimestamps(fd);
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
  std::int64_t program_start = start, last_update = start;
  auto plc = std::make_unique<odd::plc::PlcSide>(odd::plc::randomSession(), deceleration);
  std::size_t restarts = 0;
  std::vector<std::uint8_t> first_reply;  // of the first session, for --stray-after
  bool stray_sent = false;
  sockaddr_in bridge{};  // where the replies go
  std::array<double, 3> position{};  // absolute encoders: kept through a restart
  std::array<double, 3> velocity{};
  std::uint64_t replies = 0;
  struct Pending {
    std::int64_t due;
    std::vector<std::uint8_t> bytes;
    sockaddr_in to;
    bool foreign;
  };
  std::deque<Pending> out;
  std::vector<std::uint8_t> held;  // a reply held back to reorder
  sockaddr_in held_to{};
  odd::plc::ReceiverCounters before_restart;

  while (!g_stop && (duration < 0 || odd::udp::monotonicNs() - start < duration * 1e9)) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 1);
    const std::int64_t now = odd::udp::monotonicNs();
    const double t = (now - start) * 1e-9;
    if (restarts < f.restart_after.size() && t >= f.restart_after[restarts]) {
      ++restarts;
      for (int i = 0; i < odd::plc::kReceiptCount; ++i) {
        before_restart.by_receipt[i] += plc->counters().by_receipt[i];
      }
      before_restart.sessions += plc->counters().sessions;
      before_restart.sequence_gaps += plc->counters().sequence_gaps;
      plc = std::make_unique<odd::plc::PlcSide>(odd::plc::randomSession(), deceleration);
      program_start = now;
      out.clear();
      held.clear();
      std::printf("plc_emulator: restarted at %.3f s, new session 0x%08x\n", t, plc->session());
      std::fflush(stdout);
    }
    if (inWindow(t, f.fault_after, -1)) {
      plc->setFaultCause(inWindow(t, f.fault_after, f.fault_for) ? f.fault_bits : 0u);
    }
    // The axes follow what the PLC commands them, integrated into the encoders up to time u.
    auto advance = [&](std::int64_t u) {
      if (u <= last_update) return;
      for (int i = 0; i < 3; ++i) position[i] += velocity[i] * (u - last_update) * 1e-9;
      last_update = u;
      velocity = plc->update(u);
    };
    // Every waiting frame first, each judged at its arrival (the kernel's stamp): this process
    // is not real-time, and its own scheduling delays must not look like missing frames (a
    // false TIMEOUT) when the frames are in fact queued.
    for (;;) {
      std::uint8_t buf[512];
      sockaddr_in from{};
      std::int64_t arrival = now;
      const ssize_t n = odd::udp::receive(fd, buf, sizeof buf, &from, &arrival);
      if (n < 0) break;
      arrival = std::min(arrival, now);
      advance(arrival);
      if (!plc->onDatagram(arrival, buf, static_cast<std::size_t>(n))) continue;  // counted
      velocity = plc->target();
      const odd::plc::CommandFrame& c = plc->lastCommand();
      if (rec) {
        std::fprintf(rec, "%lld %u %u %u %.17g %.17g %.17g\n", static_cast<long long>(arrival),
                     c.session, c.sequence, c.flags, c.velocity[0], c.velocity[1], c.velocity[2]);
        std::fflush(rec);
      }
      // Stamped with the time the encoders were integrated to (the frame's arrival), so that
      // positions and PLC clock agree.
      odd::plc::FeedbackFrame fb =
          plc->reply(arrival, static_cast<std::uint32_t>((now - program_start) / 1'000'000));
      fb.position = position;
      fb.velocity = velocity;
      fb.torque = {};
      if (std::isfinite(caster_angle)) {
        fb.flags |= odd::plc::kFeedbackCasterValid;
        fb.caster_angle = caster_angle;
      } else {
        fb.caster_angle = std::nan("");  // no caster encoder
      }
      const bool silent = inWindow(t, f.silent_after, f.silent_for);
      ++replies;
      if (silent || every(f.drop_every, replies)) continue;
      std::vector<std::uint8_t> b(odd::plc::kFeedbackSize);
      odd::plc::encode(fb, b.data());
      if (restarts == 0 && first_reply.empty()) first_reply = b;
      bridge = from;
      if (every(f.corrupt_every, replies)) b[50] ^= 0x01;
      if (every(f.truncate_every, replies)) b.resize(b.size() - 7);
      const std::int64_t due = now + static_cast<std::int64_t>(f.delay_ms * 1e6);
      if (every(f.reorder_every, replies) && held.empty()) {
        held = b;
        held_to = from;
        continue;
      }
      out.push_back({due, b, from, false});
      if (!held.empty()) {  // the held one goes after this newer one
        out.push_back({due, held, held_to, false});
        held.clear();
      }
      if (every(f.duplicate_every, replies)) out.push_back({due, b, from, false});
      if (every(f.foreign_every, replies)) out.push_back({due, b, from, true});
      if (every(f.empty_every, replies)) out.push_back({due, {}, from, false});
      if (every(f.twice_every, replies)) {
        odd::plc::FeedbackFrame again = fb;
        again.sequence = plc->reply(now, fb.cycle).sequence;  // the PLC's next sequence
        std::vector<std::uint8_t> b2(odd::plc::kFeedbackSize);
        odd::plc::encode(again, b2.data());
        out.push_back({due, b2, from, false});
      }
    }
    advance(now);
    if (!stray_sent && f.stray_after >= 0 && t >= f.stray_after && !first_reply.empty()) {
      stray_sent = true;
      out.push_back({now, first_reply, bridge, false});
      std::printf("plc_emulator: sent a stray frame of the first session at %.3f s\n", t);
      std::fflush(stdout);
    }
    while (!out.empty() && out.front().due <= now) {
      const Pending& q = out.front();
      ::sendto(q.foreign ? foreign : fd, q.bytes.data(), q.bytes.size(), 0,
               reinterpret_cast<const sockaddr*>(&q.to), sizeof q.to);
      out.pop_front();
    }
  }
  const odd::plc::ReceiverCounters& k = plc->counters();
  std::printf(
      "plc_emulator: %lld commands accepted, %lld rejected, %llu replies, %lld bridge sessions, "
      "%lld sequence gaps, %lld timeouts; status 0x%x\n",
      static_cast<long long>(k.count(odd::plc::Receipt::kAccepted) +
                             before_restart.count(odd::plc::Receipt::kAccepted)),
      static_cast<long long>(k.rejected() + before_restart.rejected()),
      static_cast<unsigned long long>(replies),
      static_cast<long long>(k.sessions + before_restart.sessions),
      static_cast<long long>(k.sequence_gaps + before_restart.sequence_gaps),
      static_cast<long long>(plc->timeouts()), plc->status());
  if (rec) std::fclose(rec);
  ::close(fd);
  return 0;
}
