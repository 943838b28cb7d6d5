#pragma once
// Timestamp association of a ground-truth and an estimated trajectory, exactly as evo does it
// (evo.core.sync.associate_trajectories with SyncMethod.nearest_time, which evo_ape / evo_rpe call
// as associate_trajectories(traj_ref, traj_est, max_diff=t_max_diff, offset_2=t_offset)):
//  * The trajectory with FEWER poses is the "short" one; on equal counts the estimate (evo's second
//    trajectory) is the short one (evo tests `len(traj_2) > len(traj_1)` strictly).
//  * The offset is added to the estimate's stamps: when the estimate is the longer trajectory its
//    stamps get `+offset`, otherwise the ground-truth stamps get `-offset` (evo's `offset_2 if
//    snd_longer else -offset_2`), evaluated in that order in double precision.
//  * For every pose i of the short trajectory, in order: j = argmin_j |t_long[j] (+/-offset) -
//    t_short[i]|, the FIRST index on ties (numpy argmin); the pair (i, j) is kept iff that
//    difference <= max_diff (inclusive).
//  * Nothing enforces injectivity: one pose of the long trajectory can be matched by several poses
//    of the short one (each then appears once per match, as in evo's reduce_to_ids).
//  * No match at all is an error (evo raises SyncException).
#include <cstddef>
#include <string>
#include <vector>

#include "estimator/core/pose.h"

namespace esvio::eval {

struct AssociationOptions {
  double max_diff = 0.01;  ///< s, evo's --t_max_diff default
  double offset = 0.0;     ///< s, added to the estimate's stamps (evo's --t_offset)

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// Matched index pairs, in the order of the short trajectory.
struct Association {
  std::vector<std::size_t> gt_index;
  std::vector<std::size_t> est_index;
  bool est_is_short = false;  ///< which trajectory was iterated (the one with fewer poses)
  std::size_t size() const { return gt_index.size(); }
};

/// Associates stamps (seconds). Stamps need not be sorted (a sorted long side takes the
/// O(log n) path, anything else the brute-force scan; both give evo's answer). Returns an empty
/// association when nothing matches (evaluate() turns that into an error).
Association associateStamps(const std::vector<double>& t_gt, const std::vector<double>& t_est,
                            const AssociationOptions& options = {});

Association associate(const core::Trajectory& gt, const core::Trajectory& est,
                      const AssociationOptions& options = {});

}  // namespace esvio::eval
