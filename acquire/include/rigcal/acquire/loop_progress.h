#pragma once
// How far the daemon's periodic threads have come: each one counts its rounds, the service
// watchdog (service_notify.h) reads the counts. A thread stuck in a camera call, a lock or a
// loop stops counting.

#include <atomic>
#include <cstdint>

namespace rigcal {

class LoopProgress {
 public:
  void beat() { rounds_.fetch_add(1, std::memory_order_relaxed); }
  std::uint64_t rounds() const { return rounds_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> rounds_{0};
};

// The daemon's threads that go round at a fixed pace whatever the clients do: the preview pump
// (every connected camera, every 10 ms; it waits for captures, which hold the cameras) and the
// reconnect worker (every 50 ms).
struct DaemonProgress {
  LoopProgress pump;
  LoopProgress reconnect;
};

}  // namespace rigcal
