// plc_bridge: LCM axis commands -> one UDP frame to the PLC every period; PLC feedback -> LCM.
// The loop (src/core/bridge.cpp) runs in its own thread with absolute deadlines, SCHED_FIFO and
// locked memory where permitted; LCM is handled on the main thread and handed over lock-free.
#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <lcm/lcm-cpp.hpp>
#include <thread>

#include "odd_lcm/axis_command_t.hpp"
#include "odd_lcm/axis_feedback_t.hpp"
#include "odd_lcm/bridge_status_t.hpp"
#include "offset_diff_drive/link/bridge.h"
#include "udp.h"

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
  int priority = 80, cpu = -1;
  int cpu_dma_latency_us = 0;  // written to /dev/cpu_dma_latency (-1: leave the idle states alone)
  std::string realtime = "best_effort";
  std::string channel_command = "ODD_AXIS_COMMAND", channel_feedback = "ODD_AXIS_FEEDBACK",
              channel_status = "ODD_BRIDGE_STATUS";
};

void loadYaml(const std::string& file, Options& o) {
  const YAML::Node y = YAML::LoadFile(file);
  static const char* known[] = {"plc_address",       "plc_port",
                                "local_address",     "local_port",
                                "lcm_url",           "period_ms",
                                "command_timeout",   "feedback_timeout",
                                "plc_timeout",       "deceleration",
                                "axis_limits",       "stop_periods",
                                "priority",          "cpu",
                                "realtime",          "channel_command",
                                "channel_feedback",  "channel_status",
                                "cpu_dma_latency_us"};
  for (const auto& kv : y) {
    const std::string k = kv.first.as<std::string>();
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    if (!ok) throw std::invalid_argument(file + ": unknown key '" + k + "'");
  }
  auto get = [&](const char* k, auto& v) {
    if (y[k]) v = y[k].as<std::decay_t<decltype(v)>>();
  };
  get("plc_address", o.plc_address);
  get("plc_port", o.plc_port);
  get("local_address", o.local_address);
  get("local_port", o.local_port);
  get("lcm_url", o.lcm_url);
  get("period_ms", o.period_ms);
  get("command_timeout", o.core.command_timeout);
  get("feedback_timeout", o.core.feedback_timeout);
  get("plc_timeout", o.core.plc_timeout);
  get("deceleration", o.core.deceleration);
  get("stop_periods", o.core.stop_periods);
  get("priority", o.priority);
  get("cpu", o.cpu);
  get("cpu_dma_latency_us", o.cpu_dma_latency_us);
  get("realtime", o.realtime);
  get("channel_command", o.channel_command);
  get("channel_feedback", o.channel_feedback);
  get("channel_status", o.channel_status);
  if (y["axis_limits"]) {
    const auto v = y["axis_limits"].as<std::vector<double>>();
    if (v.size() != 3) throw std::invalid_argument(file + ": 'axis_limits' needs 3 values");
    for (int i = 0; i < 3; ++i) o.core.axis_limit[i] = v[i];
  }
}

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
    const int on = 1;  // kernel receive timestamps, for the feedback latency
    timestamps_ = ::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) == 0;
  }
  void send(const std::uint8_t* d, std::size_t n) override {
    ::sendto(fd_, d, n, MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&plc_), sizeof plc_);
  }
  std::size_t receive(std::uint8_t* buf, std::size_t cap, bool* from_peer,
                      std::int64_t* arrival_ns) override {
    sockaddr_in from{};
    iovec iov{buf, cap};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = timestamps_ ? control : nullptr;
    msg.msg_controllen = timestamps_ ? sizeof control : 0;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n <= 0) return 0;
    *from_peer = odd::udp::same(from, plc_);
    const std::int64_t mono = odd::udp::monotonicNs();
    *arrival_ns = mono;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        // The stamp is CLOCK_REALTIME: move it to CLOCK_MONOTONIC by the clocks' offset now.
        timespec stamp, real;
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        clock_gettime(CLOCK_REALTIME, &real);
        const std::int64_t age =
            (real.tv_sec - stamp.tv_sec) * 1'000'000'000LL + (real.tv_nsec - stamp.tv_nsec);
        if (age >= 0) *arrival_ns = mono - age;
      }
    }
    return static_cast<std::size_t>(n);
  }

 private:
  int fd_;
  sockaddr_in plc_;
  bool timestamps_ = false;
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

