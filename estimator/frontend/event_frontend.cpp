#include "estimator/frontend/event_frontend.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <limits>
#include <stdexcept>

namespace esvio::frontend {

std::string EventFrontendOptions::validate() const {
  if (const std::string e = time_surface.validate(); !e.empty()) return "time_surface." + e;
  if (const std::string e = tracker.validate(); !e.empty()) return "tracker." + e;
  // Upper bounds: every frame runs the tracker (milliseconds), so 1e9 Hz never finishes a
  // second of data; 1 kHz is already far beyond what the tracker sustains. Likewise a frame every
  // few events.
  if (mode == FrameMode::kFixedRate &&
      !(std::isfinite(frame_rate) && frame_rate > 0.0 && frame_rate <= 1000.0))
    return "frame_rate: must be in (0, 1000] Hz";
  if (mode == FrameMode::kEventCount && (events_per_frame < 100 || events_per_frame > 100000000))
    return "events_per_frame: must be in 100..1e8, got " + std::to_string(events_per_frame);
  if (!(std::isfinite(max_frame_rate) && max_frame_rate >= 0.0 && max_frame_rate <= 1e5))
    return "max_frame_rate: must be in [0, 1e5] Hz (0 = no limit)";
  if (!(std::isfinite(latency) && latency >= 0.0 && latency <= 1.0))
    return "latency: must be in [0, 1] s";
  if (threads < 1 || threads > 2) return "threads: must be 1 or 2, got " + std::to_string(threads);
  return "";
}

namespace {
const EventFrontendOptions& checked(const EventFrontendOptions& o) {
  if (const std::string e = o.validate(); !e.empty())
    throw std::invalid_argument("EventFrontendOptions." + e);
  return o;
}
}  // namespace

EventFrontend::EventFrontend(const core::RigCalibration& rig, const EventFrontendOptions& options)
    : opt_(checked(options)),
      two_threads_(opt_.threads > 1 &&
                   rig.cam[0].model.width() * rig.cam[0].model.height() >= 320 * 240),
      ts_{TimeSurface(rig.cam[0].model.width(), rig.cam[0].model.height(), options.time_surface),
          TimeSurface(rig.cam[1].model.width(), rig.cam[1].model.height(), options.time_surface)},
      tracker_(rig, options.tracker),
      R_C0toI_(rig.cam[0].T_CtoI.R()),
      timeshift_cam_imu_(rig.timeshift_cam_imu),
      clock_(opt_.frame_rate) {
  tracker_.setThreads(two_threads_ ? 2 : 1);
}

void EventFrontend::feedGyro(double t_imu, const core::Vec3& w) {
  if (opt_.gyro_prediction) gyro_.add(t_imu, w);
}

void EventFrontend::forBothCameras(const std::function<void(int)>& f) {
  if (!two_threads_) {
    f(0);
    f(1);
    return;
  }
  // std::async: a thread per call (~20 us) against ~1 ms of work per camera at VGA; get()
  // rethrows the right camera's exception here. The future's destructor waits, so the right
  // camera's work never outlives this call, even when f(0) throws.
  std::future<void> right = std::async(std::launch::async, f, 1);
  f(0);
  right.get();
}

TrackedFrame EventFrontend::makeFrame(double t) {
  if (opt_.gyro_prediction && have_last_frame_ && gyro_.size() > 0) {
    core::Mat3 R_I1toI0;
    // The rotation between the times the two frames' features describe (latency before each
    // render), on the IMU clock.
    const double ta = last_frame_t_ - opt_.latency + timeshift_cam_imu_;
    const double tb = t - opt_.latency + timeshift_cam_imu_;
    if (gyro_.rotation(ta, tb, &R_I1toI0)) {
      // x_C1 = R_ItoC R_I0toI1 R_CtoI x_C0 for a point at infinity.
      tracker_.setRotationPrior(R_C0toI_.transpose() * R_I1toI0.transpose() * R_C0toI_);
      ++gyro_frames_;
    } else {
      ++gyro_missing_frames_;
    }
    gyro_.discardBefore(tb);
  }
  have_last_frame_ = true;
  last_frame_t_ = t;
  TrackedFrame f = tracker_.track(t, image_[0], image_[1]);
  f.t = t - opt_.latency;
  return f;
}

std::vector<TrackedFrame> EventFrontend::process(const core::EventArray& left,
                                                 const core::EventArray& right, double t_end) {
  std::vector<TrackedFrame> frames;
  std::array<const core::EventArray*, 2> ev{&left, &right};
  std::array<size_t, 2> cur{0, 0};
  // Adds camera i's events with t <= t to its surface.
  auto advance = [&](int i, double t) {
    const auto& ts = ev[i]->t;
    const size_t end = std::upper_bound(ts.begin() + cur[i], ts.end(), t) - ts.begin();
    ts_[i].addEvents(*ev[i], cur[i], end);
    cur[i] = end;
  };
  // Time-surface work, timed into surfaceSeconds().
  auto timed = [&](auto&& work) {
    const auto c0 = std::chrono::steady_clock::now();
    work();
    surface_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
  };
  // Camera i's events up to t recorded and its image rendered (image_[i]).
  auto surface = [&](double t) {
    timed([&] {
      forBothCameras([&](int i) {
        advance(i, t);
        ts_[i].render(t, &image_[i]);
      });
    });
  };
  if (opt_.mode == FrameMode::kFixedRate) {
    clock_.start(left, right);
    while (clock_.started() && clock_.next() <= t_end) {
      const double t = clock_.next();
      surface(t);
      frames.push_back(makeFrame(t));
      clock_.advance();
    }
  } else {
    const long n = opt_.events_per_frame;
    const double min_dt = opt_.max_frame_rate > 0.0 ? 1.0 / opt_.max_frame_rate : 0.0;
    while (true) {
      // The left event that completes the count (the first new one when the count was reached
      // in an earlier batch and the frame is waiting for its time).
      const long need = std::max(1L, n - left_since_frame_);
      if (static_cast<long>(left.size() - cur[0]) < need) break;
      size_t k = cur[0] + static_cast<size_t>(need) - 1;
      if (min_dt > 0.0 && have_last_frame_ && left.t[k] < last_frame_t_ + min_dt) {
        if (!deferring_) ++frames_deferred_;
        deferring_ = true;
        k = std::lower_bound(left.t.begin() + k, left.t.end(), last_frame_t_ + min_dt) -
            left.t.begin();
        if (k == left.size()) break;
      }
      const double t = left.t[k];
      if (t > t_end) break;
      if (deferring_) events_absorbed_ += left_since_frame_ + static_cast<long>(k + 1 - cur[0]) - n;
      timed([&] { ts_[0].addEvents(left, cur[0], k + 1); });
      cur[0] = k + 1;
      surface(t);  // same-time events after k belong to this frame too
      left_since_frame_ = 0;
      deferring_ = false;
      frames.push_back(makeFrame(t));
    }
    left_since_frame_ += static_cast<long>(left.size() - cur[0]);
  }
  // The events after the last frame (none when the caller cut the batch at the frame time).
  if (cur[0] < left.size() || cur[1] < right.size())
    timed([&] {
      forBothCameras([&](int i) { advance(i, std::numeric_limits<double>::infinity()); });
    });
  return frames;
}

}  // namespace esvio::frontend
