#pragma once
// The front-end as one object: stereo event batches in, tracked frames out.
// Per camera a TimeSurface (paper eq. 1) absorbs the events; at every frame time both surfaces
// are rendered and the StereoTracker runs on them. Frame times: a fixed rate, or every
// `events_per_frame` left-camera events (the time of that event).
#include <array>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/rig.h"
#include "estimator/frontend/stereo_tracker.h"
#include "estimator/frontend/time_surface.h"

namespace esvio::frontend {

enum class FrameMode { kFixedRate, kEventCount };

struct EventFrontendOptions {
  TimeSurfaceOptions time_surface;
  StereoTrackerOptions tracker;
  FrameMode mode = FrameMode::kFixedRate;
  double frame_rate = 30.0;      ///< Hz, kFixedRate; the first frame is one period after the
                                 ///< first event
  int events_per_frame = 20000;  ///< left events between frames, kEventCount
  /// Empty when valid, else "field: reason" (nested: "tracker.klt_window: ...").
  std::string validate() const;
};

class EventFrontend {
 public:
  /// Throws std::invalid_argument naming the bad option.
  EventFrontend(const core::RigCalibration& rig, const EventFrontendOptions& options = {});

  /// Feeds both cameras' events (each sorted by time) up to t_end: the caller promises that
  /// every event with t <= t_end is in this or an earlier batch. Returns the frames with time
  /// <= t_end, in order.
  std::vector<TrackedFrame> process(const core::EventArray& left, const core::EventArray& right,
                                    double t_end);

  const TimeSurface& timeSurface(int cam) const { return ts_[cam]; }
  const StereoTracker& tracker() const { return tracker_; }
  /// The time-surface images of the last frame (raw sensor pixels).
  const cv::Mat& image(int cam) const { return image_[cam]; }
  const EventFrontendOptions& options() const { return opt_; }

 private:
  TrackedFrame makeFrame(double t);

  EventFrontendOptions opt_;
  std::array<TimeSurface, 2> ts_;
  StereoTracker tracker_;
  std::array<cv::Mat, 2> image_;
  bool started_ = false;
  double t_first_ = 0.0;
  long frame_index_ = 0;
  double next_frame_ = 0.0;
  long left_since_frame_ = 0;
};

}  // namespace esvio::frontend
