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
  if (!positive(velocity_half_window)) return "velocity_half_window: must be > 0 [s]";
  return "";
}

std::string PipelineOptions::validate() const {
  std::string e;
  if (!(e = frontend.validate()).empty()) return "frontend." + e;
  if (!(e = msckf.validate()).empty()) return "msckf." + e;
  if (!(e = groundtruth_init.validate()).empty()) return "groundtruth_init." + e;
  if (!std::isfinite(output_rate) || output_rate < 0.0)
    return "output_rate: must be >= 0 [Hz] (0 = every frame)";
  if (!std::isfinite(imu_margin) || imu_margin < 0.0) return "imu_margin: must be >= 0 [s]";
  return "";
}

PipelineOptions PipelineOptions::defaultsFor(const core::RigCalibration& rig) {
  PipelineOptions o;
  o.frontend.tracker = frontend::StereoTrackerOptions::forImageWidth(rig.cam[0].model.width());
  return o;
}

std::string RunnerOptions::validate() const {
  if (!positive(event_window)) return "event_window: must be > 0 [s]";
  if (!std::isfinite(imu_lookahead) || imu_lookahead < 0.0) return "imu_lookahead: must be >= 0 [s]";
  if (!std::isfinite(max_duration) || max_duration < 0.0)
    return "max_duration: must be >= 0 [s] (0 = all)";
  return "";
}

}  // namespace esvio::pipeline
