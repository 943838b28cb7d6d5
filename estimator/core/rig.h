#pragma once
// Stereo event-camera rig with IMU: the shared description that the simulator writes and the
// estimator reads (Kalibr camchain + imu yaml, see estimator/io/calibration_io.h).
#include <array>
#include <string>

#include "estimator/core/camera.h"
#include "estimator/core/imu.h"
#include "estimator/core/pose.h"

namespace esvio::core {

struct CameraCalibration {
  CameraModel model;
  /// Camera-to-IMU transform (x_I = T_CtoI * x_C). Kalibr stores the inverse, T_cam_imu = T_ItoC.
  Pose T_CtoI;
};

struct RigCalibration {
  std::array<CameraCalibration, 2> cam;  ///< 0 = left, 1 = right
  /// Kalibr's timeshift_cam_imu: t_imu = t_cam + timeshift_cam_imu [s].
  double timeshift_cam_imu = 0.0;
  ImuNoise imu;

  /// Left camera to right camera: x_C1 = T_C0toC1 * x_C0.
  Pose T_C0toC1() const { return cam[1].T_CtoI.inverse() * cam[0].T_CtoI; }
  /// Distance between the two optical centres [m].
  double baseline() const { return T_C0toC1().p.norm(); }

  /// Empty when valid, else "cam0.intrinsics: ..." etc.
  std::string validate() const;
};

}  // namespace esvio::core
