#include "estimator/core/pose.h"

#include <algorithm>
#include <cmath>

namespace esvio::core {

Pose Pose::fromMatrix(const Mat4& T) {
  return Pose(Mat3(T.block<3, 3>(0, 0)), Vec3(T.block<3, 1>(0, 3)));
}

Mat4 Pose::matrix() const {
  Mat4 T = Mat4::Identity();
  T.block<3, 3>(0, 0) = R();
  T.block<3, 1>(0, 3) = p;
  return T;
}

Pose Pose::inverse() const {
  const Quat qi = q.conjugate();
  return Pose(qi, -(qi * p));
}

Pose Pose::operator*(const Pose& o) const { return Pose(q * o.q, q * o.p + p); }

namespace {
// V(phi) = Jl(phi): the matrix that maps rho to the translation of Exp_SE3.
Mat3 leftJ(const Vec3& phi) { return leftJacobianSO3(phi); }
}  // namespace

Pose expSE3(const Vec6& xi) {
  const Vec3 rho = xi.head<3>();
  const Vec3 phi = xi.tail<3>();
  return Pose(expQuat(phi), leftJ(phi) * rho);
}

Vec6 logSE3(const Pose& T) {
  const Vec3 phi = logSO3(T.R());
  Vec6 xi;
  xi.head<3>() = leftJ(phi).inverse() * T.p;
  xi.tail<3>() = phi;
  return xi;
}

Pose interpolate(const Pose& T0, const Pose& T1, double s) {
  return Pose(slerp(T0.q, T1.q, s), (1.0 - s) * T0.p + s * T1.p);
}

bool interpolateAt(const Trajectory& traj, double t, Pose* out) {
  if (traj.empty() || t < traj.front().t || t > traj.back().t) return false;
  auto it = std::lower_bound(traj.begin(), traj.end(), t,
                             [](const StampedPose& a, double tt) { return a.t < tt; });
  if (it == traj.begin()) {
    *out = it->T;
    return true;
  }
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  const double dt = b.t - a.t;
  const double s = dt > 0.0 ? (t - a.t) / dt : 0.0;
  *out = interpolate(a.T, b.T, s);
  return true;
}

}  // namespace esvio::core
