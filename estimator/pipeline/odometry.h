#pragma once
// The estimator facade: IMU samples, stereo events (or ready-made feature frames) in, the
// trajectory T_ItoG out. EventFrontend -> Msckf, with per-module timing.
//
// Clocks: events, TrackedFrame::t and FeatureObservation::t are the camera clock; IMU samples,
// the trajectory and the ground truth are the IMU clock, t_imu = t_cam + rig.timeshift_cam_imu
// (Kalibr).
//
// Ordering: each stream (IMU, events, feature frames) must be fed in time order (a decreasing
// event or frame time is std::invalid_argument; IMU samples that repeat a time, go back in time
// or are not finite are dropped and counted, as a sensor driver delivers them); the streams need
// not be interleaved exactly. A frame waits in
// a queue until the IMU has reached its IMU time + imu_margin and is then handed to the filter,
// so the caller may feed events ahead of the IMU or the other way round. finish() hands over
// what is still queued.
//
// Timing (steady clock, per frame): "events" is the time-surface update (paper eq. 1) of the
// events since the previous frame, "tracking" the rendering of both time surfaces plus the
// stereo KLT tracking of one frame, "filter" Msckf::feedFrame (propagation, cloning, update,
// marginalisation). In FrameMode::kFixedRate the frame times are known in advance
// (t_first + k / rate, the front-end's rule), so each batch is cut at the frame times and the two
// stages are timed apart; in kEventCount a call that produced frames is counted as tracking
// (it includes the insertion of its events).
//
// Run-time sensor faults (FrameMode::kFixedRate, except the frame-rate limit; counted in
// OdometryStats, worded by faultWarnings(), one line per kind for the whole run): the events of
// each frame interval wait until the frame time, then
//   - a camera with more than max_events_per_pixel x its pixel count events in the interval (a
//     burst, a flicker, a broken sensor) is subsampled to that many, evenly spaced by index (no
//     random numbers: the same input keeps the same events), the interval's latest event kept;
//   - a camera with fewer than dark_camera_ratio x the other camera's events (and the other one
//     busy) is dark for that interval. The tracker follows the left camera, so a dark right
//     camera leaves left-only tracks (mono), a dark left one no tracks at all: the filter then
//     runs on the IMU alone for at most msckf.faults.max_featureless_time before it resets.
// The wait changes nothing else: a time-surface pixel keeps its latest event time, so the
// surfaces at each frame time are those of feeding every event at once.
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"
#include "estimator/core/pose.h"
#include "estimator/frontend/event_frontend.h"
#include "estimator/frontend/tracked_frame.h"
#include "estimator/io/gt_features_csv.h"
#include "estimator/msckf/msckf.h"
#include "estimator/pipeline/ground_truth_init.h"
#include "estimator/pipeline/pipeline_options.h"

