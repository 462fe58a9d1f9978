#include "http_mission_queue.h"

#include <algorithm>

namespace ecaso::http {

MissionQueue::MissionQueue(int workers, int capacity, GaugeListener listener, SlotHooks hooks)
    : capacity_(std::max(1, capacity)), listener_(std::move(listener)), hooks_(std::move(hooks)) {
  const int count = std::max(1, workers);
  workers_.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) workers_.emplace_back([this, i] { WorkerLoop(i); });
}

MissionQueue::~MissionQueue() { Shutdown(); }

bool MissionQueue::TrySubmit(Job job) {
  {
    std::lock_guard lock(mutex_);
    if (shutting_down_) return false;
    if (static_cast<int>(jobs_.size()) + running_ >= capacity_) return false;
    jobs_.push_back(std::move(job));
    NotifyGaugesLocked();
  }
  work_available_.notify_one();
  return true;
}

void MissionQueue::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (shutting_down_ && workers_.empty()) return;
    shutting_down_ = true;
  }
  work_available_.notify_all();
  for (auto& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
  std::lock_guard lock(mutex_);
  workers_.clear();
}

void MissionQueue::WorkerLoop(int slot) {
  if (hooks_.on_start) hooks_.on_start(slot);
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      work_available_.wait(lock, [this] { return shutting_down_ || !jobs_.empty(); });
      // Admitted jobs have a client waiting on them, so they run even during shutdown.
      if (jobs_.empty()) break;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      ++running_;
      NotifyGaugesLocked();
    }
    const Publish publish = job(slot);
    {
      std::lock_guard lock(mutex_);
      --running_;
      NotifyGaugesLocked();
    }
    if (publish) publish();
  }
  if (hooks_.on_stop) hooks_.on_stop(slot);
}

void MissionQueue::NotifyGaugesLocked() {
  if (listener_) listener_(static_cast<int>(jobs_.size()), running_);
}

}  // namespace ecaso::http
