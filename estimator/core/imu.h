#pragma once
// IMU measurement and noise model (Kalibr's continuous-time parameters, SI units).
#include <string>

#include "estimator/core/so3.h"

namespace esvio::core {

struct ImuSample {
  double t = 0.0;        ///< seconds
  Vec3 w = Vec3::Zero(); ///< angular velocity of I in G, expressed in I [rad/s]
  Vec3 a = Vec3::Zero(); ///< specific force in I [m/s^2] (reads +g upward at rest)
};

/// Kalibr imu.yaml parameters. Discrete white-noise sigma = density / sqrt(dt);
/// discrete bias random-walk step sigma = random_walk * sqrt(dt).
struct ImuNoise {
  double gyroscope_noise_density = 1.6968e-4;      ///< rad/s/sqrt(Hz)
  double gyroscope_random_walk = 1.9393e-5;        ///< rad/s^2/sqrt(Hz)
  double accelerometer_noise_density = 2.0e-3;     ///< m/s^2/sqrt(Hz)
  double accelerometer_random_walk = 3.0e-3;       ///< m/s^3/sqrt(Hz)
  double update_rate = 1000.0;                     ///< Hz
  double gravity_magnitude = 9.81;                 ///< m/s^2

  /// Empty string when valid, otherwise "field: reason" for the first bad field.
  std::string validate() const;
};

}  // namespace esvio::core