namespace esvio::pipeline {

/// Per-frame wall times [ms] of the modules, the paper's Table III columns: (a) event processing,
/// (b) tracking, (c) MSCKF odometry (filter_ms: both updates, propagation, marginalisation), (d)
/// voxel map (voxel_ms: selection with its seed triangulation, management, re-bucketing; 0 with
/// map points off). filter_ms excludes voxel_ms.
struct ModuleTiming {
  /// One frame's row of the timing table (esvio_run's timing.csv): every frame in the order it
  /// was produced by the front-end (or fed as features), whether or not the filter used it.
  struct Frame {
    double t = 0.0;                             ///< IMU time of the frame
    double events_ms = 0.0, tracking_ms = 0.0;  ///< 0 for fed feature frames
    double filter_ms = 0.0, voxel_ms = 0.0;     ///< 0 when the frame never reached the filter
    bool pose = false;                          ///< the frame gave a pose of trajectory()
  };
  std::vector<Frame> frames;
  std::vector<double> events_ms;    ///< one per front-end frame
  std::vector<double> tracking_ms;  ///< one per front-end frame
  std::vector<double> filter_ms;    ///< one per frame handed to the filter
  std::vector<double> voxel_ms;     ///< one per frame handed to the filter
  double events_total_s = 0.0, tracking_total_s = 0.0, filter_total_s = 0.0, voxel_total_s = 0.0;
};

struct OdometryStats {
  uint64_t imu_samples = 0;
  uint64_t events[2] = {0, 0};
  uint64_t frames = 0;              ///< frames produced by the front-end or fed as features
  uint64_t frames_to_filter = 0;    ///< handed to Msckf::feedFrame
  uint64_t frames_filtered = 0;     ///< feedFrame returned true (the filter moved)
  uint64_t frames_before_init = 0;  ///< waited for initialisation
  uint64_t observations = 0;        ///< FeatureObservations handed to the filter (both cameras)
  bool initialized = false;
  double t_init = 0.0;   ///< IMU time of the initialisation
  /// The filter's IMU state right after the frame that initialised it (for the initial error
  /// against ground truth: esvio_run's summary.json, "initialisation").
  msckf::ImuState imu_at_init;
  double t_first = 0.0;  ///< IMU time of the first datum fed (any stream)
  double t_last = 0.0;   ///< IMU time of the last datum fed
  bool have_data = false;

  // Run-time sensor faults (see the top of this file); [0] left, [1] right camera.
  uint64_t imu_duplicates = 0;     ///< samples at the previous sample's time: dropped
  uint64_t imu_out_of_order = 0;   ///< samples before the previous one: dropped
  uint64_t imu_non_finite = 0;     ///< NaN / inf time, rate or acceleration: dropped
  double imu_first_fault_t = 0.0;  ///< time of the first dropped sample (the previous one's if NaN)
  uint64_t events_dropped[2] = {0, 0};        ///< removed by the per-frame cap
  uint64_t frames_capped[2] = {0, 0};         ///< frame intervals over the cap
  uint64_t events_max_per_frame[2] = {0, 0};  ///< most events in one frame interval (before cap)
  uint64_t event_cap[2] = {0, 0};             ///< the cap per frame interval (0: none)
  double capped_first_t[2] = {0.0, 0.0};      ///< IMU time of the first capped frame
  uint64_t dark_frames[2] = {0, 0};           ///< frame intervals in which the camera was dark
  uint64_t dark_stretches[2] = {0, 0};        ///< runs of consecutive dark intervals
  double dark_longest_s[2] = {0.0, 0.0};      ///< longest run [s]
  double dark_first_t[2] = {0.0, 0.0};        ///< IMU time of the first dark frame
  uint64_t frames_one_camera[2] = {0, 0};     ///< frames to the filter seen by that camera only
  uint64_t frames_no_features = 0;            ///< frames to the filter without any observation
  /// FrameMode::kEventCount: frames held back by frontend.max_frame_rate, and the left events
  /// they absorbed beyond events_per_frame (EventFrontend::framesDeferred()).
  uint64_t frames_deferred = 0;
  uint64_t events_absorbed = 0;
};

/// TrackedFrame -> the filter's observations: one per camera a feature is seen in (the right one
/// only when has_right), same id, raw pixels, t = frame.t.
std::vector<msckf::FeatureObservation> toObservations(const frontend::TrackedFrame& frame);
/// A gt_features.csv frame -> the filter's observations (noisy pixels, same order), t = t_cam
/// (the file's IMU time minus the rig's timeshift_cam_imu, which the caller knows).
std::vector<msckf::FeatureObservation> toObservations(const io::GtFeatureFrame& frame,
                                                      double t_cam);

class Odometry {
 public:
  /// Throws std::invalid_argument("PipelineOptions.<field>: ...") for bad options and whatever
  /// EventFrontend / Msckf throw for a bad rig.
  Odometry(const core::RigCalibration& rig, const PipelineOptions& options);
  ~Odometry();

