#pragma once
// The bundled example pair examples/gt.tum + examples/est.tum, generated deterministically:
//  * ground truth: 45 s of smooth 6-DoF motion (SmoothMotion, ~90 m of path) at 100 Hz;
//  * estimate: 50 Hz, stamps 4 ms late plus +-0.5 ms jitter, starting 0.5 s after and ending
//    0.5 s before the ground truth, expressed in its own world frame E (a yaw + translation away
//    from G, as a VIO's start frame is), with VIO-like drift integrated along the path — yaw
//    random walk + bias (1.5 deg/min), 0.5 % scale error, position random walk of 1 cm/sqrt(m) — and white noise of
//    3 mm and 0.1 deg per pose.
// Regenerate with `esvio_make_eval_examples <repo>/examples` (test_eval checks the committed files
// equal this generator's output).
#include <cmath>

#include "estimator/core/pose.h"
#include "tests/eval/eval_test_util.h"

namespace esvio::test {

struct ExamplePair {
  core::Trajectory gt;   ///< T_ItoG
  core::Trajectory est;  ///< T_ItoE
};

inline ExamplePair makeExamplePair(std::uint64_t seed = 20240611) {
  const SmoothMotion motion;
  Gauss g(seed);
  const double t0 = 1700000000.0;
  const double duration = 45.0;
  ExamplePair out;
  for (int k = 0; k <= 4500; ++k) {
    const double t = 0.01 * k;
    out.gt.push_back({t0 + t, motion.at(t)});
  }

  // Frame of the estimate: x_G = R_EtoG x_E + p_EinG.
  const core::Pose T_EtoG(core::Quat(Eigen::AngleAxisd(0.6, core::Vec3::UnitZ())),
                          core::Vec3(1.5, -2.0, 0.3));
  const core::Pose T_GtoE = T_EtoG.inverse();
  const double kDeg = M_PI / 180.0;
  const double yaw_bias = 1.5 * kDeg / 60.0;   // rad/s
  const double yaw_rw = 0.05 * kDeg;           // rad/sqrt(s)
  const double scale_err = 0.005;
  const double pos_rw = 0.01;                  // m/sqrt(m)
  const double sigma_p = 0.003;                // m
  const double sigma_r = 0.1 * kDeg;           // rad

  double yaw_drift = 0.0;
  core::Vec3 p_drifted = motion.at(0.5).p;  // estimate starts on the truth (in G)
  core::Pose prev = motion.at(0.5);
  double t_prev = 0.5;
  for (int k = 0;; ++k) {
    const double t = 0.5 + 0.004 + 0.02 * k + 0.0005 * (2.0 * g.uniform() - 1.0);
    if (t > duration - 0.5) break;
    const core::Pose T = motion.at(t);
    const double dt = t - t_prev;
    yaw_drift += yaw_bias * dt + yaw_rw * std::sqrt(dt) * g();
    const core::Mat3 R_drift = Eigen::AngleAxisd(yaw_drift, core::Vec3::UnitZ()).toRotationMatrix();
    const core::Vec3 dp = T.p - prev.p;
    p_drifted += (1.0 + scale_err) * (R_drift * dp) + g.vec3(pos_rw * std::sqrt(dp.norm()));
    const core::Mat3 R_drifted = R_drift * T.R() * core::expSO3(g.vec3(sigma_r));
    const core::Pose T_ItoG_est(R_drifted, p_drifted + g.vec3(sigma_p));
    out.est.push_back({t0 + t, T_GtoE * T_ItoG_est});
    prev = T;
    t_prev = t;
  }
  return out;
}

}  // namespace esvio::test
