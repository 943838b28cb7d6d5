#pragma once
// The fixed-rate frame clock of the event front-end (FrameMode::kFixedRate): the first frame one
// period after the earliest event of the first non-empty batch (t_first), frame k at
// t_first + k / frame_rate, from the index and not by accumulation, so the times do not drift.
// EventFrontend owns the one clock; a caller that cuts its event batches at the frame times
// (pipeline::Odometry) reads it through EventFrontend::frameClock() instead of keeping a copy.
#include <algorithm>
#include <cmath>
#include <limits>

#include "estimator/core/events.h"

namespace esvio::frontend {

class FrameClock {
 public:
  explicit FrameClock(double frame_rate) : period_(1.0 / frame_rate) {}

  /// Starts at the earliest event of `left` and `right` (camera clock), unless already started or
  /// both are empty.
  void start(const core::EventArray& left, const core::EventArray& right) {
    if (started_) return;
    double t0 = std::numeric_limits<double>::infinity();
    if (!left.empty()) t0 = std::min(t0, left.t.front());
    if (!right.empty()) t0 = std::min(t0, right.t.front());
    if (!std::isfinite(t0)) return;
    started_ = true;
    t_first_ = t0;
    index_ = 1;
    next_ = t0 + period_;
  }
  bool started() const { return started_; }
  /// Camera time of the next frame (once started).
  double next() const { return next_; }
  /// The next frame was made: on to the one after it.
  void advance() { next_ = t_first_ + static_cast<double>(++index_) * period_; }

 private:
  double period_;
  bool started_ = false;
  double t_first_ = 0.0;
  long index_ = 0;
  double next_ = 0.0;
};

}  // namespace esvio::frontend
