#pragma once
// Test-only helpers for the motion module: a tiny TUM / ESIM-CSV trajectory parser (the io
// library is written concurrently, so the tests do not depend on it) and an RK4 strapdown
// integrator for checking synthetic IMU data against the spline it came from.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "estimator/core/imu.h"
#include "estimator/core/pose.h"

namespace esvio::test {

/// Reads "t x y z qx qy qz qw" (TUM, seconds, whitespace) or "ns,x,y,z,qx,qy,qz,qw" (ESIM CSV,
/// nanoseconds). Skips '#' lines; drops samples whose time does not increase. Empty on failure.
inline core::Trajectory readTrajectorySimple(const std::string& path) {
  core::Trajectory traj;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const bool csv = line.find(',') != std::string::npos;
    if (csv)
      for (char& c : line)
        if (c == ',') c = ' ';
    std::istringstream ss(line);
    double v[8];
    bool ok = true;
    for (double& x : v) ok = ok && static_cast<bool>(ss >> x);
    if (!ok) return {};
    core::StampedPose sp;
    sp.t = csv ? v[0] * 1e-9 : v[0];
    sp.T = core::Pose(core::Quat(v[7], v[4], v[5], v[6]), core::Vec3(v[1], v[2], v[3]));
    if (!traj.empty() && sp.t <= traj.back().t) continue;
    traj.push_back(sp);
  }
  return traj;
}

struct NavState {
  core::Quat q = core::Quat::Identity();  // q_ItoG
  core::Vec3 v = core::Vec3::Zero();      // v_IinG
  core::Vec3 p = core::Vec3::Zero();      // p_IinG
};

/// Classical RK4 on (q, v, p) with q' = 1/2 q (x) [0, w], v' = R(q) a + g, p' = v. One step spans
/// two IMU intervals, [t_k, t_{k+2}], so the mid-point stages use the exact sample k+1 (no input
/// interpolation). Returns the state at samples[2 m] for every m (index m).
inline std::vector<NavState> integrateRk4(const std::vector<core::ImuSample>& s,
                                          const NavState& x0, const core::Vec3& g) {
  struct D {
    Eigen::Vector4d dq;
    core::Vec3 dv, dp;
  };
  auto deriv = [&](const Eigen::Vector4d& qc, const core::Vec3& v, const core::ImuSample& m) {
    const core::Quat q(qc[3], qc[0], qc[1], qc[2]);
    const core::Quat w(0.0, m.w.x(), m.w.y(), m.w.z());
    const core::Quat qd = q * w;
    D d;
    d.dq = 0.5 * qd.coeffs();
    d.dv = q.normalized() * m.a + g;
    d.dp = v;
    return d;
  };
  std::vector<NavState> out;
  out.push_back(x0);
  Eigen::Vector4d q = x0.q.coeffs();
  core::Vec3 v = x0.v, p = x0.p;
  for (std::size_t k = 0; k + 2 < s.size(); k += 2) {
    const double H = s[k + 2].t - s[k].t;
    const D k1 = deriv(q, v, s[k]);
    const D k2 = deriv(q + 0.5 * H * k1.dq, v + 0.5 * H * k1.dv, s[k + 1]);
    const D k3 = deriv(q + 0.5 * H * k2.dq, v + 0.5 * H * k2.dv, s[k + 1]);
    const D k4 = deriv(q + H * k3.dq, v + H * k3.dv, s[k + 2]);
    q += H / 6.0 * (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq);
    p += H / 6.0 * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
    v += H / 6.0 * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
    q.normalize();
    NavState x;
    x.q = core::Quat(q[3], q[0], q[1], q[2]);
    x.v = v;
    x.p = p;
    out.push_back(x);
  }
  return out;
}

}  // namespace esvio::test
