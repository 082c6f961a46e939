// plc_emulator: a PLC stand-in speaking docs/plc_protocol.md (version 3), for tests and by hand.
// The PLC is odd::link::EmulatedPlc (the protocol's PLC end over axes that integrate their
// commands, and its own misbehaviour: answering twice, restarts, a stray frame, a drive fault);
// the link's misbehaviour on its replies is odd::link::FaultyReplies (drop, delay, duplicate,
// reorder, corrupt, truncate, empty datagrams, a foreign port, silence). This file is the
// command line, the socket and the loop. --record writes every accepted command frame.
#include <poll.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>

#include "offset_diff_drive/link/emulated_plc.h"
#include "ros_args.h"
#include "../common/udp.h"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

struct Options {
  std::string address = "127.0.0.1", record;
  int port = 30001, foreign_port = 30009;
  double duration = -1;
  odd::link::EmulatorSettings plc;
};

void addOptions(CLI::App& app, Options& o) {
  odd::link::EmulatorSettings& s = o.plc;
  odd::link::ReplyFaults& f = s.faults;
  app.add_option("--address", o.address, "IPv4 address to listen on");
  app.add_option("--port", o.port, "UDP port to listen on (and to answer from)");
  app.add_option("--record", o.record,
                 "write each accepted command to this file: CLOCK_MONOTONIC [ns], session, "
                 "sequence, flags, three rates [rad/s]");
  app.add_option("--duration", o.duration, "exit after this many seconds");
  app.add_option("--deceleration", s.deceleration, "its own TIMEOUT stop [rad/s^2]");
  app.add_option("--caster-angle", s.caster_angle,
                 "report this caster angle [rad] with CASTER_VALID (default: no caster encoder: "
                 "NaN, CASTER_VALID clear)");
  app.add_option("--drop-every", f.drop_every, "drop every n-th reply");
  app.add_option("--duplicate-every", f.duplicate_every, "send every n-th reply twice");
  app.add_option("--reorder-every", f.reorder_every, "hold every n-th reply back behind the next");
  app.add_option("--corrupt-every", f.corrupt_every, "flip a bit in every n-th reply");
  app.add_option("--truncate-every", f.truncate_every, "cut every n-th reply short");
  app.add_option("--empty-every", f.empty_every, "also send an empty datagram every n-th reply");
  app.add_option("--twice-every", s.twice_every,
                 "answer every n-th command with two feedback frames (each its own sequence), as "
                 "a PLC that sends twice, or a late reply sharing a period with the next, would");
  app.add_option("--delay-ms", f.delay_ms, "delay every reply [ms]");
  app.add_option("--silent-after", f.silent_after, "stop replying after this many seconds");
  app.add_option("--silent-for", f.silent_for, "reply again after this many silent seconds");
  app.add_option("--foreign-every", f.foreign_every,
                 "also send every n-th reply from another port");
  app.add_option("--foreign-port", o.foreign_port, "port of those foreign replies");
  app.add_option("--restart-after", s.restart_after,
                 "restart after this many seconds: a new session, sequences from 1, drives off "
                 "(repeat the flag for several restarts)");
  app.add_option("--stray-after", s.stray_after,
                 "after this many seconds send the first reply of the first session again, as a "
                 "stray frame from sessions back would arrive");
  app.add_option("--fault-after", s.fault_after, "raise a drive fault after this many seconds");
  app.add_option("--fault-for", s.fault_for,
                 "the fault's cause goes away after this many seconds (default: never)");
  app.add_option("--fault-bits", s.fault_bits, "the drive fault's bits");
}

void printNotice(const std::string& line) {
  std::printf("plc_emulator: %s\n", line.c_str());
  std::fflush(stdout);
}

// Every waiting frame is judged at its arrival (the kernel's stamp): this process is not
// real-time, and its own scheduling delays must not look like missing frames (a false TIMEOUT)
// when the frames are in fact queued.
void serve(const Options& o, odd::link::EmulatedPlc& plc, const odd::common::UdpSocket& sock,
           const odd::common::UdpSocket& foreign, FILE* rec) {
  const std::int64_t start = odd::common::monotonicNs();
  sockaddr_in bridge{};  // where the replies go: the sender of the last accepted command
  while (!g_stop && (o.duration < 0 || odd::common::monotonicNs() - start < o.duration * 1e9)) {
    pollfd p{sock.fd(), POLLIN, 0};
    ::poll(&p, 1, 1);
    const std::int64_t now = odd::common::monotonicNs();
    plc.tick(now);
    for (;;) {
      std::uint8_t buf[512];
      sockaddr_in from{};
      std::int64_t arrival = now;
      const ssize_t n = odd::common::receiveDatagram(sock.fd(), buf, sizeof buf, &from, &arrival);
      if (n < 0) break;
      const auto c = plc.onDatagram(arrival, now, buf, static_cast<std::size_t>(n));
      if (!c) continue;
      bridge = from;
      if (rec) {
        std::fprintf(rec, "%lld %u %u %u %.17g %.17g %.17g\n",
                     static_cast<long long>(std::min(arrival, now)), c->session, c->sequence,
                     c->flags, c->velocity[0], c->velocity[1], c->velocity[2]);
        std::fflush(rec);
      }
    }
    for (const odd::link::Outgoing& q : plc.due(now)) {
      ::sendto(q.foreign ? foreign.fd() : sock.fd(), q.bytes.data(), q.bytes.size(), 0,
               reinterpret_cast<const sockaddr*>(&bridge), sizeof bridge);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  Options o;
  CLI::App app{"plc_emulator: a PLC stand-in on UDP (docs/plc_protocol.md, version 3)"};
  addOptions(app, o);
  std::vector<std::string> args = odd::withoutRosArguments(argc, argv);
  std::reverse(args.begin(), args.end());  // CLI11 takes a vector in reverse order
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  odd::common::UdpSocket sock, foreign;
  std::unique_ptr<odd::link::EmulatedPlc> plc;
  try {
    plc = std::make_unique<odd::link::EmulatedPlc>(o.plc, odd::common::monotonicNs(), printNotice);
    sock = odd::common::UdpSocket::bound(o.address, o.port);
    odd::common::enableReceiveTimestamps(sock.fd());
    if (o.plc.faults.foreign_every > 0)
      foreign = odd::common::UdpSocket::bound(o.address, o.foreign_port);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_emulator: %s\n", e.what());
    return 2;
  }
  std::unique_ptr<FILE, int (*)(FILE*)> rec(
      o.record.empty() ? nullptr : std::fopen(o.record.c_str(), "w"), &std::fclose);
  if (!o.record.empty() && !rec) {
    std::fprintf(stderr, "plc_emulator: cannot write '%s'\n", o.record.c_str());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  serve(o, *plc, sock, foreign, rec.get());
  std::printf("plc_emulator: %s\n", plc->summary().c_str());
  return 0;
}
