#include "estimator/core/rig.h"

#include <cmath>

namespace esvio::core {

std::string RigCalibration::validate() const {
  for (int i = 0; i < 2; ++i) {
    const std::string prefix = "cam" + std::to_string(i) + ".";
    const std::string e = cam[i].model.validate();
    if (!e.empty()) return prefix + e;
    if (!cam[i].T_CtoI.p.allFinite() || !cam[i].T_CtoI.q.coeffs().allFinite())
      return prefix + "T_cam_imu: not finite";
  }
  if (!std::isfinite(timeshift_cam_imu)) return "timeshift_cam_imu: not finite";
  const std::string e = imu.validate();
  if (!e.empty()) return "imu." + e;
  return "";
}

}  // namespace esvio::core
