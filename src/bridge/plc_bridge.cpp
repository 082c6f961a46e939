// plc_bridge: LCM axis commands -> one UDP frame to the PLC every period; PLC feedback -> LCM.
// The loop (src/link/bridge.cpp) runs in its own thread with absolute deadlines, SCHED_FIFO and
// locked memory where permitted; LCM is handled on the main thread and handed over lock-free.
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <thread>
#include <type_traits>
#include <vector>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "offset_diff_drive/link/bridge.h"
#include "ros_args.h"
#include "../common/udp.h"

namespace {

using odd::bridge::AxisCommand;
using odd::bridge::Mailboxes;

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

struct Options {
  std::string config;
  std::string plc_address = "127.0.0.1", local_address = "127.0.0.1";
  int plc_port = 30001, local_port = 30002;
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  double period_ms = 4.0;
  odd::bridge::Config core;
  std::vector<double> axis_limits{30.0, 30.0, 6.0};
  int priority = 80, cpu = -1;
  int cpu_dma_latency_us = 0;  // written to /dev/cpu_dma_latency (-1: leave the idle states alone)
  std::string realtime = "best_effort";
  std::string channel_command = "ODD_AXIS_COMMAND", channel_feedback = "ODD_AXIS_FEEDBACK",
              channel_status = "ODD_BRIDGE_STATUS";
};

// Every configuration key, once: its YAML name, its flag (the name with dashes) and its field.
// The file is read first; flags given on the command line then override it.
class Settings {
 public:
  explicit Settings(CLI::App& app) : app_(app) {}

  template <typename T>
  void add(const char* key, T* field, const std::string& help) {
    std::string flag = std::string("--") + key;
    for (char& c : flag) c = c == '_' ? '-' : c;
    CLI::Option* o = app_.add_option(flag, *field, help);
    if constexpr (std::is_same_v<T, std::vector<double>>) o->expected(3);
    keys_.push_back({key, [field](const YAML::Node& n) { *field = n.as<T>(); },
                     [field](YAML::Emitter& e) { e << *field; }});
  }

  void loadYaml(const std::string& file) {
    YAML::Node y;
    try {
      y = YAML::LoadFile(file);
    } catch (const YAML::Exception& e) {
      throw std::invalid_argument(file + ": " + e.what());
    }
    if (!y.IsMap()) throw std::invalid_argument(file + ": not a map of keys");
    for (const auto& kv : y) {
      const std::string k = kv.first.as<std::string>();
      const auto it = std::find_if(keys_.begin(), keys_.end(), [&](const Key& x) { return k == x.name; });
      if (it == keys_.end()) throw std::invalid_argument(file + ": unknown key '" + k + "'");
      try {
        it->load(kv.second);
      } catch (const YAML::Exception&) {
        throw std::invalid_argument(file + ": '" + k + "' has the wrong type: " +
                                    YAML::Dump(kv.second));
      }
    }
  }

  std::string dump() const {
    YAML::Emitter e;
    e.SetDoublePrecision(12);
    e << YAML::BeginMap;
    for (const Key& k : keys_) {
      e << YAML::Key << k.name << YAML::Value << YAML::Flow;
      k.dump(e);
    }
    e << YAML::EndMap;
    return e.c_str();
  }

