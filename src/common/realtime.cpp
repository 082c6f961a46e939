#include "realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <vector>

namespace odd::common {
namespace {

// Touches the stack below this frame, a page at a time.
__attribute__((noinline)) void touchStack(std::size_t bytes) {
  volatile std::uint8_t* top = static_cast<volatile std::uint8_t*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) top[i] = 0;
}

}  // namespace

ThreadReport setUpThread(int priority, int cpu, std::size_t stack_bytes) {
  ThreadReport r;
  ::prctl(PR_SET_TIMERSLACK, 1UL);
  sched_param sp{};
  if (priority > 0) {
    sp.sched_priority = priority;
    if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp)) {
      r.notes += std::string("SCHED_FIFO ") + std::to_string(priority) + " refused (" +
                 std::strerror(e) + (e == EPERM ? ": needs root or CAP_SYS_NICE" : "") + "); ";
    }
  }
  int policy = 0;
  pthread_getschedparam(pthread_self(), &policy, &sp);
  r.fifo = policy == SCHED_FIFO;
  r.priority = r.fifo ? sp.sched_priority : 0;
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set)) {
      r.notes += "affinity to CPU " + std::to_string(cpu) + " refused (" + std::strerror(e) + "); ";
    }
  }
  if (stack_bytes > 0) touchStack(stack_bytes);
  return r;
}

}  // namespace odd::common
