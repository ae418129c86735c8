// parallelTaskGraph (optimisation/exchange.hpp), which schedules compare's strategies, duty cycle
// and buildable designs: every task runs once, after the tasks it waits for; the inner thread
// count follows its rule; an exception reaches the caller after the threads have stopped.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "counterpoise/optimisation/exchange.hpp"

namespace counterpoise {
namespace {

// Some arithmetic to do (work, not a timed wait).
void spin(int n) {
  volatile double a = 0;
  for (int k = 0; k < n; ++k) a = a + 1e-9 * k;
}

// A diamond and a chain: 0 -> {1, 2} -> 3 -> 4, and 5 free.
std::vector<std::vector<int>> graph() { return {{}, {0}, {0}, {1, 2}, {3}, {}}; }

TEST(ATaskGraph, RunsEveryTaskOnceAndEachAfterTheTasksItWaitsFor) {
  for (int threads : {1, 2, 4}) {
    const auto after = graph();
    std::mutex m;
    std::vector<int> order;
    std::vector<std::atomic<int>> runs(after.size());
    parallelTaskGraph(after, threads, [&](int i, int) {
      spin(i == 1 ? 4000000 : 400000);  // uneven work, so that the threads interleave
      ++runs[static_cast<std::size_t>(i)];
      const std::lock_guard<std::mutex> lock(m);
      order.push_back(i);
    });
    ASSERT_EQ(order.size(), after.size());
    for (std::size_t i = 0; i < after.size(); ++i) EXPECT_EQ(runs[i].load(), 1);
    std::vector<int> position(after.size());
    for (std::size_t p = 0; p < order.size(); ++p) position[static_cast<std::size_t>(order[p])] = static_cast<int>(p);
    for (std::size_t i = 0; i < after.size(); ++i)
      for (int d : after[i]) EXPECT_LT(position[static_cast<std::size_t>(d)], position[i]) << "task " << i << " before " << d;
  }
}

TEST(ATaskGraph, GivesAllThreadsToATaskOnlyWhenItRunsAlone) {
  // Task 2 waits for both others and so always runs alone; 0 and 1 start together.
  std::vector<int> inner(3, -1);
  parallelTaskGraph({{}, {}, {0, 1}}, 2, [&](int i, int t) {
    inner[static_cast<std::size_t>(i)] = t;
    spin(1000000);
  });
  EXPECT_EQ(inner[0], 1);
  EXPECT_EQ(inner[2], 2);
  parallelTaskGraph({{}}, 1, [&](int, int t) { inner[0] = t; });
  EXPECT_EQ(inner[0], 1);
}

TEST(ATaskGraph, RethrowsATasksExceptionAndRefusesAWaitOnALaterTask) {
  std::atomic<int> ran{0};
  EXPECT_THROW(parallelTaskGraph(graph(), 2,
                                 [&](int i, int) {
                                   ++ran;
                                   if (i == 1) throw std::runtime_error("task 1");
                                 }),
               std::runtime_error);
  EXPECT_LT(ran.load(), 6);  // tasks 3 and 4 wait for task 1 and never start
  EXPECT_THROW(parallelTaskGraph({{1}, {}}, 2, [](int, int) {}), std::logic_error);
}

// A loop on one thread inside a task gets the graph's waiting thread: task 0 ends at once, so a
// graph thread waits while task 1 runs; task 1's loop then runs its second index on another
// thread while the first one waits for it.
TEST(ATaskGraph, AWaitingThreadHelpsARunningTasksLoop) {
  const long before = helpersRecruited();
  std::array<std::thread::id, 2> ran_on{};
  std::atomic<bool> second_done{false}, helped{false};
  parallelTaskGraph({{}, {}}, 2, [&](int task, int) {
    if (task == 0) return;
    while (graphThreadsWaiting() < 1) std::this_thread::yield();
    parallelTasks(2, 1, [&](int i) {
      ran_on[static_cast<std::size_t>(i)] = std::this_thread::get_id();
      if (i == 1) second_done = true;
      // A helper was taken in before this index started, or never (then nothing waits here).
      if (i == 0 && helpersRecruited() > before) {
        helped = true;
        while (!second_done) std::this_thread::yield();
      }
    });
  });
  EXPECT_TRUE(helped);
  EXPECT_EQ(helpersRecruited(), before + 1);
  EXPECT_NE(ran_on[0], ran_on[1]);
  EXPECT_EQ(graphThreadsWaiting(), 0);
}

// Loops inside the tasks, with the graph's waiting threads joining them: every index of every
// loop runs once, and an index's exception reaches the graph's caller.
TEST(ATaskGraph, LoopsHelpedByWaitingThreadsRunEveryIndexOnceAndRethrow) {
  for (int threads : {2, 3}) {
    const auto after = graph();
    constexpr int kIndices = 40;
    std::vector<std::atomic<int>> runs(after.size() * kIndices);
    parallelTaskGraph(after, threads, [&](int task, int inner) {
      parallelTasks(kIndices, inner, [&](int i) {
        spin(task == 4 ? 400000 : 40000);  // the last task runs alone: waiting threads join it
        ++runs[static_cast<std::size_t>(task * kIndices + i)];
      });
    });
    for (std::size_t k = 0; k < runs.size(); ++k) EXPECT_EQ(runs[k].load(), 1) << "task " << k / kIndices << " index " << k % kIndices;
  }
  EXPECT_THROW(parallelTaskGraph({{}, {}}, 2,
                                 [&](int task, int inner) {
                                   parallelTasks(30, inner, [&](int i) {
                                     spin(100000);
                                     if (task == 1 && i == 17) throw std::runtime_error("index 17");
                                   });
                                 }),
               std::runtime_error);
  EXPECT_EQ(graphThreadsWaiting(), 0);
}

}  // namespace
}  // namespace counterpoise
