#pragma once
// Rigid transforms SE(3). A Pose named T_AtoB maps points from frame A into frame B:
//   x_B = T_AtoB * x_A = R_AtoB x_A + p_AinB.
// So the TUM ground truth line "t p q" of the IMU in the world is T_ItoG: p = p_IinG, q = q_ItoG.
#include <vector>

#include "estimator/core/so3.h"

namespace esvio::core {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat4 = Eigen::Matrix4d;

struct Pose {
  Quat q = Quat::Identity();  ///< rotation (Hamilton, unit)
  Vec3 p = Vec3::Zero();      ///< translation

  Pose() = default;
  Pose(const Quat& q_, const Vec3& p_) : q(q_.normalized()), p(p_) {}
  Pose(const Mat3& R, const Vec3& p_) : q(Quat(R).normalized()), p(p_) {}
  static Pose fromMatrix(const Mat4& T);

  Mat3 R() const { return q.toRotationMatrix(); }
  Mat4 matrix() const;
  Pose inverse() const;
  Pose operator*(const Pose& o) const;
  Vec3 operator*(const Vec3& x) const { return q * x + p; }
};

/// SE(3) exponential of xi = [rho; phi] (translation part first), T = [Exp(phi), V rho].
Pose expSE3(const Vec6& xi);
/// SE(3) logarithm, inverse of expSE3.
Vec6 logSE3(const Pose& T);

/// Geodesic interpolation in SE(3) between T0 (s = 0) and T1 (s = 1): rotation by slerp,
/// translation linearly (the convention of TUM/evo tools for pose interpolation).
Pose interpolate(const Pose& T0, const Pose& T1, double s);

struct StampedPose {
  double t = 0.0;  ///< seconds
  Pose T;          ///< for trajectories of the body: T_ItoG
};

using Trajectory = std::vector<StampedPose>;

/// Pose at time t by interpolation between the bracketing samples of a time-sorted trajectory.
/// Returns false when t is outside [front.t, back.t] or the trajectory is empty.
bool interpolateAt(const Trajectory& traj, double t, Pose* out);

}  // namespace esvio::core
