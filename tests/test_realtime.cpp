// The real-time thread set-up the loops share (src/common/realtime.cpp): what it reports is what
// the kernel then says of the thread, granted or refused, and a thread without a priority asked
// stays an ordinary one. Each case runs in a thread of its own, so that the test process's main
// thread keeps its scheduling.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <thread>

#include "../src/common/realtime.h"

namespace odd::common {
namespace {

struct Seen {
  ThreadReport report;
  int policy = -1, priority = -1;
  unsigned long slack = 0;
  bool only_cpu0 = false;
};

Seen setUpAndLook(int priority, int cpu) {
  Seen s;
  std::thread t([&] {
    s.report = setUpThread(priority, cpu, 64 * 1024);
    sched_param sp{};
    pthread_getschedparam(pthread_self(), &s.policy, &sp);
    s.priority = sp.sched_priority;
    s.slack = static_cast<unsigned long>(::prctl(PR_GET_TIMERSLACK));
    cpu_set_t set;
    CPU_ZERO(&set);
    pthread_getaffinity_np(pthread_self(), sizeof set, &set);
    s.only_cpu0 = CPU_ISSET(0, &set) && CPU_COUNT(&set) == 1;
  });
  t.join();
  return s;
}

TEST(Realtime, WithoutAPriorityTheThreadStaysOrdinaryWithATightTimerSlack) {
  const Seen s = setUpAndLook(0, -1);
  EXPECT_FALSE(s.report.fifo);
  EXPECT_EQ(s.report.priority, 0);
  EXPECT_EQ(s.report.notes, "");
  EXPECT_EQ(s.policy, SCHED_OTHER);
  EXPECT_EQ(s.slack, 1u);
}

TEST(Realtime, TheReportIsWhatTheKernelGranted) {
  const Seen s = setUpAndLook(10, 0);
  if (s.report.fifo) {  // root or CAP_SYS_NICE
    EXPECT_EQ(s.policy, SCHED_FIFO);
    EXPECT_EQ(s.report.priority, 10);
    EXPECT_EQ(s.priority, 10);
  } else {
    EXPECT_NE(s.policy, SCHED_FIFO);
    EXPECT_EQ(s.report.priority, 0);
    EXPECT_NE(s.report.notes.find("SCHED_FIFO 10 refused"), std::string::npos) << s.report.notes;
  }
  if (s.report.notes.find("affinity") == std::string::npos) {
    EXPECT_TRUE(s.only_cpu0) << "affinity to CPU 0 reported as granted but not in effect";
  }
}

TEST(Realtime, AnAffinityToACpuThatIsNotThereIsReportedNotFatal) {
  const Seen s = setUpAndLook(0, CPU_SETSIZE - 1);
  EXPECT_NE(s.report.notes.find("affinity to CPU"), std::string::npos) << s.report.notes;
  EXPECT_FALSE(s.report.fifo);
}

}  // namespace
}  // namespace odd::common
