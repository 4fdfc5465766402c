// Progress and cancellation for multi-threaded stages: workers add finished work units
// from any thread; the user's callback runs only on the thread that started the work,
// at most every 50 ms.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "edgegroups/edgegroups.h"

namespace eg {

class ProgressReporter {
 public:
  ProgressReporter(const ProgressCallback& callback, double total_units)
      : callback_(callback), total_(total_units > 0 ? total_units : 1.0), owner_(std::this_thread::get_id()) {}

  // Adds finished units; returns false once the caller has asked to cancel.
  bool advance(double units) {
    if (!callback_) return true;
    done_.fetch_add(static_cast<long long>(units), std::memory_order_relaxed);
    if (std::this_thread::get_id() == owner_) report(false);
    return !cancelled_.load(std::memory_order_relaxed);
  }
  bool cancelled() const { return cancelled_.load(std::memory_order_relaxed); }
  // Throws eg::Error(Cancelled) if the callback asked to stop.
  void check() const {
    if (cancelled()) throw Error(ErrorCode::Cancelled, "extraction cancelled");
  }
  void finish() {
    if (callback_ && !cancelled()) report(true);
  }

 private:
  void report(bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(50)) return;
    last_ = now;
    const double f = force ? 1.0 : std::min(1.0, double(done_.load(std::memory_order_relaxed)) / total_);
    if (!callback_(f)) cancelled_.store(true, std::memory_order_relaxed);
  }

  const ProgressCallback& callback_;
  double total_;
  std::thread::id owner_;
  std::atomic<long long> done_{0};
  std::atomic<bool> cancelled_{false};
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace eg
