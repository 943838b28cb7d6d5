#include "estimator/msckf/dynamic_init_imu.h"

#include <Eigen/Dense>
#include <cmath>

#include "estimator/core/imu_interpolation.h"
#include "estimator/msckf/propagator.h"

namespace esvio::msckf::dyninit {

using core::ImuSample;

bool collectImu(const std::deque<ImuSample>& buf, double t0, double t1, double hold,
                std::vector<ImuSample>* seq) {
  return core::collectImu(buf, t0, t1, hold, kMaxImuGap, seq) == core::ImuSpan::kOk;
}

Preintegrated preintegrate(const std::vector<ImuSample>& seq, const Vec3& bg) {
  Preintegrated out;
  ImuState x;
  x.t = seq.front().t;
  x.bg = bg;
  Mat15 Phi_tot = Mat15::Identity(), Phi;
  for (size_t i = 1; i < seq.size(); ++i) {
    if (!(seq[i].t > seq[i - 1].t)) continue;
    x = Propagator::step(x, seq[i - 1], seq[i], 0.0, nullptr, &Phi, nullptr);
    Phi_tot = (Phi * Phi_tot).eval();
  }
  out.dt = seq.back().t - seq.front().t;
  out.dR = x.R_ItoG();
  out.dp = x.p_IinG;
  out.dv = x.v_IinG;
  out.J_bg = Phi_tot.block<3, 3>(0, 9);
  out.J_p_ba = Phi_tot.block<3, 3>(3, 12);
  out.J_v_ba = Phi_tot.block<3, 3>(6, 12);
  return out;
}

std::vector<Preintegrated> preintegrate(const std::vector<std::vector<ImuSample>>& seq,
                                        const Vec3& bg) {
  std::vector<Preintegrated> pre(seq.size());
  for (size_t k = 0; k < seq.size(); ++k) pre[k] = preintegrate(seq[k], bg);
  return pre;
}

bool fitGyroBias(const std::vector<std::vector<ImuSample>>& seq, const std::vector<Pose>& T_ItoW,
                 Vec3* bg_out) {
  const int n = static_cast<int>(T_ItoW.size());
  const std::vector<std::vector<ImuSample>>& pair_seq = seq;
  Vec3 bg = Vec3::Zero();
  std::vector<Preintegrated> pre(n - 1);
  for (int iter = 0; iter < 3; ++iter) {
    Mat3 H = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    for (int k = 0; k + 1 < n; ++k) {
      pre[k] = preintegrate(pair_seq[k], bg);
      const Mat3 dR_vis = T_ItoW[k].R().transpose() * T_ItoW[k + 1].R();
      const Vec3 r = core::logSO3(pre[k].dR.transpose() * dR_vis);
      H += pre[k].J_bg.transpose() * pre[k].J_bg;
      b += pre[k].J_bg.transpose() * r;
    }
    const Vec3 dbg = H.ldlt().solve(b);
    if (!dbg.allFinite()) return false;
    bg += dbg;
  }
  *bg_out = bg;
  return true;
}

double rotationResidualRms(const std::vector<Preintegrated>& pre, const std::vector<Pose>& T_ItoW) {
  const int n = static_cast<int>(T_ItoW.size());
  double sr = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const Mat3 dR_vis = T_ItoW[k].R().transpose() * T_ItoW[k + 1].R();
    sr += core::logSO3(pre[k].dR.transpose() * dR_vis).squaredNorm();
  }
  return std::sqrt(sr / (n - 1));
}

}  // namespace esvio::msckf::dyninit
