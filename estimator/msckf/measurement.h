#pragma once
// Measurement model h(x) of a point feature (paper eq. 13) and its Jacobians.
//   p_FinI = R_ItoG^T (p_FinG - p_IinG)        (clone pose at the observation time)
//   p_FinC = R_CtoI^T (p_FinI - p_CinI)        (extrinsics of camera c)
//   uv     = distort((X/Z, Y/Z); F, D)          (core::CameraModel)
// Right perturbations as in state.h: R = R_hat Exp(d), so
//   d p_FinI / d theta_clone = [p_FinI]x,  d p_FinC / d phi_ext = [p_FinC]x.
#include <Eigen/Core>

#include "estimator/msckf/state.h"

namespace esvio::msckf {

using Mat26 = Eigen::Matrix<double, 2, 6>;
using Mat28 = Eigen::Matrix<double, 2, 8>;
using Mat23 = Eigen::Matrix<double, 2, 3>;

struct ProjectionJacobians {
  Mat26 H_clone;  ///< w.r.t. [dtheta, dp] of the clone
  Mat26 H_ext;    ///< w.r.t. [dphi, dp] of T_CtoI
  Mat28 H_intr;   ///< w.r.t. [fx, fy, cx, cy, D0..D3]
  Mat23 H_f;      ///< w.r.t. p_FinG
};

/// Pixel of p_FinG seen from clone pose T_ItoG through camera `cam`. False if the point is not in
/// front of the camera (Z <= 1e-6). Jacobians optional.
bool projectFeature(const Pose& T_ItoG, const CameraState& cam, const Vec3& p_FinG,
                    core::Vec2* uv, ProjectionJacobians* J = nullptr, double* depth = nullptr);
/// The same with the rotations already as matrices (R_ItoG = T_ItoG.R(), R_CtoI =
/// cam.T_CtoI.R()): bit-identical results, for callers projecting many points from one pose.
bool projectFeature(const Mat3& R_ItoG, const Vec3& p_IinG, const Mat3& R_CtoI,
                    const CameraState& cam, const Vec3& p_FinG, core::Vec2* uv,
                    ProjectionJacobians* J = nullptr, double* depth = nullptr);

}  // namespace esvio::msckf