 private:
  struct Key {
    const char* name;
    std::function<void(const YAML::Node&)> load;
    std::function<void(YAML::Emitter&)> dump;
  };
  CLI::App& app_;
  std::vector<Key> keys_;
};

void addSettings(Settings& s, Options& o) {
  s.add("plc_address", &o.plc_address, "PLC IPv4 address (or plc_emulator / physics_node)");
  s.add("plc_port", &o.plc_port, "PLC UDP port; the PLC answers from it");
  s.add("local_address", &o.local_address, "own IPv4 address to bind");
  s.add("local_port", &o.local_port, "own UDP port; the PLC answers to it");
  s.add("lcm_url", &o.lcm_url, "LCM provider URL");
  s.add("period_ms", &o.period_ms, "command period [ms]");
  s.add("command_timeout", &o.core.command_timeout,
        "[s] a command older than this is stale: ramp to zero, drives kept enabled");
  s.add("feedback_timeout", &o.core.feedback_timeout,
        "[s] no valid feedback for this long: fault (ramp, then disabled; latched)");
  s.add("plc_timeout", &o.core.plc_timeout,
        "[s] sent in every frame: the PLC stops the axes without frames for this long");
  s.add("deceleration", &o.core.deceleration, "[rad/s^2] of the fastest axis in every ramp");
  s.add("axis_limits", &o.axis_limits, "[rad/s] left, right, platform: commands beyond are rejected");
  s.add("stop_periods", &o.core.stop_periods,
        "zero frames at least before the disable frame on SIGINT/SIGTERM");
  s.add("standstill_velocity", &o.core.standstill_velocity,
        "[rad/s] every measured axis rate below this: at rest, a category 1 stop disables");
  s.add("standstill_timeout", &o.core.standstill_timeout,
        "[s] a category 1 stop disables this long into its hold at zero even if not at rest");
  s.add("priority", &o.priority, "SCHED_FIFO priority of the loop (1..99)");
  s.add("cpu", &o.cpu, "CPU to pin the loop to (-1: none)");
  s.add("cpu_dma_latency_us", &o.cpu_dma_latency_us,
        "PM QoS request on /dev/cpu_dma_latency [us], as cyclictest makes (-1: none)");
  s.add("realtime", &o.realtime, "required (refuse to run without SCHED_FIFO and mlockall) or "
                                 "best_effort (warn and run)");
  s.add("channel_command", &o.channel_command, "LCM channel of axis_command_t (in)");
  s.add("channel_feedback", &o.channel_feedback, "LCM channel of axis_feedback_t (out)");
  s.add("channel_status", &o.channel_status, "LCM channel of bridge_status_t (out)");
}

// The --config value, read before the flags are parsed (so that flags override the file).
std::string configFile(const std::vector<std::string>& reversed) {
  for (size_t i = reversed.size(); i-- > 0;) {
    const std::string& a = reversed[i];
    if ((a == "--config" || a == "-c") && i > 0) return reversed[i - 1];
    if (a.rfind("--config=", 0) == 0) return a.substr(9);
  }
  return "";
}

using odd::clocks::wallUsAt;

class RealClock : public odd::bridge::Clock {
 public:
  std::int64_t now() override { return odd::udp::monotonicNs(); }
  void sleepUntil(std::int64_t t) override {
    timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

class UdpLink : public odd::bridge::Link {
 public:
  UdpLink(int fd, const sockaddr_in& plc) : fd_(fd), plc_(plc) {
    odd::udp::enableReceiveTimestamps(fd_);  // for the feedback latency
  }
  void send(const std::uint8_t* d, std::size_t n) override {
    ::sendto(fd_, d, n, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&plc_), sizeof plc_);
  }
  bool receive(std::uint8_t* buf, std::size_t cap, std::size_t* size, bool* from_peer,
               std::int64_t* arrival_ns) override {
    sockaddr_in from{};
    const ssize_t n = odd::udp::receive(fd_, buf, cap, &from, arrival_ns);
    if (n < 0) return false;
    // A datagram longer than the buffer is cut to it; it is then still longer than any frame.
    *size = static_cast<std::size_t>(n);
    *from_peer = odd::udp::same(from, plc_);
    return true;
  }

 private:
  int fd_;
  sockaddr_in plc_;
};

// What the real-time set-up achieved, read back from the kernel.
struct RealtimeReport {
  bool locked = false, fifo = false;
  int priority = 0;
  std::string notes;
};

// Runs in the loop thread before the loop: SCHED_FIFO, affinity, a pre-faulted stack.
RealtimeReport setUpThread(const Options& o) {
  RealtimeReport r;
  sched_param sp{};
  sp.sched_priority = o.priority;
  if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp)) {
    r.notes += std::string("SCHED_FIFO ") + std::to_string(o.priority) + " refused (" +
               std::strerror(e) + (e == EPERM ? ": needs root or CAP_SYS_NICE" : "") + "); ";
  }
  int policy = 0;
  pthread_getschedparam(pthread_self(), &policy, &sp);
  r.fifo = policy == SCHED_FIFO;
  r.priority = r.fifo ? sp.sched_priority : 0;
  if (o.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(o.cpu, &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set)) {
      r.notes +=
          "affinity to CPU " + std::to_string(o.cpu) + " refused (" + std::strerror(e) + "); ";
    }
  }
  // Touch the stack the loop will use, so that it does not fault pages in later.
  volatile std::uint8_t stack[256 * 1024];
  for (std::size_t i = 0; i < sizeof stack; i += 4096) stack[i] = 0;
  return r;
}

