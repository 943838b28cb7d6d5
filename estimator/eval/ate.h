#pragma once
// Absolute trajectory error of matched, aligned poses, as evo_ape computes it:
//  * translation (evo PoseRelation.translation_part): e_i = |p_est_aligned,i - p_gt,i| in metres;
//  * rotation (evo PoseRelation.rotation_angle_deg): e_i = |Log(R_est_aligned,i^T R_gt,i)| in
//    degrees (evo's ape_base: E_i = inv(P_est) * P_gt, angle of its rotation).
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/eval/statistics.h"

namespace esvio::eval {

struct AteResult {
  std::vector<double> trans_err_m;   ///< per matched pose
  std::vector<double> rot_err_deg;   ///< per matched pose
  ErrorStats trans;                  ///< metres
  ErrorStats rot;                    ///< degrees
};

/// gt[i] and est_aligned[i] are the i-th matched pair (same size; throws std::invalid_argument
/// otherwise).
AteResult computeAte(const std::vector<core::Pose>& gt, const std::vector<core::Pose>& est_aligned);

/// Rotation angle of R in degrees, |Log(R)|, in [0, 180].
double rotationAngleDeg(const core::Mat3& R);

}  // namespace esvio::eval
