// plc_bridge: LCM axis commands -> one UDP frame to the PLC every period; PLC feedback -> LCM.
// The loop (src/link/bridge.cpp) runs in its own thread with absolute deadlines, SCHED_FIFO and
// locked memory where permitted; LCM is handled on the main thread and handed over lock-free
// (the commands received by common/lcm_receiver, without LCM's receive thread).
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <deque>
#include <functional>
#include <initializer_list>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <thread>
#include <type_traits>
#include <vector>

#include "../common/lcm_receiver.h"
#include "../common/realtime.h"
#include "../common/udp.h"
#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "offset_diff_drive/link/bridge.h"
#include "offset_diff_drive/link/bridge_settings.h"
#include "ros_args.h"

namespace {

using odd::link::AxisCommand;
using odd::link::Mailboxes;

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

using odd::link::BridgeSettings;

// One flag per key of the schema (the key with dashes), collected as text and handed to the
// schema with the file's values, so that both are checked by the same code.
class Flags {
 public:
  explicit Flags(CLI::App& app) {
    for (const odd::config::FieldInfo& f : odd::link::bridgeSettingsSchema().fields()) {
      std::string flag = "--" + f.key;
      for (char& c : flag) c = c == '_' ? '-' : c;
      std::string help = f.doc;
      if (!f.unit.empty()) help += " [" + f.unit + "]";
      const std::string range = f.rangeText();
      if (!range.empty()) help += "; " + range;
      help += "; default " + f.default_text;
      values_.push_back({f.key, {}});
      CLI::Option* o = app.add_option(flag, values_.back().second, help);
      if (f.type.find("numbers") != std::string::npos) {
        o->expected(std::stoi(f.type));
      } else {
        o->expected(1);
      }
    }
  }
  /// The flags that were given.
  odd::link::FlagValues given() const {
    odd::link::FlagValues out;
    for (const auto& v : values_) {
      if (!v.second.empty()) out.push_back(v);
    }
    return out;
  }

 private:
  std::deque<std::pair<std::string, std::vector<std::string>>> values_;  // stable addresses
};

using odd::common::wallUsAt;

// What the real-time set-up achieved, read back from the kernel: the loop thread's and the
// process's memory lock.
struct RealtimeReport {
  bool locked = false, fifo = false;
  int priority = 0;
  std::string notes;
};

// The wall clock as the status line's prefix: "[2026-12-17 03:20:01.123]".
std::string timestamp() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  tm t{};
  localtime_r(&ts.tv_sec, &t);
  char buf[40];
  const std::size_t n = std::strftime(buf, sizeof buf, "[%Y-%m-%d %H:%M:%S", &t);
  std::snprintf(buf + n, sizeof buf - n, ".%03ld]", ts.tv_nsec / 1'000'000);
  return buf;
}

// Rejections counted by reason: their total, and those that occurred as ": short 2, bad_crc 1"
// (nothing when none did).
struct ByReason {
  long total = 0;
  std::string text;
};
ByReason byReason(std::initializer_list<std::pair<const char*, std::int64_t>> reasons) {
  ByReason out;
  for (const auto& [name, n] : reasons) {
    if (n == 0) continue;
    out.total += n;
    out.text += (out.text.empty() ? ": " : ", ") + std::string(name) + " " + std::to_string(n);
  }
  return out;
}