// LCM side: commands in (checked by the CommandFilter), feedback and status out.
class LcmSide {
 public:
  LcmSide(lcm::LCM& lcm, const Options& o, Mailboxes& mail)
      : lcm_(lcm), o_(o), mail_(mail), filter_(o.core) {
    lcm_.subscribe(o.channel_command, &LcmSide::onCommand, this);
  }
  void onCommand(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::axis_command_t* m) {
    AxisCommand c;
    c.received_ns = odd::udp::monotonicNs();
    c.stamp_ns = m->monotonic_ns;
    c.session = m->session;
    c.sequence = m->sequence;
    c.rate = {m->wheel_left, m->wheel_right, m->platform};
    c.enable = m->flags & odd_lcm::axis_command_t::FLAG_ENABLE;
    const bool reset = m->flags & odd_lcm::axis_command_t::FLAG_RESET;
    if (filter_.check(&c, reset, c.received_ns) == odd::bridge::CommandVerdict::kAccepted) {
      mail_.command.write(c);
    }
  }
  void publishFeedback(const odd::bridge::FeedbackSample& s) {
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
    m.caster_valid = s.frame.flags & odd::plc::kFeedbackCasterValid;
    m.caster_angle = m.caster_valid ? s.frame.caster_angle : std::nan("");
    m.status = s.frame.status;
    m.faults = s.frame.faults;
    lcm_.publish(o_.channel_feedback, &m);
  }
  odd_lcm::bridge_status_t publishStatus(const odd::bridge::Status& s, const RealtimeReport& rt) {
    using odd::plc::Receipt;
    using V = odd::bridge::CommandVerdict;
    odd_lcm::bridge_status_t m;
    m.utime = wallUsAt(s.time_ns);
    m.monotonic_ns = s.time_ns;
    m.state = static_cast<std::int8_t>(s.state);
    m.reason = s.reason;
    m.realtime = rt.fifo && rt.locked;
    m.priority = rt.priority;
    m.period_ms = o_.period_ms;
    m.session = session_;
    m.plc_session = s.plc_session;
    m.plc_status = s.plc_status;
    m.plc_faults = s.plc_faults;
    const auto& k = s.counters;
    const auto& fb = k.feedback;
    m.frames_sent = k.frames_sent;
    m.feedback_received = fb.count(Receipt::kAccepted);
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
    const odd::bridge::CommandCounters& c = filter_.counters();
    m.commands_received = 0;
    for (std::int64_t n : c.by_verdict) m.commands_received += n;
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

 private:
  lcm::LCM& lcm_;
  const Options& o_;
  Mailboxes& mail_;
  odd::bridge::CommandFilter filter_;
  std::uint32_t session_ = 0;
};

void printStatus(const odd_lcm::bridge_status_t& m, const char* prefix) {
  const long rejected = m.feedback_foreign + m.feedback_short + m.feedback_long +
                        m.feedback_bad_magic + m.feedback_bad_version + m.feedback_bad_length +
                        m.feedback_bad_crc + m.feedback_bad_value + m.feedback_old_session +
                        m.feedback_duplicate + m.feedback_out_of_order;
  const long bad_commands = m.commands_nonfinite + m.commands_range + m.commands_bad_time +
                            m.commands_expired + m.commands_duplicate + m.commands_old;
  std::printf(
      "%sstate %s (%s); sent %ld; feedback %ld, rejected %ld (foreign %ld, short %ld, long %ld, "
      "bad magic %ld, version %ld, length %ld, CRC %ld, value %ld, old session %ld, duplicate "
      "%ld, out of order %ld), missed periods %ld, sequence gaps %ld, late %ld, PLC sessions "
      "%ld; commands %ld, rejected %ld; stale periods %ld, misses %ld; lateness us p50 %.0f p99 "
      "%.0f p99.9 %.0f max %.0f\n",
      prefix, odd::bridge::toString(static_cast<odd::bridge::State>(m.state)), m.reason.c_str(),
      long(m.frames_sent), long(m.feedback_received), rejected, long(m.feedback_foreign),
      long(m.feedback_short), long(m.feedback_long), long(m.feedback_bad_magic),
      long(m.feedback_bad_version), long(m.feedback_bad_length), long(m.feedback_bad_crc),
      long(m.feedback_bad_value), long(m.feedback_old_session), long(m.feedback_duplicate),
      long(m.feedback_out_of_order), long(m.feedback_missed_periods),
      long(m.feedback_sequence_gaps), long(m.feedback_late), long(m.plc_sessions),
      long(m.commands_received), bad_commands, long(m.stale_periods), long(m.deadline_misses),
      m.lateness_total_us[1], m.lateness_total_us[2], m.lateness_total_us[3],
      m.lateness_total_us[4]);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  bool print_config = false;
  CLI::App app{
      "plc_bridge: LCM axis commands to the PLC over UDP every period, feedback back "
      "(docs/plc_protocol.md). Every configuration key is also a flag; flags override the file."};
  app.name("plc_bridge");
  app.add_option("--config,-c", o.config, "YAML configuration (config/bridge.yaml)");
  app.add_flag("--print-config", print_config,
               "print the configuration in effect (file and flags) as YAML and exit");
  Settings settings(app);
  addSettings(settings, o);
  std::vector<std::string> args = odd::withoutRosArguments(argc, argv);
  std::reverse(args.begin(), args.end());  // CLI11 takes a vector in reverse order
  try {
    const std::string file = configFile(args);
    if (!file.empty()) settings.loadYaml(file);
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_bridge: configuration error: %s\n", e.what());
    return 2;
  }
  if (print_config) {
    std::printf("%s\n", settings.dump().c_str());
    return 0;
  }
  o.core.period_ns = static_cast<std::int64_t>(o.period_ms * 1e6);

  int fd = -1;
  sockaddr_in plc{};
  try {
    if (o.realtime != "required" && o.realtime != "best_effort") {
      throw std::invalid_argument("'realtime' must be required or best_effort, got '" +
                                  o.realtime + "'");
    }
    if (!(o.priority >= 1 && o.priority <= 99))
      throw std::invalid_argument("'priority' must be 1..99");
    if (o.axis_limits.size() != 3) throw std::invalid_argument("'axis_limits' needs 3 values");
    for (int i = 0; i < 3; ++i) o.core.axis_limit[i] = o.axis_limits[i];
    o.core.validate();
    plc = odd::udp::address(o.plc_address, o.plc_port);
    fd = odd::udp::bind(o.local_address, o.local_port);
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
  rt.locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  if (!rt.locked) {
    rt.notes += std::string("mlockall refused (") + std::strerror(errno) +
                (errno == EPERM || errno == ENOMEM ? ": needs root, CAP_IPC_LOCK or a higher "
                                                     "RLIMIT_MEMLOCK"
                                                   : "") +
                "); ";
  }
  // Like cyclictest: hold a PM QoS request that keeps the CPUs out of deep idle states, whose
  // exit latency would otherwise add to every wake-up. Released when the process exits.
  int dma_fd = -1;
  if (o.cpu_dma_latency_us >= 0) {
    dma_fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
    const std::int32_t v = o.cpu_dma_latency_us;
    if (dma_fd < 0 || ::write(dma_fd, &v, sizeof v) != static_cast<ssize_t>(sizeof v)) {
      rt.notes += std::string("/dev/cpu_dma_latency not set (") + std::strerror(errno) + "); ";
      if (dma_fd >= 0) ::close(dma_fd);
      dma_fd = -1;
    }
  }
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  Mailboxes mail;
  LcmSide side(lcm, o, mail);
  odd::bridge::Core core(o.core, odd::plc::randomSession());
  side.setSession(core.session());
  RealClock clock;
  UdpLink link(fd, plc);
  std::atomic<bool> loop_done{false}, setup_done{false}, setup_ok{true};
  std::thread loop([&] {
    const RealtimeReport thread_rt = setUpThread(o);
    rt.fifo = thread_rt.fifo;
    rt.priority = thread_rt.priority;
    rt.notes += thread_rt.notes;
    const bool ok = rt.fifo && rt.locked;
    setup_ok = ok || o.realtime != "required";
    setup_done = true;
    if (setup_ok) odd::bridge::runLoop(core, clock, link, mail, g_stop, o.core.period_ns);
    loop_done = true;
  });
  while (!setup_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (o.cpu >= 0) {  // keep this (LCM) thread off the loop's CPU
    cpu_set_t others;
    CPU_ZERO(&others);
    for (int c = 0; c < CPU_SETSIZE && c < static_cast<int>(std::thread::hardware_concurrency());
         ++c) {
      if (c != o.cpu) CPU_SET(c, &others);
    }
    if (CPU_COUNT(&others) > 0) pthread_setaffinity_np(pthread_self(), sizeof others, &others);
  }
  std::printf(
      "plc_bridge: PLC %s:%d, local %s:%d, period %.1f ms, LCM %s, session 0x%08x (protocol "
      "version %d)\n",
      o.plc_address.c_str(), o.plc_port, o.local_address.c_str(), o.local_port, o.period_ms,
      o.lcm_url.c_str(), core.session(), odd::plc::kVersion);
  std::printf(
      "plc_bridge: real-time: SCHED_FIFO %s (priority %d read back), mlockall %s, "
      "cpu_dma_latency %s%s%s\n",
      rt.fifo ? "on" : "off", rt.priority, rt.locked ? "on" : "off",
      dma_fd >= 0 ? (std::to_string(o.cpu_dma_latency_us) + " us").c_str() : "off",
      rt.notes.empty() ? "" : "; ", rt.notes.c_str());
  if (!setup_ok) {
    std::fprintf(stderr, "plc_bridge: real-time set-up required but not achieved; exiting\n");
    loop.join();
    return 1;
  }
  if (!(rt.fifo && rt.locked)) std::printf("plc_bridge: warning: running best-effort\n");
  std::fflush(stdout);

  odd::bridge::FeedbackSample fb;
  odd::bridge::Status st;
  odd_lcm::bridge_status_t last{};
  int seconds = 0;
  while (!loop_done) {
    lcm.handleTimeout(2);
    while (mail.feedback.read(&fb)) side.publishFeedback(fb);
    if (mail.status.read(&st)) {
      last = side.publishStatus(st, rt);
      if (++seconds % 10 == 0) printStatus(last, "plc_bridge: ");
    }
  }
  loop.join();
  while (mail.feedback.read(&fb)) side.publishFeedback(fb);
  if (mail.status.read(&st)) last = side.publishStatus(st, rt);
  printStatus(last, "plc_bridge: stopped: ");
  ::close(fd);
  if (dma_fd >= 0) ::close(dma_fd);
  return 0;
}
