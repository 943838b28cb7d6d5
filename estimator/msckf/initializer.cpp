#include "estimator/msckf/initializer.h"

#include <cmath>
#include <string>
#include <utility>

namespace esvio::msckf {

const char* toString(InitMode m) {
  switch (m) {
    case InitMode::kAuto:
      return "auto";
    case InitMode::kStatic:
      return "static";
    case InitMode::kDynamic:
      return "dynamic";
  }
  return "?";
}

const char* toString(InitMethod m) {
  switch (m) {
    case InitMethod::kNone:
      return "none";
    case InitMethod::kExternal:
      return "external";
    case InitMethod::kStatic:
      return "static";
    case InitMethod::kDynamic:
      return "dynamic";
  }
  return "?";
}

std::string InitializerOptions::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (mode != InitMode::kAuto && mode != InitMode::kStatic && mode != InitMode::kDynamic)
    return "mode: not one of auto / static / dynamic";
  if (!pos(window)) return "window: must be > 0";
  if (!pos(max_accel_std)) return "max_accel_std: must be > 0";
  if (!pos(max_gyro_std)) return "max_gyro_std: must be > 0";
  if (!(std::isfinite(max_rest_disparity_px) && max_rest_disparity_px >= 0.0))
    return "max_rest_disparity_px: must be >= 0";
  if (min_rest_disparity_features < 1) return "min_rest_disparity_features: must be >= 1";
  if (std::string e = prior.validate(); !e.empty()) return e;
  const std::string e = dynamic.validate();
  if (!e.empty()) return "dynamic." + e;
  return "";
}

Mat3 gravityAlignedR_GtoI(const Vec3& up_in_I) {
  // Columns of R_GtoI are G's axes expressed in I.
  const Vec3 z = up_in_I.normalized();
  Vec3 x = Vec3::UnitX() - z * z.x();
  if (x.norm() < 0.1) x = Vec3::UnitY() - z * z.y();
  x.normalize();
  Mat3 R_GtoI;
  R_GtoI.col(0) = x;
  R_GtoI.col(1) = z.cross(x);
  R_GtoI.col(2) = z;
  return R_GtoI;
}

Mat15 gravityAlignedPrior(const Mat3& R_GtoI, const PriorStds& stds) {
  const double sigma_tilt = stds.sigma_tilt, sigma_yaw = stds.sigma_yaw;
  const double sigma_position = stds.sigma_position, sigma_velocity = stds.sigma_velocity;
  const double sigma_bg = stds.sigma_bg, sigma_ba = stds.sigma_ba;
  // Roll/pitch about G's horizontal axes, yaw about G's z. In the right-perturbation (IMU-frame)
  // error dtheta_I = R_GtoI dtheta_G.
  Mat3 Pth_G = Mat3::Zero();
  Pth_G.diagonal() << sigma_tilt * sigma_tilt, sigma_tilt * sigma_tilt, sigma_yaw * sigma_yaw;
  Mat15 P0 = Mat15::Zero();
  P0.block<3, 3>(0, 0) = R_GtoI * Pth_G * R_GtoI.transpose();
  P0.block<3, 3>(3, 3).diagonal().setConstant(sigma_position * sigma_position);
  P0.block<3, 3>(6, 6).diagonal().setConstant(sigma_velocity * sigma_velocity);
  P0.block<3, 3>(9, 9).diagonal().setConstant(sigma_bg * sigma_bg);
  P0.block<3, 3>(12, 12).diagonal().setConstant(sigma_ba * sigma_ba);
  return P0;
}

bool StaticInitializer::initialize(const std::deque<core::ImuSample>& buf, double t_end,
                                   double gravity, ImuState* imu, Mat15* P0,
                                   std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (buf.empty() || buf.front().t > t_end - opt_.window)
    return fail("not enough IMU data for the window");
  Vec3 sa = Vec3::Zero(), sw = Vec3::Zero();
  int n = 0;
  for (const auto& m : buf)
    if (m.t >= t_end - opt_.window && m.t <= t_end) {
      sa += m.a;
      sw += m.w;
      ++n;
    }
  if (n < 10) return fail("fewer than 10 IMU samples in the window");
  const Vec3 a_mean = sa / n, w_mean = sw / n;
  double va = 0.0, vw = 0.0;
  for (const auto& m : buf)
    if (m.t >= t_end - opt_.window && m.t <= t_end) {
      va += (m.a - a_mean).squaredNorm();
      vw += (m.w - w_mean).squaredNorm();
    }
  if (std::sqrt(va / (n - 1)) > opt_.max_accel_std) return fail("accelerometer not at rest");
  if (std::sqrt(vw / (n - 1)) > opt_.max_gyro_std) return fail("gyroscope not at rest");
  if (std::abs(a_mean.norm() - gravity) > 0.1 * gravity)
    return fail("mean specific force far from gravity");
  // z_G = up = a_mean direction.
  const Mat3 R_GtoI = gravityAlignedR_GtoI(a_mean);
  ImuState s;
  s.t = t_end;
  s.q_ItoG = Quat(Mat3(R_GtoI.transpose())).normalized();
  s.bg = w_mean;
  *imu = s;
  *P0 = gravityAlignedPrior(R_GtoI, opt_.prior);
  return true;
}

}  // namespace esvio::msckf