// One line of the bridge's health: the state, the link's counts (each rejection reason only
// when it occurred), the commands (so too), the timing.
void printStatus(const odd_lcm::bridge_status_t& m, const char* what) {
  const ByReason rejected = byReason({{"foreign", m.feedback_foreign},
                                      {"short", m.feedback_short},
                                      {"long", m.feedback_long},
                                      {"bad_magic", m.feedback_bad_magic},
                                      {"bad_version", m.feedback_bad_version},
                                      {"bad_length", m.feedback_bad_length},
                                      {"bad_crc", m.feedback_bad_crc},
                                      {"bad_value", m.feedback_bad_value},
                                      {"old_session", m.feedback_old_session},
                                      {"duplicate", m.feedback_duplicate},
                                      {"out_of_order", m.feedback_out_of_order}});
  const long bad_commands = m.commands_received - m.commands_accepted;
  const ByReason commands_rejected = byReason({{"nonfinite", m.commands_nonfinite},
                                               {"range", m.commands_range},
                                               {"bad_time", m.commands_bad_time},
                                               {"expired", m.commands_expired},
                                               {"duplicate", m.commands_duplicate},
                                               {"old", m.commands_old}});
  std::printf(
      "%s plc_bridge: %sstate %s (%s); sent %ld; feedback %ld, rejected %ld%s, unpublished %ld, "
      "missed periods %ld, sequence gaps %ld, late %ld, PLC sessions %ld; commands %ld "
      "accepted, %ld rejected%s; stale periods %ld, misses %ld; lateness us p50 %.0f p99 %.0f "
      "p99.9 %.0f max %.0f\n",
      timestamp().c_str(), what, odd::link::toString(static_cast<odd::link::BridgeState>(m.state)),
      m.reason.c_str(), long(m.frames_sent), long(m.feedback_received), rejected.total,
      rejected.text.c_str(), long(m.feedback_unpublished), long(m.feedback_missed_periods),
      long(m.feedback_sequence_gaps), long(m.feedback_late), long(m.plc_sessions),
      long(m.commands_accepted), bad_commands, commands_rejected.text.c_str(),
      long(m.stale_periods), long(m.deadline_misses), m.lateness_total_us[1],
      m.lateness_total_us[2], m.lateness_total_us[3], m.lateness_total_us[4]);
  std::fflush(stdout);
}

// LCM side: commands in (checked by the CommandFilter), feedback and status out.
class LcmSide {
 public:
  LcmSide(lcm::LCM& lcm, const BridgeSettings& o, Mailboxes& mail)
      : lcm_(lcm), in_(o.lcm_url, {o.channel_command}), o_(o), mail_(mail), filter_(o.loop) {
    if (!in_.kernelFiltered()) {
      std::fprintf(stderr, "plc_bridge: the kernel refused the LCM socket's channel filter\n");
    }
  }
  void onCommand(const odd_lcm::axis_command_t* m) {
    AxisCommand c;
    c.received_ns = odd::common::monotonicNs();
    c.stamp_ns = m->monotonic_ns;
    c.session = m->session;
    c.sequence = m->sequence;
    c.rate = {m->wheel_left, m->wheel_right, m->platform};
    c.enable = m->flags & odd_lcm::axis_command_t::FLAG_ENABLE;
    const bool reset = m->flags & odd_lcm::axis_command_t::FLAG_RESET;
    if (filter_.check(&c, reset, c.received_ns) == odd::link::CommandVerdict::kAccepted) {
      mail_.command.write(c);
    }
  }
  void publishFeedback(const odd::link::FeedbackSample& s) {
    odd_lcm::axis_feedback_t m;
    m.utime = wallUsAt(s.received_ns);
    m.monotonic_ns = s.received_ns;
    m.plc_session = s.frame.session;
    m.plc_sequence = s.frame.sequence;
    m.echo_session = s.frame.echo_session;
    m.echo_sequence = s.frame.echo_sequence;
    m.plc_timestamp_ns = static_cast<std::int64_t>(s.frame.timestamp_ns);
    m.plc_cycle = s.frame.cycle;
    m.latency_ms = s.latency_ms;
    for (int i = 0; i < 3; ++i) {
      m.position[i] = s.frame.position[i];
      m.velocity[i] = s.frame.velocity[i];
      m.torque[i] = s.frame.torque[i];
    }
    m.caster_valid = s.frame.flags & odd::link::kFeedbackCasterValid;
    m.caster_angle = m.caster_valid ? s.frame.caster_angle : std::nan("");
    m.status = s.frame.status;
    m.faults = s.frame.faults;
    lcm_.publish(o_.channel_feedback, &m);
  }
  odd_lcm::bridge_status_t publishStatus(const odd::link::BridgeStatus& s,
                                         const RealtimeReport& rt) {
    using odd::link::Receipt;
    using V = odd::link::CommandVerdict;
    odd_lcm::bridge_status_t m;
    m.utime = wallUsAt(s.time_ns);
    m.monotonic_ns = s.time_ns;
    m.state = static_cast<std::int8_t>(s.state);
    m.reason = s.reason;
    m.realtime = rt.fifo && rt.locked;
    m.priority = rt.priority;
    m.period_ms = o_.loop.period_ns * 1e-6;
    m.session = session_;
    m.plc_session = s.plc_session;
    m.plc_status = s.plc_status;
    m.plc_faults = s.plc_faults;
    const auto& k = s.counters;
    const auto& fb = k.feedback;
    m.frames_sent = k.frames_sent;
    m.feedback_received = fb.count(Receipt::kAccepted);
    m.feedback_unpublished = k.feedback_unpublished;
    m.plc_sessions = fb.sessions;
    m.feedback_sequence_gaps = fb.sequence_gaps;
    m.feedback_missed_periods = k.feedback_missed_periods;
    m.feedback_late = k.feedback_late;
    m.feedback_foreign = fb.count(Receipt::kForeign);
    m.feedback_short = fb.count(Receipt::kShort);
    m.feedback_long = fb.count(Receipt::kLong);
    m.feedback_bad_magic = fb.count(Receipt::kBadMagic);
    m.feedback_bad_version = fb.count(Receipt::kBadVersion);
    m.feedback_bad_length = fb.count(Receipt::kBadLength);
    m.feedback_bad_crc = fb.count(Receipt::kBadCrc);
    m.feedback_bad_value = fb.count(Receipt::kBadValue);
    m.feedback_old_session = fb.count(Receipt::kOldSession);
    m.feedback_duplicate = fb.count(Receipt::kDuplicate);
    m.feedback_out_of_order = fb.count(Receipt::kOutOfOrder);
    const odd::link::CommandCounters& c = filter_.counters();
    m.commands_received = 0;
    for (std::int64_t n : c.by_verdict) m.commands_received += n;
    m.commands_accepted = c.count(V::kAccepted);
    m.command_sessions = c.sessions;
    m.commands_nonfinite = c.count(V::kNonFinite);
    m.commands_range = c.count(V::kRange);
    m.commands_bad_time = c.count(V::kBadTime);
    m.commands_expired = c.count(V::kExpired);
    m.commands_duplicate = c.count(V::kDuplicate);
    m.commands_old = c.count(V::kOld);
    m.commands_overwritten = static_cast<std::int64_t>(mail_.command.overwritten());
    m.stale_periods = k.stale_periods;
    m.deadline_misses = k.deadline_misses;
    m.receive_capped_periods = k.receive_capped_periods;
    for (int i = 0; i < 5; ++i) {
      m.lateness_total_us[i] = s.lateness_total[i];
      m.lateness_second_us[i] = s.lateness_second[i];
    }
    lcm_.publish(o_.channel_status, &m);
    return m;
  }
  void setSession(std::uint32_t s) { session_ = s; }

