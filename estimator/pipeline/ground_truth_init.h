#pragma once
// Test-only initialisation of the filter from ground truth (InitMode::kGroundTruth).
//
// At IMU time t:
//  * pose: groundtruth.txt (TUM, T_ItoG) interpolated at t (core::interpolateAt: slerp + linear);
//  * velocity: central difference of the interpolated positions,
//      v(t) = (p(t + h) - p(t - h)) / (2h),  h = GroundTruthInitOptions::velocity_half_window,
//    one-sided at the ends of the file. The simulator writes the spline at 200 Hz, so with the
//    default h = 5 ms the difference spans about two samples; its error is the truncation term
//    h^2/6 |p'''| plus the chord error of the linear interpolation, < 1e-3 m/s for the handheld
//    and driving trajectories (p''' of a few m/s^3). The spline's exact velocity is not in the
//    dataset, so this is the best a dataset consumer can do; the prior sigma_velocity (1 cm/s)
//    covers it.
//  * biases: imu_bias.csv (the simulator's true biases, "t,bgx,bgy,bgz,bax,bay,baz") at the last
//    sample at or before t when the file exists, else zero.
// The global frame is the ground truth's, so the estimate is directly comparable (evo still
// aligns).
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/msckf/state.h"
#include "estimator/pipeline/pipeline_options.h"

namespace esvio::pipeline {

struct BiasSample {
  double t = 0.0;
  core::Vec3 bg = core::Vec3::Zero();
  core::Vec3 ba = core::Vec3::Zero();
};

/// Reads imu_bias.csv; throws io::InputError "path:LINE: what" for a bad header, bad numbers or
/// non-increasing t.
std::vector<BiasSample> readImuBiasCsv(const std::string& path);

class GroundTruthInitializer {
 public:
  /// T_ItoG must be time-sorted (as io::readTrajectory returns it); biases may be empty.
  GroundTruthInitializer(core::Trajectory T_ItoG, std::vector<BiasSample> biases,
                         const GroundTruthInitOptions& options);

  /// State at IMU time t and the prior covariance (diagonal, from the options' sigmas). False
  /// when t is outside the ground truth.
  bool stateAt(double t, msckf::ImuState* x, msckf::Mat15* P0) const;

  const core::Trajectory& trajectory() const { return gt_; }

 private:
  core::Trajectory gt_;
  std::vector<BiasSample> biases_;
  GroundTruthInitOptions opt_;
};

}  // namespace esvio::pipeline
