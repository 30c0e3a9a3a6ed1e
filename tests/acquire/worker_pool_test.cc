// The board check's pool: every job of a batch runs once, on the pool's threads, concurrently;
// callers from several threads take turns; a job's exception reaches its caller.

#include "rigcal/acquire/worker_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace rigcal {
namespace {

TEST(WorkerPool, RunsEveryJobOnceOnItsOwnThreadsAtOnce) {
  WorkerPool pool(4);
  std::mutex m;
  std::set<std::thread::id> first_threads;
  for (int batch = 0; batch < 50; ++batch) {
    std::vector<int> runs(4, 0);
    std::atomic<int> inside{0};
    std::atomic<bool> all_inside{false};
    std::set<std::thread::id> threads;
    pool.run(4, [&](std::size_t k) {
      if (++inside == 4) all_inside = true;
      // The first batch waits for the four to be inside together (they are, unless run one by one).
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(batch == 0 ? 10 : 0);
      while (!all_inside && std::chrono::steady_clock::now() < until) std::this_thread::yield();
      std::lock_guard<std::mutex> lock(m);
      runs[k]++;
      threads.insert(std::this_thread::get_id());
    });
    EXPECT_EQ(runs, std::vector<int>(4, 1));
    EXPECT_EQ(threads.count(std::this_thread::get_id()), 0u);
    if (batch == 0) {
      first_threads = threads;
      EXPECT_TRUE(all_inside) << "the jobs of a batch did not run at once";
    }
    // The same threads every time (a thread started per job is what this pool replaces).
    for (const auto& id : threads) EXPECT_EQ(first_threads.count(id), 1u);
  }
}

TEST(WorkerPool, CallersTakeTurnsAndGetTheirJobsException) {
  WorkerPool pool(2);
  std::atomic<int> total{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&] {
      for (int b = 0; b < 20; ++b) pool.run(3, [&](std::size_t) { ++total; });
    });
  }
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(total, 4 * 20 * 3);
  std::atomic<int> ran{0};
  EXPECT_THROW(pool.run(5,
                        [&](std::size_t k) {
                          ++ran;
                          if (k == 2) throw std::runtime_error("job 2");
                        }),
               std::runtime_error);
  EXPECT_EQ(ran, 5);  // the others still ran: the batch ends whole
  pool.run(1, [&](std::size_t) { ++ran; });
  EXPECT_EQ(ran, 6);
}

}  // namespace
}  // namespace rigcal