  /// Until the loop is done: LCM commands in, every feedback frame and each status out; the
  /// status line every 10 s and on each change of state. Returns the exit code.
  int serve(const std::atomic<bool>& loop_done, const RealtimeReport& rt) {
    std::int64_t printed_ns = odd::common::monotonicNs();
    std::int8_t printed_state = -1;
    while (!loop_done) {
      receive(2);
      publishWaiting(rt);
      if (have_last_ && (last_.state != printed_state ||
                         last_.monotonic_ns - printed_ns >= 10'000'000'000)) {
        printStatus(last_, "");
        printed_ns = last_.monotonic_ns;
        printed_state = last_.state;
      }
    }
    return 0;
  }
  /// After the loop: what it handed over last, and the closing line.
  void drain(const RealtimeReport& rt) {
    publishWaiting(rt);
    printStatus(last_, "stopped: ");
  }

 private:
  // Waits up to timeout_ms for a command; one that does not decode as axis_command_t (another
  // type on the channel) is dropped. Either trouble is said once a second at most.
  void receive(int timeout_ms) {
    odd::common::LcmReceiver::Message m;
    const auto got = in_.receive(timeout_ms, &m);
    const int error = errno;
    if (got == odd::common::LcmReceiver::Result::kFailed) {
      if (sayNow(&failed_said_ns_)) {
        std::fprintf(stderr, "plc_bridge: LCM receive failed: %s\n", std::strerror(error));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));  // do not spin
      return;
    }
    if (got != odd::common::LcmReceiver::Result::kMessage) return;
    odd_lcm::axis_command_t c{};
    if (odd::common::LcmReceiver::decode(m, &c)) return onCommand(&c);
    ++undecodable_;
    if (sayNow(&undecodable_said_ns_)) {
      std::fprintf(stderr,
                   "plc_bridge: dropped a message on '%s' that is no axis_command_t "
                   "(%lld so far)\n",
                   o_.channel_command.c_str(), static_cast<long long>(undecodable_));
    }
  }
  // Whether a second has passed since *said_ns [CLOCK_MONOTONIC ns]; if so, now is the new one.
  static bool sayNow(std::int64_t* said_ns) {
    const std::int64_t now = odd::common::monotonicNs();
    if (*said_ns != 0 && now - *said_ns < 1'000'000'000) return false;
    *said_ns = now;
    return true;
  }

  void publishWaiting(const RealtimeReport& rt) {
    odd::link::FeedbackSample fb;
    while (mail_.feedback.pop(&fb)) publishFeedback(fb);
    odd::link::BridgeStatus st;
    if (mail_.status.read(&st)) {
      last_ = publishStatus(st, rt);
      have_last_ = true;
    }
  }

  lcm::LCM& lcm_;                // feedback and status out (it subscribes to nothing)
  odd::common::LcmReceiver in_;  // commands in
  std::int64_t undecodable_ = 0, undecodable_said_ns_ = 0, failed_said_ns_ = 0;
  const BridgeSettings& o_;
  Mailboxes& mail_;
  odd::link::CommandFilter filter_;
  std::uint32_t session_ = 0;
  odd_lcm::bridge_status_t last_{};
  bool have_last_ = false;
};

// The settings from --config and the flags; returns an exit code (0: run) and prints what a
// --help, --print-config or --print-schema asked for (*done: exit with the code at once).
int parseSettings(int argc, char** argv, BridgeSettings* out, bool* done) {
  std::string config;
  bool print_config = false, print_schema = false;
  CLI::App app{
      "plc_bridge: LCM axis commands to the PLC over UDP every period, feedback back "
      "(docs/plc_protocol.md, version 3). Every configuration key is also a flag; flags "
      "override the file; file and flags are checked alike."};
  app.name("plc_bridge");
  app.add_option("--config,-c", config, "YAML configuration (config/bridge.yaml)");
  app.add_flag("--print-config", print_config,
               "print the configuration in effect (file and flags) as YAML and exit");
  app.add_flag("--print-schema", print_schema,
               "print every key with its type, unit, range and default (Markdown) and exit");
  Flags flags(app);
  std::vector<std::string> args = odd::withoutRosArguments(argc, argv);
  std::reverse(args.begin(), args.end());  // CLI11 takes a vector in reverse order
  *done = true;
  try {
    app.parse(args);
    if (print_schema) {
      std::printf("%s", odd::link::bridgeSettingsSchema().markdown().c_str());
      return 0;
    }
    *out = odd::link::loadBridgeSettings(config, flags.given());
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const std::exception& e) {  // the schema's messages begin with "plc_bridge: "
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  if (print_config) {
    YAML::Emitter e;
    e << odd::link::bridgeSettingsSchema().toYaml(*out);
    std::printf("%s\n", e.c_str());
    return 0;
  }
  *done = false;
  return 0;
}

// mlockall and the PM QoS request, as cyclictest makes them; what was achieved goes into rt.
// Returns the /dev/cpu_dma_latency descriptor to hold until exit (-1: none).
int lockAndHoldLatency(const BridgeSettings& o, RealtimeReport* rt) {
  rt->locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (!rt->locked) {
    rt->notes += std::string("mlockall refused (") + std::strerror(errno) +
                 (errno == EPERM || errno == ENOMEM
                      ? ": needs root, CAP_IPC_LOCK or a higher RLIMIT_MEMLOCK"
                      : "") +
                 "); ";
  }
  // A PM QoS request that keeps the CPUs out of deep idle states, whose exit latency would
  // otherwise add to every wake-up. Released when the process exits.
  if (o.cpu_dma_latency_us < 0) return -1;
  int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  const std::int32_t v = o.cpu_dma_latency_us;
  if (fd < 0 || ::write(fd, &v, sizeof v) != static_cast<ssize_t>(sizeof v)) {
    rt->notes += std::string("/dev/cpu_dma_latency not set (") + std::strerror(errno) + "); ";
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  return fd;
}

// Keeps the calling (LCM) thread off the loop's CPU.
void avoidCpu(int cpu) {
  if (cpu < 0) return;
  cpu_set_t others;
  CPU_ZERO(&others);
  for (int c = 0; c < CPU_SETSIZE && c < static_cast<int>(std::thread::hardware_concurrency()); ++c) {
    if (c != cpu) CPU_SET(c, &others);
  }
  if (CPU_COUNT(&others) > 0) pthread_setaffinity_np(pthread_self(), sizeof others, &others);
}

void printStart(const BridgeSettings& o, std::uint32_t session, const RealtimeReport& rt,
                bool dma) {
  std::printf(
      "plc_bridge: PLC %s:%d, local %s:%d, period %.1f ms, LCM %s, session 0x%08x (protocol "
      "version %d)\n",
      o.plc_address.c_str(), o.plc_port, o.local_address.c_str(), o.local_port,
      o.loop.period_ns * 1e-6, o.lcm_url.c_str(), session, odd::link::kVersion);
  std::printf(
      "plc_bridge: real-time: SCHED_FIFO %s (priority %d read back), mlockall %s, "
      "cpu_dma_latency %s%s%s\n",
      rt.fifo ? "on" : "off", rt.priority, rt.locked ? "on" : "off",
      dma ? (std::to_string(o.cpu_dma_latency_us) + " us").c_str() : "off",
      rt.notes.empty() ? "" : "; ", rt.notes.c_str());
  if (!(rt.fifo && rt.locked)) std::printf("plc_bridge: warning: running best-effort\n");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // its lines as they come, also into a file
  BridgeSettings o;
  bool done = false;
  if (const int code = parseSettings(argc, argv, &o, &done); done) return code;
  odd::common::UdpSocket socket;
  sockaddr_in plc{};
  try {
    plc = odd::common::udpAddress(o.plc_address, o.plc_port);
    socket = odd::common::UdpSocket::bound(o.local_address, o.local_port);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_bridge: configuration error: %s\n", e.what());
    return 2;
  }
  lcm::LCM lcm(o.lcm_url);
  if (!lcm.good()) {
    std::fprintf(stderr, "plc_bridge: cannot open LCM at '%s'\n", o.lcm_url.c_str());
    return 1;
  }
  RealtimeReport rt;
  const int dma_fd = lockAndHoldLatency(o, &rt);
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  Mailboxes mail;
  std::optional<LcmSide> side;
  try {
    side.emplace(lcm, o, mail);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_bridge: cannot receive LCM at '%s': %s\n", o.lcm_url.c_str(),
                 e.what());
    return 1;
  }
  odd::link::BridgeMachine machine(o.loop, odd::link::randomSession());
  side->setSession(machine.session());
  odd::common::MonotonicClock clock;
  odd::common::UdpLink link =
      odd::common::UdpLink::toPeer(socket.fd(), plc);  // stamps: the latency
  std::atomic<bool> loop_done{false}, setup_done{false}, setup_ok{true};
  std::thread loop([&] {
    const odd::common::ThreadReport thread_rt = odd::common::setUpThread(o.priority, o.cpu);
    rt.fifo = thread_rt.fifo;
    rt.priority = thread_rt.priority;
    rt.notes += thread_rt.notes;
    setup_ok = (rt.fifo && rt.locked) || o.realtime != "required";
    setup_done = true;
    if (setup_ok) odd::link::runBridgeLoop(machine, clock, link, mail, g_stop, o.loop.period_ns);
    loop_done = true;
  });
  while (!setup_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  avoidCpu(o.cpu);
  printStart(o, machine.session(), rt, dma_fd >= 0);
  if (!setup_ok) {
    std::fprintf(stderr, "plc_bridge: real-time set-up required but not achieved; exiting\n");
    loop.join();
    return 1;
  }
  const int code = side->serve(loop_done, rt);
  loop.join();
  side->drain(rt);
  if (dma_fd >= 0) ::close(dma_fd);
  return code;
}
