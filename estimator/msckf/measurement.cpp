#include "estimator/msckf/measurement.h"

namespace esvio::msckf {

bool projectFeature(const Pose& T_ItoG, const CameraState& cam, const Vec3& p_FinG,
                    core::Vec2* uv, ProjectionJacobians* J, double* depth) {
  return projectFeature(T_ItoG.R(), T_ItoG.p, cam.T_CtoI.R(), cam, p_FinG, uv, J, depth);
}

bool projectFeature(const Mat3& R_ItoG, const Vec3& p_IinG, const Mat3& R_CtoI,
                    const CameraState& cam, const Vec3& p_FinG, core::Vec2* uv,
                    ProjectionJacobians* J, double* depth) {
  const Vec3 p_FinI = R_ItoG.transpose() * (p_FinG - p_IinG);
  const Vec3 p_FinC = R_CtoI.transpose() * (p_FinI - cam.T_CtoI.p);
  if (depth) *depth = p_FinC.z();
  if (!(p_FinC.z() > 1e-6)) return false;
  const double iz = 1.0 / p_FinC.z();
  const core::Vec2 xn(p_FinC.x() * iz, p_FinC.y() * iz);
  if (!J) {
    *uv = cam.model.distort(xn);
    return true;
  }
  core::Mat22 H_xn;
  core::Mat24 H_F, H_D;
  *uv = cam.model.distort(xn, &H_xn, &H_F, &H_D);
  Mat23 dxn_dpc;
  dxn_dpc << iz, 0.0, -p_FinC.x() * iz * iz, 0.0, iz, -p_FinC.y() * iz * iz;
  const Mat23 H_pc = H_xn * dxn_dpc;           // d uv / d p_FinC
  const Mat23 H_pi = H_pc * R_CtoI.transpose();  // d uv / d p_FinI
  J->H_clone.leftCols<3>() = H_pi * core::skew(p_FinI);
  J->H_clone.rightCols<3>() = -H_pi * R_ItoG.transpose();
  J->H_f = H_pi * R_ItoG.transpose();
  J->H_ext.leftCols<3>() = H_pc * core::skew(p_FinC);
  J->H_ext.rightCols<3>() = -H_pi;
  J->H_intr.leftCols<4>() = H_F;
  J->H_intr.rightCols<4>() = H_D;
  return true;
}

}  // namespace esvio::msckf
