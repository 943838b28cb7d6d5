#pragma once
// The front-end as one object: stereo event batches in, tracked frames out.
// Per camera a TimeSurface (paper eq. 1) absorbs the events; at every frame time both surfaces
// are rendered and the StereoTracker runs on them. Frame times: a fixed rate, or every
// `events_per_frame` left-camera events (the time of that event).
// Gyro samples fed with feedGyro() give the tracker a rotation prediction between frames
// (GyroIntegrator); without them it tracks as before.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/rig.h"
#include "estimator/frontend/frame_clock.h"
#include "estimator/frontend/gyro_integrator.h"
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
  /// kEventCount: at most this many frames per second [Hz]; 0 = no limit. A burst (flicker, a
  /// broken sensor, 300 k events in 10 ms) would otherwise trigger a frame every few
  /// microseconds, each costing a full tracking step. A frame due earlier than 1 / max_frame_rate
  /// after the previous one waits for the first left event at or after that time, and every event
  /// until then joins it (the time surfaces keep each pixel's latest event, so nothing is lost
  /// but the intermediate frames). Counted by framesDeferred().
  double max_frame_rate = 200.0;
  /// Start the temporal KLT from the gyro's rotation prediction when gyro samples are fed.
  bool gyro_prediction = true;
  /// Time-surface latency [s]: TrackedFrame::t = frame time - latency. A time-surface patch is
  /// an edge's decaying trail, and the Shi-Tomasi corner and the KLT window sit inside it, so a
  /// tracked feature shows where the scene was a few milliseconds before the frame, not at it.
  /// esvio_track_report --truth-delay on office s2 (eta 25 ms): temporal error 1.586 px scored at
  /// the frame time, 1.303 px at 6 ms before it (the minimum; 4-5 ms for eta 10 ms, 9 ms for eta
  /// 50 ms). Stamping the frame at that time is what the filter needs (estimator/frontend/
  /// README.md: ATE with and without). 0 = the frame time. 4 ms goes with the default eta of
  /// 10 ms (6 ms went with 25 ms); set the two together.
  double latency = 0.004;
  /// 1, or 2: a second thread records and renders the right camera's time surface while the
  /// left one is, computes the detector's response and the right pyramid during the temporal
  /// KLT, and matches the carried-over tracks in stereo during detection
  /// (StereoTracker::setThreads). Nothing is shared, so the frames are bit-identical.
  /// bench_frontend_replay, whole frame: office (VGA, 5.8 M events/s per camera) 12 -> 9.2-9.9
  /// ms, street (VGA, 7.9 M/s) 14.2 -> 8.9 ms; desk (240x180, 0.4 M/s) 1.78 -> 1.86 ms with the
  /// time-surface thread alone: below 320x240 pixels it costs more than it saves, so smaller
  /// sensors stay on one thread whatever this says.
  int threads = 2;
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

  /// A gyro sample (IMU clock, rad/s in the IMU frame). Samples must cover a frame's interval
  /// (plus the rig's time shift) before process() renders the frame, or it has no prediction.
  void feedGyro(double t_imu, const core::Vec3& w);
  /// Gyro bias to subtract (e.g. the filter's current estimate).
  void setGyroBias(const core::Vec3& bg) { gyro_.setBias(bg); }
  /// Frames whose temporal tracking started from a gyro prediction / had tracks but no
  /// prediction (gyro samples fed, but not covering the frame's interval).
  long framesWithGyroPrior() const { return gyro_frames_; }
  long framesWithoutGyroPrior() const { return gyro_missing_frames_; }
  /// kEventCount: frames whose event count was reached before 1 / max_frame_rate had passed, so
  /// they were held back (each counted once), and the left events they absorbed beyond
  /// events_per_frame.
  long framesDeferred() const { return frames_deferred_; }
  long eventsAbsorbedByDeferral() const { return events_absorbed_; }

  /// kFixedRate: the frame clock (frame_clock.h). process() starts it with its first non-empty
  /// batch; a caller that cuts the batches at frame times starts it with the whole batch first
  /// (startFrameClock), so that the first frame is one period after that batch's first event
  /// whatever part of it is handed to process(), then reads frameClock().next().
  const FrameClock& frameClock() const { return clock_; }
  void startFrameClock(const core::EventArray& left, const core::EventArray& right) {
    clock_.start(left, right);
  }

  const TimeSurface& timeSurface(int cam) const { return ts_[cam]; }
  const StereoTracker& tracker() const { return tracker_; }
  /// The time-surface images of the last frame (raw sensor pixels).
  const cv::Mat& image(int cam) const { return image_[cam]; }
  const EventFrontendOptions& options() const { return opt_; }
  /// Wall seconds spent so far recording events and rendering the two time surfaces (the
  /// paper's Table III column (a), event processing); the rest of process() is tracking (b).
  double surfaceSeconds() const { return surface_s_; }

 private:
  /// The frame at t from both rendered surfaces (the time surfaces are up to date).
  TrackedFrame makeFrame(double t);
  /// f(0) and f(1), on two threads when two_threads_ (f(1) on the second).
  void forBothCameras(const std::function<void(int)>& f);

  EventFrontendOptions opt_;
  bool two_threads_;  ///< opt_.threads > 1 and the sensors are at least 320x240
  std::array<TimeSurface, 2> ts_;
  StereoTracker tracker_;
  std::array<cv::Mat, 2> image_;
  GyroIntegrator gyro_;
  core::Mat3 R_C0toI_;
  double timeshift_cam_imu_;  ///< t_imu = t_cam + timeshift
  bool have_last_frame_ = false;
  double last_frame_t_ = 0.0;
  long gyro_frames_ = 0, gyro_missing_frames_ = 0;
  FrameClock clock_;  ///< kFixedRate
  long left_since_frame_ = 0;
  bool deferring_ = false;  ///< the current frame's count is reached, its time is not
  long frames_deferred_ = 0, events_absorbed_ = 0;
  double surface_s_ = 0.0;  ///< surfaceSeconds()
};

}  // namespace esvio::frontend
