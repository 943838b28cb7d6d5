#pragma once
// Relative pose error over segments of travelled distance, as OpenVINS' ov_eval computes it
// (ResultTrajectory::calculate_rpe and compute_comparison_indices_length):
//  * d_k = accumulated ground-truth path length at matched pose k (d_0 = 0).
//  * For every start k and segment length L: the end is the index j >= k minimising
//    |d_j - (d_k + L)|, first index on ties, and only if that difference < tol (strict);
//    otherwise start k has no segment. ov_eval uses tol = 0.5 m for every L; we use
//    tol = min(max_dist_diff = 0.5 m, rel_dist_tol * L) with rel_dist_tol = 0.1 (the relative
//    tolerance evo_rpe uses, and the one ov_eval has commented out), which is ov_eval's rule for
//    every L >= 5 m (its defaults 8..40 m included) and keeps short indoor segments from matching
//    ends up to 0.5 m short — down to zero-length segments at the end when L < 0.5 m.
//  * With T_ItoG poses, est aligned to G: dT_gt = T_gt,k^-1 T_gt,j, dT_est = T_est,k^-1 T_est,j,
//    T_err = dT_gt^-1 dT_est. ov_eval expresses T_err in the world by the rotation of T_est,j,
//    which changes neither norm: translation error = |t(T_err)| (m), rotation error =
//    |Log(R(T_err))| (deg).
// Statistics per segment follow evo's definitions (statistics.h), not ov_eval's (which uses the
// sample std and an off-by-one median for even counts).
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/eval/statistics.h"

namespace esvio::eval {

struct RpeOptions {
  std::vector<double> segments_m = {8.0, 16.0, 24.0, 32.0, 40.0};  ///< ov_eval's defaults
  double max_dist_diff = 0.5;  ///< m, ov_eval's tolerance on the segment length
  double rel_dist_tol = 0.1;   ///< tolerance also at most this fraction of the segment length

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct RpeSegment {
  double length_m = 0.0;
  std::vector<std::size_t> start_index, end_index;  ///< into the matched pose lists
  std::vector<double> trans_err_m, rot_err_deg;
  ErrorStats trans;  ///< metres
  ErrorStats rot;    ///< degrees
};

/// Accumulated path length of the positions, d_0 = 0.
std::vector<double> accumulatedDistances(const std::vector<core::Pose>& poses);

/// End index per start index for one segment length (-1: none), ov_eval's rule with the given
/// tolerance on |d_j - (d_k + L)|.
std::vector<long> segmentEndIndices(const std::vector<double>& distances, double length_m,
                                    double tolerance_m);

/// The tolerance computeRpe uses for segment length L: min(max_dist_diff, rel_dist_tol * L).
double segmentTolerance(const RpeOptions& options, double length_m);

std::vector<RpeSegment> computeRpe(const std::vector<core::Pose>& gt,
                                   const std::vector<core::Pose>& est_aligned,
                                   const RpeOptions& options = {});

/// Segment lengths for a trajectory of path length L when the user gives none: ov_eval's
/// {8, 16, 24, 32, 40} m when L >= 80 m, else {1, 2, 3, 4, 5} * b with b the largest of
/// {1, 2, 5} x 10^k not above L / 10 (so the longest segment is at most half the path), e.g.
/// a 12 m indoor sequence -> {1, 2, 3, 4, 5} m.
std::vector<double> defaultSegments(double path_length_m);

}  // namespace esvio::eval
