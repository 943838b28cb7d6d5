#pragma once
// Run-time plausibility of the filter beyond the numerical checks of Msckf (non-finite state,
// covariance that lost positivity): two faults the numbers alone do not show.
//
//  * No features for longer than max_featureless_time: the frames handed to the filter carry no
//    valid observation (a blind camera, a blank view, a front-end that lost everything), so the
//    filter dead-reckons on the IMU alone. A consumer IMU drifts by decimetres within seconds
//    (0.05 m/s^2 of bias error is 0.1 m after 2 s), so past the bound the estimate is no longer
//    odometry. The stretch is measured from the last frame with features (or the
//    initialisation) to the frame at hand, so frames that do not come at all count as well.
//  * A pose jump beyond physical motion: between two consecutive processed frames the position
//    moved faster than max_speed or the orientation turned faster than max_angular_rate (plus a
//    small slack for a legitimate update correction), or the velocity state itself exceeds
//    max_speed. A filter that runs off usually shows it here long before anything turns NaN.
//
// The monitor only detects and words the fault; the Msckf counts it and resets (msckf.h).
#include <string>

#include "estimator/msckf/state.h"

namespace esvio::msckf {

struct FaultOptions {
  /// Longest time without a frame that carries a valid observation, after initialisation [s];
  /// 0 = never a fault. 2 s: a blackout of a second (a covered lens, a dark corridor) is ridden
  /// out on the IMU; longer is drift, not odometry.
  double max_featureless_time = 2.0;
  /// Fastest plausible motion of the rig. Defaults allow any hand-held, vehicle or drone motion
  /// (50 m/s = 180 km/h; 35 rad/s = 2000 deg/s, the largest common gyro range).
  double max_speed = 50.0;         ///< m/s
  double max_angular_rate = 35.0;  ///< rad/s
  /// What one update may move the pose on top of the motion bound between two frames: an update
  /// legitimately corrects by the state's uncertainty (mm to cm after initialisation).
  double position_slack = 0.1;   ///< m
  double rotation_slack = 0.05;  ///< rad (~3 deg)
  std::string validate() const;
};

class FaultMonitor {
 public:
  explicit FaultMonitor(const FaultOptions& opt = {}) : opt_(opt) {}

  /// The filter (re)starts at this state: both clocks begin here.
  void start(const ImuState& x);
  /// A frame at IMU time t with `valid_observations` usable observations, before its update.
  /// Returns the fault ("no features for 1.23 s (bound ...)") or "" when none.
  std::string checkFeatures(double t, std::size_t valid_observations);
  /// The state after the frame's update. Returns the fault ("pose jump: ...") or ""; the state
  /// becomes the reference for the next frame when it is plausible.
  std::string checkMotion(const ImuState& x);

  /// IMU time of the last frame checkFeatures saw with a valid observation (or of start()): the
  /// one clock of the featureless stretch, for the fault and for Msckf's imu_only_max_s.
  double lastFeatureTime() const { return t_last_features_; }
  const FaultOptions& options() const { return opt_; }

 private:
  FaultOptions opt_;
  bool started_ = false;
  double t_last_features_ = 0.0;
  ImuState last_;
};

}  // namespace esvio::msckf
