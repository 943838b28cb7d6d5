#pragma once
// Whole evaluation of one estimate against ground truth: associate stamps (evo), align (Umeyama /
// posyaw), ATE (evo_ape) and RPE (ov_eval). With the defaults the ATE numbers are those of
//   evo_ape tum GT EST -a                 (align = kSe3)
//   evo_ape tum GT EST -a --correct_scale (align = kSim3)
// translation part (rmse/mean/median/std/min/max), and with `-r angle_deg` the rotation ATE.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/eval/alignment.h"
#include "estimator/eval/association.h"
#include "estimator/eval/ate.h"
#include "estimator/eval/rpe.h"

namespace esvio::eval {

/// Inputs that cannot be evaluated: no overlap in time, too few matches, degenerate geometry.
class EvalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct EvalOptions {
  AssociationOptions association;
  AlignMethod align = AlignMethod::kSe3;
  RpeOptions rpe;
  /// When true, rpe.segments_m is replaced by defaultSegments(ground-truth path length).
  bool auto_segments = false;
  std::size_t min_matches = 3;  ///< fewer matched poses is an EvalError

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct EvalResult {
  std::size_t n_gt = 0, n_est = 0;  ///< input sizes
  Association association;
  std::vector<double> t_gt, t_est;      ///< stamps of the matched pairs (est without offset)
  std::vector<core::Pose> gt;           ///< matched ground-truth poses, T_ItoG
  std::vector<core::Pose> est;          ///< matched estimated poses as given, T_ItoE
  std::vector<core::Pose> est_aligned;  ///< alignment.apply(est[i]), T_ItoG
  AlignMethod align_method = AlignMethod::kSe3;
  Alignment alignment;
  double gt_path_length_m = 0.0;  ///< over the matched ground-truth poses
  AteResult ate;
  std::vector<RpeSegment> rpe;
};

EvalResult evaluate(const core::Trajectory& gt, const core::Trajectory& est,
                    const EvalOptions& options = {});

}  // namespace esvio::eval
