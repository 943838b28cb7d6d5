#pragma once
// SO(3) on Eigen. Conventions, fixed project-wide:
//  * Quaternions are Hamilton (Eigen::Quaterniond), stored (x, y, z, w) on disk as TUM does.
//  * A rotation is named by the frames it maps: R_ItoG takes a vector expressed in the IMU frame I
//    to the global frame G (v_G = R_ItoG * v_I); q_ItoG is the same rotation as a quaternion.
//  * Perturbations are right-multiplicative, as in the paper's eq. (8):
//      R [+] r = R * Exp(r),     R1 [-] R2 = Log(R2^T R1).
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace esvio::core {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// Skew-symmetric matrix [v]x with [v]x * w = v x w.
Mat3 skew(const Vec3& v);
/// Inverse of skew() (takes the antisymmetric part).
Vec3 vee(const Mat3& S);

/// Exponential map so(3) -> SO(3) (Rodrigues), accurate near zero.
Mat3 expSO3(const Vec3& phi);
/// Logarithm SO(3) -> so(3), |result| in [0, pi]; accurate near 0 and near pi.
Vec3 logSO3(const Mat3& R);

/// Right Jacobian Jr(phi): Exp(phi + d) ~= Exp(phi) Exp(Jr(phi) d).
Mat3 rightJacobianSO3(const Vec3& phi);
/// Inverse right Jacobian: Log(Exp(phi) Exp(d)) ~= phi + Jr^{-1}(phi) d.
Mat3 rightJacobianInvSO3(const Vec3& phi);
/// Left Jacobian Jl(phi) = Jr(-phi).
Mat3 leftJacobianSO3(const Vec3& phi);

/// Paper eq. (8): R [+] r = R Exp(r).
Mat3 boxplus(const Mat3& R, const Vec3& r);
/// Paper eq. (8): R1 [-] R2 = Log(R2^T R1).
Vec3 boxminus(const Mat3& R1, const Mat3& R2);

/// Nearest rotation matrix (SVD projection) to an approximately orthonormal M, det = +1.
Mat3 orthonormalize(const Mat3& M);

/// Quaternion for expSO3(phi), normalised, w >= 0 not enforced.
Quat expQuat(const Vec3& phi);

/// Spherical linear interpolation on the geodesic, s in [0, 1]; takes the short arc.
Quat slerp(const Quat& q0, const Quat& q1, double s);

}  // namespace esvio::core
