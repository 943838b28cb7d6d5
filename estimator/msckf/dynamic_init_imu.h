#pragma once
// Dynamic initialiser, internal: IMU preintegration between frames and the gyro bias from the
// vision relative rotations (step 2 of dynamic_initializer.h).
#include <deque>
#include <vector>

#include "estimator/core/imu.h"
#include "estimator/core/pose.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf::dyninit {

/// Longest interval between IMU samples the initialiser integrates across [s]: the default of
/// PropagatorOptions::max_gap (20x the interval of a 200 Hz IMU).
constexpr double kMaxImuGap = 0.1;

/// IMU samples covering [t0, t1], linearly interpolated at both ends (core::collectImu); the
/// first / last sample may be held for up to `hold` seconds. False when the buffer does not
/// cover [t0, t1] or has a gap longer than kMaxImuGap there.
bool collectImu(const std::deque<core::ImuSample>& buf, double t0, double t1, double hold,
                std::vector<core::ImuSample>* seq);

struct Preintegrated {
  double dt = 0.0;
  Mat3 dR = Mat3::Identity();
  Vec3 dp = Vec3::Zero();
  Vec3 dv = Vec3::Zero();
  Mat3 J_bg = Mat3::Zero();    ///< d Log(dR) (right perturbation) / d bg
  Mat3 J_p_ba = Mat3::Zero();  ///< d dp / d ba (first-order, from the same Phi)
  Mat3 J_v_ba = Mat3::Zero();  ///< d dv / d ba
};

/// The filter's discrete IMU model (Propagator::step) from the identity with zero gravity and
/// ba = 0: dR, dp, dv in the IMU frame of the first sample.
Preintegrated preintegrate(const std::vector<core::ImuSample>& seq, const Vec3& bg);

/// Preintegration of every pair seq[k] (frame k -> k + 1) at bg.
std::vector<Preintegrated> preintegrate(const std::vector<std::vector<core::ImuSample>>& seq,
                                        const Vec3& bg);

/// Gyro bias from the relative rotations of the IMU poses T_ItoW (one per frame; pair k is seq[k]):
/// Log(dR_imu(bg)^T dR_vis) = J_bg dbg, linear least squares from bg = 0, re-integrated three
/// times (OpenVINS / VINS-Mono gyro-bias step). False when the system is singular.
bool fitGyroBias(const std::vector<std::vector<core::ImuSample>>& seq,
                 const std::vector<Pose>& T_ItoW, Vec3* bg);

/// RMS over the pairs of |Log(dR_imu^T dR_vis)| for the pairs `pre` (preintegrated at the bias).
double rotationResidualRms(const std::vector<Preintegrated>& pre, const std::vector<Pose>& T_ItoW);

}  // namespace esvio::msckf::dyninit
