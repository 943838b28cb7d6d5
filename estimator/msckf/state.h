#pragma once
// MSCKF state (paper eqs. 1-6) and its error-state covariance with a variable layout.
//
// Conventions (fixed for the whole module):
//  * Orientations are stored as R_ItoG (q_ItoG), i.e. the inverse of the paper's {}^I_G q. The
//    error is right-multiplicative as in core::boxplus (paper eq. 8):  R_ItoG = R_hat Exp(dtheta).
//    Positions, velocities, biases, intrinsics and the time offset are additive.
//  * Extrinsics are stored as T_CtoI (core::RigCalibration's convention, the inverse of the
//    paper's {}^I_C q, {}^C p_I): R_CtoI = R_hat Exp(dphi), p_CinI = p_hat + dp.
//  * The time offset is Kalibr's timeshift_cam_imu: t_imu = t_cam + dt_cam_imu. A clone keyed by
//    camera time t_cam holds the IMU pose at IMU time t_cam + dt_cam_imu.
//  * IMU error-state order: [dtheta(3), dp_IinG(3), dv_IinG(3), dbg(3), dba(3)] (15).
//    Clone error order: [dtheta(3), dp(3)]; extrinsic: [dphi(3), dp(3)]; intrinsics:
//    [fx, fy, cx, cy, d0..d3] (8); map point: p_FinG (3); time offset: 1.
//  * Every variable owns a Block {offset, dim} into P. Variables are appended at the end of P and
//    removed by deleting their rows/columns (the OpenVINS layout), so offsets are not static;
//    calibration blocks exist only when the matching option is on.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "estimator/core/pose.h"
#include "estimator/core/rig.h"
#include "estimator/msckf/prior_stds.h"

namespace esvio::msckf {

using core::Mat3;
using core::Pose;
using core::Quat;
using core::Vec3;
using Mat15 = Eigen::Matrix<double, 15, 15>;
using Vec15 = Eigen::Matrix<double, 15, 1>;

/// Position of one variable's error in the covariance. offset < 0: not estimated.
struct Block {
  int offset = -1;
  int dim = 0;
  bool active() const { return offset >= 0; }
};

/// Inertial navigation state x_I (paper eq. 2) at time `t` (IMU clock).
struct ImuState {
  double t = 0.0;
  Quat q_ItoG = Quat::Identity();
  Vec3 p_IinG = Vec3::Zero();
  Vec3 v_IinG = Vec3::Zero();
  Vec3 bg = Vec3::Zero();  ///< gyroscope bias [rad/s]
  Vec3 ba = Vec3::Zero();  ///< accelerometer bias [m/s^2]
  Mat3 R_ItoG() const { return q_ItoG.toRotationMatrix(); }
  Pose T_ItoG() const { return Pose(q_ItoG, p_IinG); }
  /// this [+] dx with the 15-dof error order above.
  ImuState boxplus(const Vec15& dx) const;
};

struct Clone {
  Pose T_ItoG;  ///< IMU pose at IMU time key + dt_cam_imu
  Block block;
  Pose T_ItoG_fej;  ///< first estimate (the propagated pose at cloning, never updated)
};

struct MapPoint {
  Vec3 p_FinG = Vec3::Zero();
  Block block;
};

struct CameraState {
  Pose T_CtoI;
  core::CameraModel model;  ///< intrinsics F and distortion D live here
  Block extrinsics;         ///< active iff calib_extrinsics
  Block intrinsics;         ///< active iff calib_intrinsics
};

struct StateOptions {
  bool calib_extrinsics = false;
  bool calib_intrinsics = false;
  bool calib_time_offset = false;
  /// First-estimate Jacobians (Huang et al. FEJ-EKF, as OpenVINS): the propagation Jacobian is
  /// built from the first estimates of the IMU state and measurement Jacobians use the clones'
  /// first estimates, so the filter gains no information along the unobservable global yaw.
  /// Off by default: on the synthetic runs of tests/msckf it changed ATE by < 2 % either way
  /// (handheld 0.0372 -> 0.0369 %, driving 0.0671 -> 0.0681 %) and raised the position NEES
  /// of the online-calibration run from 2.3 to 7.8.
  bool fej = false;
  /// Empty when valid, else "field: reason".
  std::string validate() const { return ""; }
};

class State {
 public:
  State() = default;
  /// IMU block at offset 0 with covariance P_imu; calibration blocks appended after it with the
  /// prior standard deviations `calib` (only the blocks the options enable).
  State(const StateOptions& opt, const core::RigCalibration& rig, const ImuState& imu,
        const Mat15& P_imu, const CalibrationPriorStds& calib = {});

  const StateOptions& options() const { return opt_; }

  ImuState imu;
  /// First estimate of imu at imu.t: the propagated value before any update (FEJ).
  ImuState imu_fej;
  Block imu_block{0, 15};
  std::map<double, Clone> clones;           ///< keyed by camera timestamp
  std::map<uint64_t, MapPoint> map_points;  ///< empty until the voxel-map update plugs in
  CameraState cam[2];
  double dt_cam_imu = 0.0;
  Block time_offset;  ///< active iff calib_time_offset

  Eigen::MatrixXd P;  ///< error-state covariance

  int dim() const { return static_cast<int>(P.rows()); }

  /// Applies dx (size dim()) to every estimated variable (eq. 8 on the manifold parts).
  void boxplus(const Eigen::VectorXd& dx);

  /// Stochastic cloning at the current IMU time for camera time t_cam (OpenVINS augment_clone).
  /// w_I is the bias-corrected angular velocity at imu.t, used for the d(clone)/d(dt) Jacobian
  /// when the time offset is estimated: the clone is the pose at t_cam + dt, so
  ///   dtheta_clone = dtheta_I + w_I d(dt),  dp_clone = dp_I + v_IinG d(dt).
  /// Returns false if a clone with that key exists.
  bool augmentClone(double t_cam, const Vec3& w_I);

  /// Removes a clone and its rows/columns of P (marginalisation in an EKF).
  bool marginalizeClone(double t_cam);

  /// Appends a map point with cross-covariance P_xf (dim() x 3, may be empty) and P_ff.
  bool addMapPoint(uint64_t id, const Vec3& p_FinG, const Eigen::MatrixXd& P_xf,
                   const Eigen::Matrix3d& P_ff);
  bool marginalizeMapPoint(uint64_t id);

  /// Calls f(block) for every active block (for tests / debugging).
  void forEachBlock(const std::function<void(const Block&)>& f) const;

  /// Symmetrises P; returns false when P has a non-finite entry or a non-positive diagonal.
  bool enforceSymmetry();

  /// Copy of the current rig calibration as estimated.
  core::RigCalibration rig() const;

 private:
  void removeBlock(Block* b);
  Block appendBlock(int dim);
  template <class F>
  void forEachBlockMutable(F&& f);

  StateOptions opt_;
  core::ImuNoise imu_noise_;
};

}  // namespace esvio::msckf
