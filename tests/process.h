// Child processes for the cross-process tests: started with posix_spawn, output to a log file,
// stopped (SIGINT, then SIGKILL) by the destructor if still running, so that a failing test
// leaves nothing behind; and stopped the same way when the test itself is stopped by SIGTERM,
// SIGHUP or SIGINT (a timeout, a kill, Ctrl-C), which runs no destructor: an interrupted
// test_node_params had left a drive_node and a roscore running.
#pragma once

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace odd::test {

inline std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace detail {

// The process groups of the children running, for the signal handler (lock-free atomics, so
// that it may read them). A test running more at once leaves the rest to their destructors.
constexpr int kMaxChildren = 64;
static_assert(std::atomic<pid_t>::is_always_lock_free);
inline std::atomic<pid_t> g_children[kMaxChildren];
constexpr int kStopSignals[] = {SIGTERM, SIGHUP, SIGINT};

inline void remember(pid_t pid) {
  for (auto& slot : g_children) {
    pid_t none = 0;
    if (slot.compare_exchange_strong(none, pid)) return;
  }
}

inline void forget(pid_t pid) {
  for (auto& slot : g_children) {
    pid_t same = pid;
    if (slot.compare_exchange_strong(same, 0)) return;
  }
}

// What ~Process does for every child, with only async-signal-safe calls (kill, waitpid,
// nanosleep), then the signal's default action, so the test still dies of it. SIGKILL comes
// after 1.5 s, not 5: rostest follows a timed-out test's SIGTERM with SIGKILL 2 s later.
inline void stopChildrenAndDie(int sig) {
  for (auto& slot : g_children) {
    if (const pid_t pid = slot.load(); pid > 0) ::kill(-pid, SIGINT);
  }
  for (int i = 0; i < 150; ++i) {
    bool running = false;
    for (auto& slot : g_children) {
      const pid_t pid = slot.load();
      if (pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0) running = true;
    }
    if (!running) break;
    const timespec ten_ms{0, 10'000'000};
    ::nanosleep(&ten_ms, nullptr);
  }
  for (auto& slot : g_children) {
    if (const pid_t pid = slot.load(); pid > 0) ::kill(-pid, SIGKILL);
  }
  ::signal(sig, SIG_DFL);
  ::raise(sig);  // delivered once the handler returns
}

inline sigset_t stopSignals() {
  sigset_t set;
  sigemptyset(&set);
  for (const int sig : kStopSignals) sigaddset(&set, sig);
  return set;
}

// Installed once, for each of SIGTERM, SIGHUP and SIGINT the test has left at its default (a
// node's own handlers are kept: roscpp's SIGINT, and an ignored SIGHUP under nohup).
inline void stopChildrenOnSignals() {
  static const bool installed = [] {
    for (const int sig : kStopSignals) {
      struct sigaction now {};
      if (::sigaction(sig, nullptr, &now) == 0 && now.sa_handler == SIG_DFL) {
        struct sigaction sa {};
        sa.sa_handler = stopChildrenAndDie;
        sa.sa_mask = stopSignals();  // one at a time
        ::sigaction(sig, &sa, nullptr);
      }
    }
    return true;
  }();
  (void)installed;
}

}  // namespace detail

class Process {
 public:
  /// Starts args[0] (a path, or a name looked up on the PATH) with its output in `log`.
  Process(std::vector<std::string> args, const std::string& log) : log_(log) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setpgroup(&attr, 0);  // its own group (below): kill its children too
    detail::stopChildrenOnSignals();
    // No stop between the spawn and its record; the child starts with the mask as it was.
    const sigset_t stop = detail::stopSignals();
    sigset_t before;
    pthread_sigmask(SIG_BLOCK, &stop, &before);
    posix_spawnattr_setsigmask(&attr, &before);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK);
    if (posix_spawnp(&pid_, argv[0], &fa, &attr, argv.data(), environ) != 0) pid_ = -1;
    if (pid_ > 0) detail::remember(pid_);
    pthread_sigmask(SIG_SETMASK, &before, nullptr);
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&fa);
  }
  /// Stops it if it still runs: SIGINT to its group first, then SIGKILL after 5 s. roslaunch
  /// (roscore among them) starts every node in a session of its own, which only its SIGINT
  /// handling reaches: a group kill alone would leave rosmaster running.
  ~Process() {
    if (pid_ > 0) {
      ::kill(-pid_, SIGINT);
      if (wait(5.0) < 0) {
        ::kill(-pid_, SIGKILL);
        ::waitpid(pid_, nullptr, 0);
        detail::forget(pid_);
      }
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  /// Sends s to the process (and, with group, to its children).
  void signal(int s, bool group = false) { ::kill(group ? -pid_ : pid_, s); }
  /// Exit code (128 + signal if killed), or -1 if it did not exit within `seconds`.
  int wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        ::kill(-pid_, SIGKILL);  // anything it left in its group
        detail::forget(pid_);
        pid_ = -1;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }
  std::string output() const { return readFile(log_); }

 private:
  pid_t pid_ = -1;
  std::string log_;
};

}  // namespace odd::test
