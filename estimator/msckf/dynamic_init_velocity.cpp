#include "estimator/msckf/dynamic_init_velocity.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

namespace esvio::msckf::dyninit {

std::string solveVelocityGravity(const std::vector<Preintegrated>& pre,
                                 const std::vector<Pose>& T_ItoW, double gravity,
                                 double accelerometer_noise_density,
                                 const DynamicInitializerOptions& opt, VelocityGravity* out) {
  const int n = static_cast<int>(T_ItoW.size());
  char msg[160];
  // With ba, dp = dp0 + J_p_ba ba and dv = dv0 + J_v_ba ba (first order about ba = 0; |ba| ~
  // 0.05 m/s^2 makes the second order negligible), and a zero-mean prior row ba / sigma_ba: on a
  // drive without rotation ba and the tilt are not separable (a ba of g * 1 deg looks like 1 deg
  // of tilt), and the prior keeps the solve well posed; over a 2 s hand-held window ignoring ba
  // (~0.04 m/s^2) costs ~2 cm/s of velocity error at the newest frame.
  const int nv = 3 * n;
  const int nb = opt.estimate_ba ? 3 : 0;
  const int ng = nv;       // first gravity column
  const int nba = nv + 3;  // first ba column
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (n - 1) + nb, nv + 3 + nb);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(A.rows());
  const double sa = accelerometer_noise_density;
  for (int k = 0; k + 1 < n; ++k) {
    const double dt = pre[k].dt;
    const Mat3 Rk = T_ItoW[k].R();
    const double wp = 1.0 / opt.sigma_vision_position;
    // Without ba in the unknowns its prior enters the velocity rows as noise.
    const double sb = opt.estimate_ba ? 0.0 : opt.prior.sigma_ba;
    const double wv = 1.0 / std::sqrt(sa * sa * dt + sb * sb * dt * dt + 1e-12);
    const int r0 = 6 * k;
    // p_{k+1} - p_k - R_k dp0 = v_k dt + g dt^2 / 2 + R_k J_p_ba ba
    A.block<3, 3>(r0, 3 * k) = wp * dt * Mat3::Identity();
    A.block<3, 3>(r0, ng) = wp * 0.5 * dt * dt * Mat3::Identity();
    y.segment<3>(r0) = wp * (T_ItoW[k + 1].p - T_ItoW[k].p - Rk * pre[k].dp);
    // R_k dv0 = v_{k+1} - v_k - g dt - R_k J_v_ba ba
    A.block<3, 3>(r0 + 3, 3 * (k + 1)) = wv * Mat3::Identity();
    A.block<3, 3>(r0 + 3, 3 * k) = -wv * Mat3::Identity();
    A.block<3, 3>(r0 + 3, ng) = -wv * dt * Mat3::Identity();
    y.segment<3>(r0 + 3) = wv * Rk * pre[k].dv;
    if (nb) {
      A.block<3, 3>(r0, nba) = wp * Rk * pre[k].J_p_ba;
      A.block<3, 3>(r0 + 3, nba) = -wv * Rk * pre[k].J_v_ba;
    }
  }
  if (nb) A.block<3, 3>(6 * (n - 1), nba) = Mat3::Identity() / opt.prior.sigma_ba;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < A.cols()) return "velocity / gravity least squares is rank deficient";
  Eigen::VectorXd x = qr.solve(y);
  if (!x.allFinite()) return "velocity / gravity solution is not finite";
  out->gravity_magnitude = x.segment<3>(ng).norm();
  if (!(std::abs(out->gravity_magnitude - gravity) <= opt.max_gravity_error)) {
    std::snprintf(msg, sizeof msg, "gravity magnitude %.3f m/s^2, expected %.3f +- %.3f",
                  out->gravity_magnitude, gravity, opt.max_gravity_error);
    return msg;
  }
  // |g| known: g = |g| (b + B dg), the unknowns [v, dg (2), ba] re-solved a few times.
  Vec3 gdir = x.segment<3>(ng).normalized();
  Eigen::MatrixXd Ar(A.rows(), nv + 2 + nb);
  Ar.leftCols(nv) = A.leftCols(nv);
  if (nb) Ar.rightCols(nb) = A.rightCols(nb);
  for (int it = 0; it < 4; ++it) {
    // Tangent basis of the current direction.
    Vec3 tmp = std::abs(gdir.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    Eigen::Matrix<double, 3, 2> B;
    B.col(0) = (tmp - gdir * gdir.dot(tmp)).normalized();
    B.col(1) = gdir.cross(B.col(0));
    Ar.middleCols<2>(nv) = A.middleCols<3>(ng) * gravity * B;
    const Eigen::VectorXd yr = y - A.middleCols<3>(ng) * (gravity * gdir);
    const Eigen::VectorXd xr = Ar.colPivHouseholderQr().solve(yr);
    if (!xr.allFinite()) return "gravity refinement is not finite";
    gdir = (gdir + B * xr.segment<2>(nv)).normalized();
  }
  const Vec3 g_W = gravity * gdir;
  {
    Eigen::MatrixXd Af(A.rows(), nv + nb);
    Af.leftCols(nv) = A.leftCols(nv);
    if (nb) Af.rightCols(nb) = A.rightCols(nb);
    const Eigen::VectorXd xf = Af.colPivHouseholderQr().solve(y - A.middleCols<3>(ng) * g_W);
    x.head(nv) = xf.head(nv);
    if (nb) x.tail(nb) = xf.tail(nb);
  }
  if (!x.allFinite()) return "velocity solution is not finite";
  const Vec3 ba = nb ? Vec3(x.tail<3>()) : Vec3::Zero();
  out->v_IinW.resize(n);
  for (int k = 0; k < n; ++k) out->v_IinW[k] = x.segment<3>(3 * k);
  out->g_dir = gdir;
  out->g_W = g_W;
  out->ba = ba;
  return "";
}

}  // namespace esvio::msckf::dyninit
