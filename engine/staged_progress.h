// One progress callback over the consecutive stages of a run (read, extract, repair,
// measure, write; once per isovalue): each stage gets a share of [0, 1] by its weight,
// so a caller sees one fraction that only grows, from the first byte read to the last
// byte written.
#pragma once

#include <cstddef>
#include <vector>

#include "edgegroups/edgegroups.h"

namespace eg {

class StagedProgress {
 public:
  // `weights`: the expected share of each stage (any positive scale).
  StagedProgress(ProgressCallback user, std::vector<double> weights) : user_(std::move(user)) {
    double total = 0;
    for (double w : weights) total += w > 0 ? w : 0;
    double at = 0;
    for (double w : weights) {
      start_.push_back(total > 0 ? at / total : 0);
      at += w > 0 ? w : 0;
      share_.push_back(total > 0 ? (w > 0 ? w : 0) / total : 0);
    }
  }
  StagedProgress(const StagedProgress&) = delete;
  StagedProgress& operator=(const StagedProgress&) = delete;

  // The callback for stage i (it must not outlive this object): its fraction f in [0, 1]
  // is reported as start_i + f * share_i. Empty when the user gave no callback.
  ProgressCallback stage(std::size_t i) {
    if (!user_) return {};
    return [this, i](double f) { return report(start_[i] + (f < 0 ? 0 : f > 1 ? 1 : f) * share_[i]); };
  }
  // Reports the end of stage i (for stages that report nothing themselves). Throws
  // Error(Cancelled) when the callback asked to stop, now or before.
  void finish(std::size_t i) {
    if (user_) report(start_[i] + share_[i]);
    if (cancelled_) throw Error(ErrorCode::Cancelled, "cancelled");
  }
  bool cancelled() const { return cancelled_; }

 private:
  bool report(double f) {
    if (cancelled_) return false;
    if (f < last_) f = last_;  // never backwards
    last_ = f;
    if (!user_(f)) cancelled_ = true;
    return !cancelled_;
  }

  ProgressCallback user_;
  std::vector<double> start_, share_;
  double last_ = 0;
  bool cancelled_ = false;
};

}  // namespace eg
