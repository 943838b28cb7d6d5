#pragma once
// Options of the whole odometry (front-end -> MSCKF) and of the dataset runner.
// One struct per job, each with defaults and validate() naming the bad field (OpenVINS style).
// The YAML config file of esvio_run maps onto these structs key by key (pipeline_config.h).
#include <string>

#include "estimator/core/rig.h"
#include "estimator/frontend/event_frontend.h"
#include "estimator/msckf/msckf.h"

namespace esvio::pipeline {

/// Where the per-frame feature observations come from.
enum class FeatureSource {
  kEvents,      ///< events_{left,right}.h5 through the EventFrontend (the real system)
  kGtFeatures,  ///< gt_features.csv of a simulated dataset (tests the filter without the front-end)
};

/// How the filter state is initialised.
enum class InitMode {
  /// Whatever the Msckf does by itself: msckf.initializer.mode (auto = static when the IMU rests
  /// over the window, else dynamic from the first frames; or only static / only dynamic). The
  /// pipeline just passes frames through until Msckf::initialized().
  kAuto,
  /// Test-only: the ground-truth IMU state at the first frame (ground_truth_init.h). Explicit only,
  /// never a fallback: a real recording has no ground truth to lean on.
  kGroundTruth,
};

const char* toString(FeatureSource s);
const char* toString(InitMode m);
/// "events" | "gt" (also "gt_features"); false for anything else.
bool parseFeatureSource(const std::string& s, FeatureSource* out);
/// "auto" | "groundtruth"; false for anything else.
bool parseInitMode(const std::string& s, InitMode* out);

/// Prior of the ground-truth initialisation (kGroundTruth): how far the filter is told the truth
/// may be off. Small but not zero: a singular P0 would make the first updates ill-posed.
struct GroundTruthInitOptions {
  double sigma_theta = 1e-3;     ///< rad
  double sigma_position = 1e-3;  ///< m
  double sigma_velocity = 1e-2;  ///< m/s
  double sigma_bg = 1e-3;        ///< rad/s
  double sigma_ba = 1e-2;        ///< m/s^2
  /// Half-width of the central difference that gives the velocity from the ground-truth poses [s].
  double velocity_half_window = 0.005;
  std::string validate() const;
};

struct PipelineOptions {
  frontend::EventFrontendOptions frontend;
  msckf::MsckfOptions msckf;
  FeatureSource features = FeatureSource::kEvents;
  InitMode init = InitMode::kAuto;
  GroundTruthInitOptions groundtruth_init;
  /// Poses kept in the output trajectory [Hz]; 0 = one per processed frame. A pose is kept when
  /// at least 1 / output_rate has passed since the last kept one (IMU clock).
  double output_rate = 0.0;
  /// A frame is handed to the filter once an IMU sample at or after its IMU time plus this margin
  /// has been fed, so propagation interpolates instead of extrapolating [s]; finish() hands over
  /// the frames still waiting (the Msckf extrapolates up to propagator.max_extrapolation).
  double imu_margin = 0.005;
  /// Event cap per camera and frame interval, as events per pixel of that camera (kFixedRate;
  /// 0 = no cap). Above it the interval's events are subsampled evenly (odometry.h). 10: the
  /// busiest frames of the simulated hand-held room on the 160 x 120 rig reach 5.5 per pixel
  /// (they must pass untouched), while a time surface keeps only the latest event of a pixel,
  /// so past a few per pixel more events add work, not information (10 per pixel at 640 x 480
  /// and 30 Hz is 92 M events/s, beyond the busiest DSEC drives).
  double max_events_per_pixel = 10.0;
  /// A camera is dark in a frame interval when it has fewer than this fraction of the other
  /// camera's events while the other has at least one event per 100 pixels (0 = no check).
  double dark_camera_ratio = 0.05;

  /// Empty when valid, else "field: reason" with nested names ("msckf.updater.pixel_sigma: ...").
  std::string validate() const;

  /// The defaults for a rig: the tracker's pixel scales (feature spacing, KLT window, pyramid,
  /// feature count) follow the left image width (StereoTrackerOptions::forImageWidth).
  static PipelineOptions defaultsFor(const core::RigCalibration& rig);
};

/// How DatasetRunner streams a dataset directory.
struct RunnerOptions {
  /// Events are read in windows of this length (camera clock) [s]: memory is O(event rate x
  /// window), whatever the length of the recording.
  double event_window = 0.01;
  /// IMU samples are fed this far ahead of the data window (IMU clock) [s], so frames find their
  /// IMU when they are produced.
  double imu_lookahead = 0.05;
  /// Only this many seconds from the start of the data (0 = all).
  double max_duration = 0.0;
  std::string validate() const;
};

}  // namespace esvio::pipeline
