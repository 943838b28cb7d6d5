#pragma once
// Rotation between two frame times from the gyroscope, for the KLT's initial guess (issue #13,
// "IMU-aided prediction"). At 1-1.5 rad/s hand-held a 30 Hz frame moves features by 15-25 px at
// VGA, most of it from rotation; a point far away moves under a pure rotation R_C0toC1 by the
// infinite homography K R K^-1, independent of its depth, so the gyro alone predicts most of the
// motion. Translation (depth dependent) is left to the KLT.
//
// Samples are kept as given (IMU clock, seconds); the angular rate is interpolated linearly
// between them (core/imu_interpolation.h, the filter's interpolation) and integrated by the
// midpoint rule on each piece: R_I1toI0 = prod Exp((w - bg) dt) (x_I0 = R_I1toI0 x_I1). The bias bg
// is whatever the caller last set (the filter's estimate once it runs; zero before).
#include <deque>

#include "estimator/core/imu.h"
#include "estimator/core/so3.h"

namespace esvio::frontend {

class GyroIntegrator {
 public:
  /// Appends a sample. Non-finite rates and samples not after the last one are ignored
  /// (returns false): the prediction is a guess, and the filter reports bad IMU data itself.
  bool add(double t, const core::Vec3& w);
  void setBias(const core::Vec3& bg) { bg_ = bg; }
  const core::Vec3& bias() const { return bg_; }

  /// Rotation of the IMU at t1 relative to t0 (x_I0 = R_I1toI0 x_I1), t0 <= t1. False when the
  /// samples do not cover [t0, t1] or a gap between samples exceeds max_gap (no guessing across
  /// a dropout).
  bool rotation(double t0, double t1, core::Mat3* R_I1toI0) const;

  /// Drops samples that no query at or after t needs (keeps the last one at or before t).
  void discardBefore(double t);
  size_t size() const { return s_.size(); }

  /// Longest interval between two samples the integration bridges [s].
  double max_gap = 0.05;

 private:
  core::Vec3 rateAt(size_t k, double t) const;  ///< between sample k and k + 1
  std::deque<core::ImuSample> s_;
  core::Vec3 bg_ = core::Vec3::Zero();
};

}  // namespace esvio::frontend
