#pragma once
// Initialisation of the MSCKF's IMU state (issue #6: static and dynamic, chosen automatically).
//
// Static: with the IMU at rest over a window, the mean specific force is R_ItoG^T (0, 0, g),
// which fixes roll and pitch, and the mean angular rate is the gyro bias. Yaw is unobservable and
// is chosen so that the IMU x axis projects onto G's x-z plane (the global frame starts aligned
// with the IMU frame up to gravity, as in the paper). Velocity and position are zero, the
// accelerometer bias starts at zero (its component along gravity is not separable from the
// magnitude of g, across gravity it is not observable at rest). Motion is detected by the sample
// standard deviation of the accelerometer norm.
// Dynamic (moving start): dynamic_initializer.h. The facade (msckf.h) chooses by `mode`.
#include <deque>
#include <string>

#include "estimator/core/imu.h"
#include "estimator/msckf/dynamic_initializer.h"
#include "estimator/msckf/prior_stds.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

/// Which initialiser the facade may use.
///  * kAuto: static when the IMU is at rest over `window`, otherwise dynamic once enough frames
///    are buffered (the dynamic initialiser itself rejects a window without motion, so a resting
///    start that has not yet filled the static window simply waits for it);
///  * kStatic / kDynamic: only that one.
enum class InitMode { kAuto, kStatic, kDynamic };

/// Which initialiser produced the state (MsckfStats::init_method).
enum class InitMethod { kNone, kExternal, kStatic, kDynamic };
const char* toString(InitMode m);
const char* toString(InitMethod m);

struct InitializerOptions {
  InitMode mode = InitMode::kAuto;
  // Static initialiser.
  double window = 1.0;          ///< s of IMU data averaged
  double max_accel_std = 0.08;  ///< m/s^2; above: moving, no initialisation
  double max_gyro_std = 0.02;   ///< rad/s
  /// Image check of the at-rest decision (the IMU cannot tell rest from constant velocity): mean
  /// left-camera pixel motion of the features shared by the oldest and the newest frame of the
  /// static window. Above it the rig is moving and the static initialiser is not used. 1 px
  /// tracking noise alone gives ~1.8 px (Rayleigh mean of the difference of two noisy pixels).
  /// 0 disables the check (IMU only).
  double max_rest_disparity_px = 4.0;
  int min_rest_disparity_features = 10;  ///< fewer shared features: the check does not apply
  /// Prior stds of the static initialiser's state (tilt 0.02 rad, velocity 0.02 m/s, bg 0.005
  /// rad/s, ba 0.05 m/s^2, yaw / position 1e-3: the PriorStds defaults).
  PriorStds prior;
  /// Dynamic initialiser (window of frames, rejection thresholds and its own prior stds).
  DynamicInitializerOptions dynamic;
  std::string validate() const;
};

/// R_GtoI of a gravity-aligned global frame G (z up) given the up direction expressed in I:
/// column 2 is `up_in_I` (normalised), column 0 is I's x axis projected onto the horizontal plane
/// (I's y axis if x is nearly vertical), i.e. yaw = 0 in the convention of both initialisers.
Mat3 gravityAlignedR_GtoI(const Vec3& up_in_I);

/// 15x15 prior in the IMU error order with roll/pitch std `sigma_tilt` and yaw std `sigma_yaw`
/// about G's axes (mapped into the right-perturbation IMU-frame error: dtheta_I = R_GtoI
/// dtheta_G), and isotropic stds for position, velocity and the biases.
Mat15 gravityAlignedPrior(const Mat3& R_GtoI, const PriorStds& stds);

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
