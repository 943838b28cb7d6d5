#include "estimator/core/imu.h"

#include <cmath>

namespace esvio::core {

std::string ImuNoise::validate() const {
  auto bad = [](double v) { return !std::isfinite(v) || v < 0.0; };
  if (bad(gyroscope_noise_density)) return "gyroscope_noise_density: must be finite and >= 0";
  if (bad(gyroscope_random_walk)) return "gyroscope_random_walk: must be finite and >= 0";
  if (bad(accelerometer_noise_density)) return "accelerometer_noise_density: must be finite and >= 0";
  if (bad(accelerometer_random_walk)) return "accelerometer_random_walk: must be finite and >= 0";
  if (!std::isfinite(update_rate) || update_rate <= 0.0) return "update_rate: must be > 0";
  if (!std::isfinite(gravity_magnitude) || gravity_magnitude <= 0.0)
    return "gravity_magnitude: must be > 0";
  return "";
}

}  // namespace esvio::core
