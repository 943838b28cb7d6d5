#include "estimator/msckf/prior_stds.h"

#include <cmath>
#include <utility>

namespace esvio::msckf {

namespace {

template <std::size_t N>
std::string firstNotPositive(const std::pair<const char*, double> (&stds)[N]) {
  for (const auto& [name, v] : stds)
    if (!(std::isfinite(v) && v > 0.0)) return std::string(name) + ": must be > 0";
  return "";
}

}  // namespace

std::string PriorStds::validate() const {
  const std::pair<const char*, double> stds[] = {{"sigma_tilt", sigma_tilt},
                                                 {"sigma_yaw", sigma_yaw},
                                                 {"sigma_position", sigma_position},
                                                 {"sigma_velocity", sigma_velocity},
                                                 {"sigma_bg", sigma_bg},
                                                 {"sigma_ba", sigma_ba}};
  return firstNotPositive(stds);
}

std::string CalibrationPriorStds::validate() const {
  const std::pair<const char*, double> stds[] = {{"sigma_ext_rot", sigma_ext_rot},
                                                 {"sigma_ext_pos", sigma_ext_pos},
                                                 {"sigma_focal_center", sigma_focal_center},
                                                 {"sigma_distortion", sigma_distortion},
                                                 {"sigma_time_offset", sigma_time_offset}};
  return firstNotPositive(stds);
}

}  // namespace esvio::msckf
