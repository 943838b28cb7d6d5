#include "estimator/pipeline/pipeline_options.h"

#include <cmath>

namespace esvio::pipeline {

const char* toString(FeatureSource s) {
  switch (s) {
    case FeatureSource::kEvents: return "events";
    case FeatureSource::kGtFeatures: return "gt";
  }
  return "?";
}

const char* toString(InitMode m) {
  switch (m) {
    case InitMode::kAuto: return "auto";
    case InitMode::kGroundTruth: return "groundtruth";
  }
  return "?";
}

bool parseFeatureSource(const std::string& s, FeatureSource* out) {
  if (s == "events") *out = FeatureSource::kEvents;
  else if (s == "gt" || s == "gt_features") *out = FeatureSource::kGtFeatures;
  else return false;
  return true;
}

bool parseInitMode(const std::string& s, InitMode* out) {
  if (s == "auto") *out = InitMode::kAuto;
  else if (s == "groundtruth") *out = InitMode::kGroundTruth;
  else return false;
  return true;
}

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
}  // namespace

std::string GroundTruthInitOptions::validate() const {
  if (!positive(sigma_theta)) return "sigma_theta: must be > 0 [rad]";
  if (!positive(sigma_position)) return "sigma_position: must be > 0 [m]";
  if (!positive(sigma_velocity)) return "sigma_velocity: must be > 0 [m/s]";
  if (!positive(sigma_bg)) return "sigma_bg: must be > 0 [rad/s]";
  if (!positive(sigma_ba)) return "sigma_ba: must be > 0 [m/s^2]";
  if (!(positive(velocity_half_window) && velocity_half_window <= 1.0))
    return "velocity_half_window: must be in (0, 1] s";
  return "";
}

std::string PipelineOptions::validate() const {
  std::string e;
  if (!(e = frontend.validate()).empty()) return "frontend." + e;
  if (!(e = msckf.validate()).empty()) return "msckf." + e;
  if (!(e = groundtruth_init.validate()).empty()) return "groundtruth_init." + e;
  if (!(output_rate >= 0.0 && output_rate <= 10000.0))
    return "output_rate: must be in [0, 10000] Hz (0 = every frame)";
  // A frame waits for IMU up to this far ahead: beyond a second it waits for data that a
  // propagation would extrapolate over anyway.
  if (!(imu_margin >= 0.0 && imu_margin <= 1.0)) return "imu_margin: must be in [0, 1] s";
  // Below 0.01 events per pixel a frame has too few events to render a time surface from.
  if (!(max_events_per_pixel == 0.0 ||
        (max_events_per_pixel >= 0.01 && max_events_per_pixel <= 1000.0)))
    return "max_events_per_pixel: must be 0 (no cap) or in [0.01, 1000]";
  if (!(dark_camera_ratio >= 0.0 && dark_camera_ratio < 1.0))
    return "dark_camera_ratio: must be in [0, 1)";
  return "";
}

PipelineOptions PipelineOptions::defaultsFor(const core::RigCalibration& rig) {
  PipelineOptions o;
  o.frontend.tracker = frontend::StereoTrackerOptions::forImageWidth(rig.cam[0].model.width());
  return o;
}

std::string RunnerOptions::validate() const {
  // Windows below 0.1 ms make millions of reads per second of data (a hang, not an error);
  // above 10 s the events of one window of a busy recording no longer fit in memory.
  if (!(event_window >= 1e-4 && event_window <= 10.0))
    return "event_window: must be in [0.0001, 10] s";
  if (!(imu_lookahead >= 0.0 && imu_lookahead <= 10.0))
    return "imu_lookahead: must be in [0, 10] s";
  if (!std::isfinite(max_duration) || max_duration < 0.0)
    return "max_duration: must be >= 0 [s] (0 = all)";
  return "";
}

}  // namespace esvio::pipeline
