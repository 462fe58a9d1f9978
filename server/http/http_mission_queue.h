// The bounded queue in front of the mission workers. HTTP threads hand missions over and wait;
// when `capacity` missions are already admitted (running or waiting) the next one is refused, so
// the service answers 503 instead of piling up work it cannot finish within anyone's patience.
// Dispatch is FIFO: the slot that frees first takes the job admitted first, so with every job
// bounded in time (the mission deadline) no admitted job waits without bound.
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace ecaso::http {

class MissionQueue {
 public:
  /// Delivers a finished job's result to whoever waits for it.
  using Publish = std::function<void()>;
  /// Does the work and returns how to publish it. The queue frees the job's slot before it
  /// publishes, so a client that has its answer can submit again at once without a spurious 503.
  /// `slot` is the index, in [0, workers), of the slot thread that runs it: a slot owns one
  /// worker process, and the thread that runs slot i always passes i.
  using Job = std::function<Publish(int slot)>;
  /// Run on each slot's own thread when it starts and just before it ends.
  struct SlotHooks {
    std::function<void(int slot)> on_start;
    std::function<void(int slot)> on_stop;
  };
  /// Called with (queued, running) whenever either changes; must not call back into the queue.
  using GaugeListener = std::function<void(int, int)>;

  MissionQueue(int workers, int capacity, GaugeListener listener = {}, SlotHooks hooks = {});
  ~MissionQueue();
  MissionQueue(const MissionQueue&) = delete;
  MissionQueue& operator=(const MissionQueue&) = delete;

  /// Admits the job unless `capacity` jobs are queued or running. Neither the job nor its
  /// Publish may throw.
  bool TrySubmit(Job job);
  /// Runs every admitted job to its end, then joins the workers. Later submissions are refused.
  void Shutdown();

  int capacity() const { return capacity_; }

 private:
  void WorkerLoop(int slot);
  void NotifyGaugesLocked();

  const int capacity_;
  GaugeListener listener_;
  SlotHooks hooks_;
  std::mutex mutex_;
  std::condition_variable work_available_;
  std::deque<Job> jobs_;
  int running_ = 0;
  bool shutting_down_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace ecaso::http