  /// Ground truth for InitMode::kGroundTruth (required then; ignored otherwise).
  void setGroundTruthInitializer(std::shared_ptr<const GroundTruthInitializer> gt);

  /// Called for every frame as it enters the queue (camera time, its observations): for tools
  /// that log or draw the tracks, and for tests.
  using FrameObserver =
      std::function<void(double t_cam, const std::vector<msckf::FeatureObservation>& obs)>;
  void setFrameObserver(FrameObserver f) { observer_ = std::move(f); }

  void feedImu(const core::ImuSample& m);
  /// Both cameras' events (each sorted, camera clock) with the promise of EventFrontend::process:
  /// every event with t <= t_end is in this or an earlier call. Only with FeatureSource::kEvents.
  void feedEvents(const core::EventArray& left, const core::EventArray& right, double t_end);
  /// A frame of the front-end (or another tracker).
  void feedTrackedFrame(const frontend::TrackedFrame& frame);
  /// A frame of observations at camera time t_cam (every obs.t is set to t_cam).
  void feedFeatureFrame(double t_cam, std::vector<msckf::FeatureObservation> obs);
  /// Hands the queued frames to the filter (the IMU may not cover the last ones: the Msckf then
  /// extrapolates a little or drops them).
  void finish();

  /// T_ItoG at the IMU time of every processed frame (thinned to options().output_rate).
  const core::Trajectory& trajectory() const { return traj_; }
  const msckf::Msckf& filter() const { return *msckf_; }
  const frontend::EventFrontend* frontend() const { return frontend_.get(); }
  const ModuleTiming& timing() const { return timing_; }
  const OdometryStats& stats() const { return stats_; }
  /// One line per kind of run-time fault seen so far ("what: counts"; empty when none), for the
  /// tool to print once at the end: the rate limit of the warnings is one line per kind per run.
  std::vector<std::string> faultWarnings() const;
  const PipelineOptions& options() const { return opt_; }
  const core::RigCalibration& rig() const { return rig_; }

 private:
  struct PendingFrame {
    double t_cam;
    std::vector<msckf::FeatureObservation> obs;
    std::size_t row;  ///< its row of timing_.frames
  };
  using Clock = std::chrono::steady_clock;

  void noteTime(double t_imu);
  void runFrontend(const core::EventArray& left, const core::EventArray& right, double t_end,
                   bool count_as_tracking);
  void enqueue(double t_cam, std::vector<msckf::FeatureObservation> obs);
  void drain(bool all);
  void toFilter(PendingFrame& f);
  /// The cap and the dark-camera check of one frame interval: buf_[i][b[i], e[i]) -> out[i].
  void frameEvents(double tf, const std::size_t b[2], const std::size_t e[2],
                   core::EventArray out[2]);

  core::RigCalibration rig_;
  PipelineOptions opt_;
  std::unique_ptr<frontend::EventFrontend> frontend_;
  std::unique_ptr<msckf::Msckf> msckf_;
  std::shared_ptr<const GroundTruthInitializer> gt_init_;
  FrameObserver observer_;

  std::deque<PendingFrame> queue_;
  double last_imu_t_ = -1e300;
  double last_frame_t_ = -1e300;  // camera clock, last frame enqueued
  double last_event_t_[2] = {-1e300, -1e300};
  double last_t_end_ = -1e300;
  double pending_events_s_ = 0.0;  // time-surface time since the last frame
  // Front-end times of the frame about to be enqueued (its row of timing_.frames).
  double next_events_ms_ = 0.0, next_tracking_ms_ = 0.0;
  core::EventArray buf_[2];        // events not yet handed to the front-end (kFixedRate)
  bool dark_[2] = {false, false};  // the camera was dark in the last frame interval
  double dark_since_[2] = {0.0, 0.0};
  double last_out_t_ = -1e300;

  core::Trajectory traj_;
  ModuleTiming timing_;
  OdometryStats stats_;
};

}  // namespace esvio::pipeline
