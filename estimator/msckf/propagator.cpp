#include "estimator/msckf/propagator.h"

#include <cmath>

#include "estimator/core/imu_interpolation.h"

namespace esvio::msckf {

using core::ImuSample;
using core::skew;

std::string PropagatorOptions::validate() const {
  const std::string e = noise.validate();
  if (!e.empty()) return "noise." + e;
  if (!std::isfinite(max_extrapolation) || max_extrapolation < 0.0)
    return "max_extrapolation: must be finite and >= 0";
  if (!std::isfinite(buffer_keep) || buffer_keep <= 0.0) return "buffer_keep: must be > 0";
  if (!(max_gap > 0.0 && max_gap <= 1e3)) return "max_gap: must be in (0, 1000] s";
  return "";
}

Vec15 imuBoxminus(const ImuState& a, const ImuState& b) {
  Vec15 d;
  d.segment<3>(0) = core::logSO3(b.R_ItoG().transpose() * a.R_ItoG());
  d.segment<3>(3) = a.p_IinG - b.p_IinG;
  d.segment<3>(6) = a.v_IinG - b.v_IinG;
  d.segment<3>(9) = a.bg - b.bg;
  d.segment<3>(12) = a.ba - b.ba;
  return d;
}

Propagator::Propagator(const PropagatorOptions& opt) : opt_(opt) {}

bool Propagator::feedImu(const ImuSample& m) {
  if (!std::isfinite(m.t) || !m.w.allFinite() || !m.a.allFinite()) return false;
  if (!buf_.empty() && m.t <= buf_.back().t) return false;
  buf_.push_back(m);
  return true;
}

bool Propagator::interpolate(double t, ImuSample* out) const {
  return core::imuAt(buf_, t, opt_.max_extrapolation, out);
}

bool Propagator::collect(double t0, double t1, std::vector<ImuSample>* seq) const {
  return core::collectImu(buf_, t0, t1, opt_.max_extrapolation, opt_.max_gap, seq) ==
         core::ImuSpan::kOk;
}

ImuState Propagator::step(const ImuState& x, const ImuSample& m0, const ImuSample& m1,
                          double gravity, const core::ImuNoise* noise, Mat15* Phi, Mat15* Q) {
  const double dt = m1.t - m0.t;
  const Vec3 g(0.0, 0.0, -gravity);
  const Vec3 w = 0.5 * (m0.w + m1.w) - x.bg;
  const Vec3 theta = w * dt;
  const Mat3 dR = core::expSO3(theta);
  const Mat3 R0 = x.R_ItoG();
  const Mat3 R1 = R0 * dR;
  const Vec3 a0 = m0.a - x.ba;
  const Vec3 a1 = m1.a - x.ba;

  ImuState o = x;
  o.t = m1.t;
  o.q_ItoG = Quat(R1).normalized();
  o.v_IinG = x.v_IinG + g * dt + 0.5 * dt * (R0 * a0 + R1 * a1);
  o.p_IinG = x.p_IinG + 0.5 * dt * (x.v_IinG + o.v_IinG);

  if (Phi || Q) {
    const Mat3 Jr = core::rightJacobianSO3(theta);
    // R1 = R0 Exp(dtheta0) dR  = R1 Exp(dR^T dtheta0);  w -> w - dbg: R1 Exp(-Jr dt dbg).
    const Mat3 dth_dth = dR.transpose();
    const Mat3 dth_dbg = -Jr * dt;
    // R a -> R Exp(e) a ~ R a - R [a]x e
    const Mat3 dv_dth = -0.5 * dt * (R0 * skew(a0) + R1 * skew(a1) * dth_dth);
    const Mat3 dv_dbg = -0.5 * dt * R1 * skew(a1) * dth_dbg;
    const Mat3 dv_dba = -0.5 * dt * (R0 + R1);
    if (Phi) {
      Phi->setIdentity();
      Phi->block<3, 3>(0, 0) = dth_dth;
      Phi->block<3, 3>(0, 9) = dth_dbg;
      Phi->block<3, 3>(6, 0) = dv_dth;
      Phi->block<3, 3>(6, 9) = dv_dbg;
      Phi->block<3, 3>(6, 12) = dv_dba;
      Phi->block<3, 3>(3, 0) = 0.5 * dt * dv_dth;
      Phi->block<3, 3>(3, 6) = dt * Mat3::Identity();
      Phi->block<3, 3>(3, 9) = 0.5 * dt * dv_dbg;
      Phi->block<3, 3>(3, 12) = 0.5 * dt * dv_dba;
    }
    if (Q && noise) {
      // Gyro and accel white noise act exactly like -dbg and -dba over the step, so their
      // Jacobians are the bias columns of Phi (with sign, which the outer product drops).
      Eigen::Matrix<double, 15, 3> Gw = Eigen::Matrix<double, 15, 3>::Zero();
      Eigen::Matrix<double, 15, 3> Ga = Eigen::Matrix<double, 15, 3>::Zero();
      Gw.block<3, 3>(0, 0) = dth_dbg;
      Gw.block<3, 3>(3, 0) = 0.5 * dt * dv_dbg;
      Gw.block<3, 3>(6, 0) = dv_dbg;
      Ga.block<3, 3>(3, 0) = 0.5 * dt * dv_dba;
      Ga.block<3, 3>(6, 0) = dv_dba;
      const double inv_dt = dt > 0.0 ? 1.0 / dt : 0.0;
      const double sw2 = noise->gyroscope_noise_density * noise->gyroscope_noise_density * inv_dt;
      const double sa2 =
          noise->accelerometer_noise_density * noise->accelerometer_noise_density * inv_dt;
      *Q = sw2 * Gw * Gw.transpose() + sa2 * Ga * Ga.transpose();
      Q->block<3, 3>(9, 9).diagonal().array() +=
          noise->gyroscope_random_walk * noise->gyroscope_random_walk * dt;
      Q->block<3, 3>(12, 12).diagonal().array() +=
          noise->accelerometer_random_walk * noise->accelerometer_random_walk * dt;
    }
  }
  return o;
}

bool Propagator::predictMean(const ImuState& x, double t_imu, ImuState* out) const {
  if (t_imu < x.t) return false;
  std::vector<ImuSample> seq;
  if (!collect(x.t, t_imu, &seq)) return false;
  ImuState cur = x;
  const double grav = opt_.noise.gravity_magnitude;
  for (size_t i = 1; i < seq.size(); ++i)
    cur = step(cur, seq[i - 1], seq[i], grav, nullptr, nullptr, nullptr);
  cur.t = t_imu;
  *out = cur;
  return true;
}

double Propagator::largestGap(double t0, double t1) const {
  return core::largestImuGap(buf_, t0, t1);
}

bool Propagator::propagateTo(State& s, double t_imu, Vec3* w_hat) {
  if (!std::isfinite(t_imu) || t_imu < s.imu.t) return false;
  std::vector<ImuSample> seq;
  if (!collect(s.imu.t, t_imu, &seq)) return false;
  Mat15 Phi_tot = Mat15::Identity(), Q_tot = Mat15::Zero(), Phi, Q;
  ImuState cur = s.imu;
  const double grav = opt_.noise.gravity_magnitude;
  for (size_t i = 1; i < seq.size(); ++i) {
    if (seq[i].t <= seq[i - 1].t) continue;
    cur = step(cur, seq[i - 1], seq[i], grav, &opt_.noise, &Phi, &Q);
    Phi_tot = (Phi * Phi_tot).eval();
    Q_tot = (Phi * Q_tot * Phi.transpose() + Q).eval();
  }
  cur.t = t_imu;
  if (w_hat) *w_hat = seq.back().w - cur.bg;
  if (s.options().fej && s.imu_fej.t == s.imu.t && t_imu > s.imu.t) {
    // FEJ: the pose/velocity columns of the orientation error, written with the endpoint
    // estimates (first estimate at the start, propagated mean at the end) instead of the
    // integrated accelerations. They equal the integrated ones when no update happened in
    // between, and otherwise keep Phi N(x_fej,k) = N(x_k+1) for the yaw direction
    // N(x) = [R^T e_z; -[p]x e_z; -[v]x e_z; 0; 0] (right-perturbed orientation error).
    const double T = t_imu - s.imu.t;
    const Vec3 g(0.0, 0.0, -grav);
    const ImuState& f0 = s.imu_fej;
    const Mat3 R0 = f0.R_ItoG();
    Phi_tot.block<3, 3>(0, 0) = cur.R_ItoG().transpose() * R0;
    Phi_tot.block<3, 3>(6, 0) = -skew(cur.v_IinG - f0.v_IinG - g * T) * R0;
    Phi_tot.block<3, 3>(3, 0) =
        -skew(cur.p_IinG - f0.p_IinG - f0.v_IinG * T - 0.5 * g * T * T) * R0;
  }
  s.imu = cur;
  s.imu_fej = cur;
  // P = Phi P Phi^T + Q on the IMU block; cross terms with every other variable get Phi.
  const int o = s.imu_block.offset, n = s.dim();
  Eigen::MatrixXd PhiP = Phi_tot * s.P.middleRows(o, 15);  // 15 x n
  s.P.middleRows(o, 15) = PhiP;
  s.P.middleCols(o, 15) = PhiP.transpose();
  s.P.block<15, 15>(o, o) = PhiP.middleCols(o, 15) * Phi_tot.transpose() + Q_tot;
  (void)n;
  prune(t_imu);
  return true;
}

void Propagator::prune(double t_state) {
  // Keep one sample at or before t_state - buffer_keep so interpolation still brackets.
  while (buf_.size() > 2 && buf_[1].t < t_state - opt_.buffer_keep) buf_.pop_front();
}

}  // namespace esvio::msckf
