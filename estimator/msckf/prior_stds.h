#pragma once
// Prior standard deviations of a new filter state, as named fields instead of positional
// arguments (a missing one used to default to 0, i.e. silently "known exactly").
//  * PriorStds: the 15-dof IMU state of an initialiser (gravityAlignedPrior in initializer.h);
//    the static and the dynamic initialiser each have their own (InitializerOptions::prior,
//    DynamicInitializerOptions::prior: measured errors in the README).
//  * CalibrationPriorStds: the calibration blocks State appends when StateOptions enables them.
// The field names are the config keys (msckf.initializer.sigma_tilt, ...) and the names
// validate() reports.
#include <string>

namespace esvio::msckf {

struct PriorStds {
  double sigma_tilt = 0.02;      ///< rad, roll / pitch (about G's horizontal axes)
  double sigma_yaw = 1e-3;       ///< rad, yaw (gauge freedom)
  double sigma_position = 1e-3;  ///< m (gauge freedom)
  double sigma_velocity = 0.02;  ///< m/s
  double sigma_bg = 0.005;       ///< rad/s
  double sigma_ba = 0.05;        ///< m/s^2
  /// Empty when every std is finite and > 0, else "sigma_<name>: must be > 0".
  std::string validate() const;
};

struct CalibrationPriorStds {
  double sigma_ext_rot = 0.02;      ///< rad, T_CtoI rotation
  double sigma_ext_pos = 0.02;      ///< m, T_CtoI translation
  double sigma_focal_center = 5.0;  ///< px (fx, fy, cx, cy)
  double sigma_distortion = 0.01;   ///< distortion coefficients
  double sigma_time_offset = 0.01;  ///< s
  /// Empty when every std is finite and > 0, else "sigma_<name>: must be > 0".
  std::string validate() const;
};

}  // namespace esvio::msckf
