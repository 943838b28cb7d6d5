#pragma once
// Chooses the next render time so that linear interpolation of log intensity between renders is
// accurate (ESIM's adaptive sampling): no pixel's log intensity may change by more than
// max_log_change, and no image point may move by more than max_pixel_motion, between two renders.
// Both rates are predicted from the most recent interval (the change rate is locally smooth).
#include <opencv2/core.hpp>

#include <string>

namespace esvio::sim {

struct AdaptiveSamplingOptions {
  /// Log units between renders. ESIM's default: an edge then crosses a pixel in a few renders and
  /// its events are timed by linear interpolation (test: MovingEdgeTimestamps...).
  double max_log_change = 0.5;
  double max_pixel_motion = 0.5;  ///< pixels between renders
  double min_rate_hz = 200.0;     ///< at least this many renders per second
  /// At most this many: a cap on cost. Events between renders are timed by linear interpolation,
  /// so their timing error is below 1 / max_rate_hz (0.2 ms) where the cap binds.
  double max_rate_hz = 5000.0;

  std::string validate() const;
};

class AdaptiveSampler {
 public:
  explicit AdaptiveSampler(const AdaptiveSamplingOptions& options);

  /// Next interval [s] given the largest |dL/dt| over the image [1/s] and the largest image
  /// speed of any point [px/s] (from the motion field, or a bound from the camera motion).
  double nextInterval(double max_abs_dlogI_dt, double max_pixel_speed) const;

  /// Largest |L1 - L0| / dt over two log-intensity images (CV_64FC1 or CV_32FC1).
  static double maxLogRate(const cv::Mat& L0, const cv::Mat& L1, double dt);

 private:
  AdaptiveSamplingOptions opt_;
};

}  // namespace esvio::sim