// LCM side: commands in, feedback and status out.
class LcmSide {
 public:
  LcmSide(lcm::LCM& lcm, const Options& o, Mailboxes& mail) : lcm_(lcm), o_(o), mail_(mail) {
    lcm_.subscribe(o.channel_command, &LcmSide::onCommand, this);
  }
  void onCommand(const lcm::ReceiveBuffer*, const std::string&, const odd_lcm::axis_command_t* m) {
    AxisCommand c;
    c.received_ns = odd::udp::monotonicNs();
    c.sequence = m->sequence;
    c.rate = {m->wheel_left, m->wheel_right, m->platform};
    c.enable = m->flags & odd_lcm::axis_command_t::FLAG_ENABLE;
    c.reset = m->flags & odd_lcm::axis_command_t::FLAG_RESET;
    mail_.command.write(c);
  }
  void publishFeedback(const odd::bridge::FeedbackSample& s) {
    odd_lcm::axis_feedback_t m;
    m.utime = s.received_ns / 1000;
    m.plc_timestamp_ns = static_cast<std::int64_t>(s.frame.timestamp_ns);
    m.plc_cycle = static_cast<std::int32_t>(s.frame.cycle);
    m.plc_sequence = static_cast<std::int32_t>(s.frame.sequence);
    m.echo_sequence = static_cast<std::int32_t>(s.frame.echo_sequence);
    m.latency_ms = s.latency_ms;
    for (int i = 0; i < 3; ++i) {
      m.position[i] = s.frame.position[i];
      m.velocity[i] = s.frame.velocity[i];
      m.torque[i] = s.frame.torque[i];
    }
    m.caster_angle = s.frame.caster_angle;
    m.caster_valid = s.frame.flags & odd::plc::kFeedbackCasterValid;
    m.status = static_cast<std::int32_t>(s.frame.status);
    m.faults = static_cast<std::int32_t>(s.frame.faults);
    lcm_.publish(o_.channel_feedback, &m);
  }
  odd_lcm::bridge_status_t publishStatus(const odd::bridge::Status& s, const RealtimeReport& rt) {
    odd_lcm::bridge_status_t m;
    m.utime = s.time_ns / 1000;
    m.state = static_cast<std::int8_t>(s.state);
    m.reason = s.reason;
    m.realtime = rt.fifo && rt.locked;
    m.priority = rt.priority;
    m.period_ms = o_.period_ms;
    const auto& k = s.counters;
    m.frames_sent = k.frames_sent;
    m.feedback_received = k.feedback_received;
    m.feedback_lost = k.feedback_lost;
    m.feedback_late = k.feedback_late;
    m.feedback_invalid = k.feedback_invalid;
    m.feedback_duplicate = k.feedback_duplicate;
    m.feedback_out_of_order = k.feedback_out_of_order;
    m.foreign_frames = k.foreign_frames;
    m.stale_periods = k.stale_periods;
    m.rejected_commands = k.rejected_commands;
    m.deadline_misses = k.deadline_misses;
    for (int i = 0; i < 5; ++i) {
      m.lateness_total_us[i] = s.lateness_total[i];
      m.lateness_second_us[i] = s.lateness_second[i];
    }
    lcm_.publish(o_.channel_status, &m);
    return m;
  }

 private:
  lcm::LCM& lcm_;
  const Options& o_;
  Mailboxes& mail_;
};

