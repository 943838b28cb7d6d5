#pragma once
// Static initialisation: with the IMU at rest over a window, the mean specific force is
// R_ItoG^T (0, 0, g), which fixes roll and pitch, and the mean angular rate is the gyro bias.
// Yaw is unobservable and is chosen so that the IMU x axis projects onto G's x-z plane (the
// global frame starts aligned with the IMU frame up to gravity, as in the paper). Velocity and
// position are zero, the accelerometer bias starts at zero (its component along gravity is not
// separable from the magnitude of g, across gravity it is not observable at rest).
// Motion is detected by the sample standard deviation of the accelerometer norm.
// Dynamic initialisation (moving start) is not implemented yet.
#include <deque>
#include <string>

#include "estimator/core/imu.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

struct InitializerOptions {
  double window = 1.0;          ///< s of IMU data averaged
  double max_accel_std = 0.08;  ///< m/s^2; above: moving, no initialisation
  double max_gyro_std = 0.02;   ///< rad/s
  double sigma_tilt = 0.02;     ///< rad, prior std of roll/pitch
  double sigma_yaw = 1e-3;      ///< rad, prior std of yaw (gauge freedom)
  double sigma_position = 1e-3; ///< m (gauge freedom)
  double sigma_velocity = 0.02; ///< m/s
  double sigma_bg = 0.005;      ///< rad/s
  double sigma_ba = 0.05;       ///< m/s^2
  std::string validate() const;
};

class StaticInitializer {
 public:
  explicit StaticInitializer(const InitializerOptions& opt = {}) : opt_(opt) {}
  /// Uses the samples in [t_end - window, t_end]. True on success (imu, P0 filled, imu->t =
  /// t_end). why (optional) explains a failure.
  bool initialize(const std::deque<core::ImuSample>& buf, double t_end, double gravity,
                  ImuState* imu, Mat15* P0, std::string* why = nullptr) const;

 private:
  InitializerOptions opt_;
};

}  // namespace esvio::msckf
