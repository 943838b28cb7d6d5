#pragma once
// Alignment of an estimated trajectory's world frame E to the ground-truth world frame G from
// matched positions, so that p_G ~= s * R_EtoG * p_E + p_EinG.
//  * kSe3 / kSim3: Umeyama, "Least-squares estimation of transformation parameters between two
//    point patterns", IEEE PAMI 13(4), 1991, eqs. (34)-(43), as evo's umeyama_alignment uses it
//    (x = estimate, y = ground truth; kSim3 is evo_ape --correct_scale); core/umeyama.h.
//  * kPosYaw: translation + rotation about gravity (z) only, scale 1: for VIO, whose roll and
//    pitch are observable, as OpenVINS' ov_eval "posyaw" (Zhang & Scaramuzza, IROS 2018, eq.
//    17-18).
//  * kNone: identity.
#include <string>
#include <vector>

#include "estimator/core/pose.h"

namespace esvio::eval {

enum class AlignMethod { kNone, kSe3, kSim3, kPosYaw };

/// "none" | "se3" | "sim3" | "posyaw"; throws std::invalid_argument otherwise.
AlignMethod parseAlignMethod(const std::string& name);
std::string toString(AlignMethod method);

/// The similarity T_EtoG: x_G = scale * R_EtoG * x_E + p_EinG.
struct Alignment {
  core::Mat3 R_EtoG = core::Mat3::Identity();
  core::Vec3 p_EinG = core::Vec3::Zero();
  double scale = 1.0;

  core::Vec3 apply(const core::Vec3& p_E) const { return scale * (R_EtoG * p_E) + p_EinG; }
  /// Pose of a body in G from its pose in E: rotation R_EtoG * R, position apply(p). This is what
  /// evo's traj.scale(s); traj.transform(se3(R, t)) does to every pose.
  core::Pose apply(const core::Pose& T_ItoE) const;
};

/// Umeyama's least-squares similarity (with_scale) or rigid transform from p_E to p_G (same size,
/// >= 1 point). Throws std::invalid_argument on different sizes / empty input and
/// std::runtime_error("degenerate ...") when fewer than 2 singular values of the cross-covariance
/// exceed machine epsilon (evo's rank test: e.g. all points on one line), or when with_scale and
/// the estimate has zero spread.
Alignment alignUmeyama(const std::vector<core::Vec3>& p_E, const std::vector<core::Vec3>& p_G,
                       bool with_scale);

/// Best rotation about z + translation (scale 1), closed form: with H = sum (p_E - mean_E)
/// (p_G - mean_G)^T, yaw = atan2(H01 - H10, H00 + H11) maximises tr(Rz(yaw) H).
Alignment alignPosYaw(const std::vector<core::Vec3>& p_E, const std::vector<core::Vec3>& p_G);

Alignment align(AlignMethod method, const std::vector<core::Vec3>& p_E,
                const std::vector<core::Vec3>& p_G);

}  // namespace esvio::eval
