// Child processes for the cross-process tests: started with posix_spawn, output to a log file,
// stopped (SIGKILL) by the destructor if still running, so that a failing test leaves nothing
// behind.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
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
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // its own group: kill its children too
    posix_spawnattr_setpgroup(&attr, 0);
    if (posix_spawnp(&pid_, argv[0], &fa, &attr, argv.data(), environ) != 0) pid_ = -1;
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
      }
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  bool started() const { return pid_ > 0; }
  /// Sends s to the process (and, with group, to its children).
  void signal(int s, bool group = false) { ::kill(group ? -pid_ : pid_, s); }
  /// Exit code (128 + signal if killed), or -1 if it did not exit within `seconds`.
  int wait(double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        ::kill(-pid_, SIGKILL);  // anything it left in its group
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