void printStatus(const odd_lcm::bridge_status_t& m, const char* prefix) {
  std::printf(
      "%sstate %s (%s); sent %ld, feedback %ld (lost %ld, late %ld, invalid %ld, duplicate %ld, "
      "out of order %ld), foreign %ld, stale periods %ld, rejected %ld, misses %ld; lateness us "
      "p50 %.0f p99 %.0f p99.9 %.0f max %.0f\n",
      prefix, odd::bridge::toString(static_cast<odd::bridge::State>(m.state)), m.reason.c_str(),
      static_cast<long>(m.frames_sent), static_cast<long>(m.feedback_received),
      static_cast<long>(m.feedback_lost), static_cast<long>(m.feedback_late),
      static_cast<long>(m.feedback_invalid), static_cast<long>(m.feedback_duplicate),
      static_cast<long>(m.feedback_out_of_order), static_cast<long>(m.foreign_frames),
      static_cast<long>(m.stale_periods), static_cast<long>(m.rejected_commands),
      static_cast<long>(m.deadline_misses), m.lateness_total_us[1], m.lateness_total_us[2],
      m.lateness_total_us[3], m.lateness_total_us[4]);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"plc_bridge: LCM axis commands to the PLC over UDP every period, feedback back"};
  app.add_option("--config,-c", o.config, "YAML configuration (config/bridge.yaml)");
  // Flags override the file: parse once for --config, load it, then parse again.
  std::string plc_address, local_address, lcm_url, realtime;
  int plc_port = -1, local_port = -1, priority = -1, cpu = -2;
  double period_ms = -1, command_timeout = -1, feedback_timeout = -1, deceleration = -1;
  app.add_option("--plc-address", plc_address, "PLC IPv4 address");
  app.add_option("--plc-port", plc_port, "PLC UDP port");
  app.add_option("--local-address", local_address, "own IPv4 address to bind");
  app.add_option("--local-port", local_port, "own UDP port");
  app.add_option("--lcm-url", lcm_url, "LCM provider URL");
  app.add_option("--period-ms", period_ms, "command period [ms]");
  app.add_option("--command-timeout", command_timeout, "stale command timeout [s]");
  app.add_option("--feedback-timeout", feedback_timeout, "feedback timeout [s]");
  app.add_option("--deceleration", deceleration, "ramp to zero on a stale command [rad/s^2]");
  app.add_option("--priority", priority, "SCHED_FIFO priority");
  app.add_option("--cpu", cpu, "CPU to pin the loop to (-1: none)");
  app.add_option("--realtime", realtime, "required or best_effort")
      ->check(CLI::IsMember({"required", "best_effort"}));
  CLI11_PARSE(app, argc, argv);
  try {
    if (!o.config.empty()) loadYaml(o.config, o);
  } catch (const YAML::Exception& e) {
    std::fprintf(stderr, "plc_bridge: configuration error: %s: %s\n", o.config.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plc_bridge: configuration error: %s\n", e.what());
    return 2;
  }
  if (!plc_address.empty()) o.plc_address = plc_address;
  if (!local_address.empty()) o.local_address = local_address;
  if (!lcm_url.empty()) o.lcm_url = lcm_url;
  if (!realtime.empty()) o.realtime = realtime;
  if (plc_port >= 0) o.plc_port = plc_port;
  if (local_port >= 0) o.local_port = local_port;
  if (priority >= 0) o.priority = priority;
  if (cpu >= -1) o.cpu = cpu;
  if (period_ms > 0) o.period_ms = period_ms;
  if (command_timeout > 0) o.core.command_timeout = command_timeout;
  if (feedback_timeout > 0) o.core.feedback_timeout = feedback_timeout;
  if (deceleration > 0) o.core.deceleration = deceleration;
  o.core.period_ns = static_cast<std::int64_t>(o.period_ms * 1e6);

  int fd = -1;
  sockaddr_in plc{};
  try {
    if (o.realtime != "required" && o.realtime != "best_effort") {
      throw std::invalid_argument("'realtime' must be required or best_effort");
    }
    if (!(o.priority >= 1 && o.priority <= 99))
      throw std::invalid_argument("'priority' must be 1..99");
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
  odd::bridge::Core core(o.core);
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
  std::printf("plc_bridge: PLC %s:%d, local %s:%d, period %.1f ms, LCM %s\n", o.plc_address.c_str(),
              o.plc_port, o.local_address.c_str(), o.local_port, o.period_ms, o.lcm_url.c_str());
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
