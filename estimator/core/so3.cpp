#include "estimator/core/so3.h"

#include <Eigen/SVD>
#include <cmath>

namespace esvio::core {

namespace {
constexpr double kSmallAngle = 1e-7;
}

Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Vec3 vee(const Mat3& S) {
  return 0.5 * Vec3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1));
}

Mat3 expSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const Mat3 K = skew(phi);
  if (theta2 < kSmallAngle * kSmallAngle) {
    // Second-order Taylor: I + K + K^2/2 (error O(theta^3)).
    return Mat3::Identity() + K + 0.5 * K * K;
  }
  const double theta = std::sqrt(theta2);
  const double a = std::sin(theta) / theta;
  const double b = (1.0 - std::cos(theta)) / theta2;
  return Mat3::Identity() + a * K + b * K * K;
}

Vec3 logSO3(const Mat3& R) {
  // Via the quaternion: robust over the whole range, including angles near pi, where the
  // trace formula loses all precision.
  Quat q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  const Vec3 v = q.vec();
  const double s = v.norm();
  if (s < kSmallAngle) {
    // theta ~= 2 s, and v/s * theta ~= 2 v / w (first order)
    return 2.0 * v / q.w();
  }
  const double theta = 2.0 * std::atan2(s, q.w());
  return v * (theta / s);
}

Mat3 rightJacobianSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const Mat3 K = skew(phi);
  if (theta2 < 1e-10) {
    return Mat3::Identity() - 0.5 * K + K * K / 6.0;
  }
  const double theta = std::sqrt(theta2);
  return Mat3::Identity() - (1.0 - std::cos(theta)) / theta2 * K +
         (theta - std::sin(theta)) / (theta2 * theta) * K * K;
}

Mat3 rightJacobianInvSO3(const Vec3& phi) {
  const double theta2 = phi.squaredNorm();
  const Mat3 K = skew(phi);
  if (theta2 < 1e-10) {
    return Mat3::Identity() + 0.5 * K + K * K / 12.0;
  }
  const double theta = std::sqrt(theta2);
  const double c = 1.0 / theta2 - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  return Mat3::Identity() + 0.5 * K + c * K * K;
}

Mat3 leftJacobianSO3(const Vec3& phi) { return rightJacobianSO3(-phi); }

Mat3 boxplus(const Mat3& R, const Vec3& r) { return R * expSO3(r); }

Vec3 boxminus(const Mat3& R1, const Mat3& R2) { return logSO3(R2.transpose() * R1); }

Mat3 orthonormalize(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Quat expQuat(const Vec3& phi) {
  const double theta = phi.norm();
  Quat q;
  if (theta < kSmallAngle) {
    q = Quat(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
  } else {
    const Vec3 axis = phi / theta;
    const double s = std::sin(0.5 * theta);
    q = Quat(std::cos(0.5 * theta), s * axis.x(), s * axis.y(), s * axis.z());
  }
  return q.normalized();
}

Quat slerp(const Quat& q0, const Quat& q1, double s) {
  Quat a = q0.normalized();
  Quat b = q1.normalized();
  if (a.dot(b) < 0.0) b.coeffs() *= -1.0;
  // q(s) = a * Exp(s * Log(a^-1 b)): exact geodesic, stable for nearby rotations.
  const Vec3 d = logSO3((a.conjugate() * b).toRotationMatrix());
  return (a * expQuat(s * d)).normalized();
}

}  // namespace esvio::core
