#include "estimator/eval/rpe.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "estimator/eval/ate.h"

namespace esvio::eval {

std::string RpeOptions::validate() const {
  for (std::size_t i = 0; i < segments_m.size(); ++i)
    if (!std::isfinite(segments_m[i]) || segments_m[i] <= 0.0)
      return "segments_m[" + std::to_string(i) + "]: must be finite and > 0";
  if (!std::isfinite(max_dist_diff) || max_dist_diff <= 0.0)
    return "max_dist_diff: must be finite and > 0";
  if (std::isnan(rel_dist_tol) || rel_dist_tol <= 0.0) return "rel_dist_tol: must be > 0";
  return "";
}

double segmentTolerance(const RpeOptions& options, double length_m) {
  return std::min(options.max_dist_diff, options.rel_dist_tol * length_m);
}

std::vector<double> accumulatedDistances(const std::vector<core::Pose>& poses) {
  std::vector<double> d(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i)
    d[i] = d[i - 1] + (poses[i].p - poses[i - 1].p).norm();
  return d;
}

std::vector<long> segmentEndIndices(const std::vector<double>& distances, double length_m,
                                    double tolerance_m) {
  // ov_eval scans every i >= k and keeps the first strict improvement below the tolerance. d is
  // non-decreasing, so fl(d_i - target) is too and |d_i - target| falls then rises: the first
  // minimiser is the last element below the target or the first at/above it, walked back over
  // equal values (stationary stretches).
  std::vector<long> ends(distances.size(), -1);
  for (std::size_t k = 0; k < distances.size(); ++k) {
    const double target = distances[k] + length_m;
    const auto first = distances.begin() + static_cast<long>(k);
    const auto it = std::lower_bound(first, distances.end(), target);
    std::size_t j = static_cast<std::size_t>(it - distances.begin());
    std::size_t best;
    if (j == distances.size()) {
      best = j - 1;
    } else if (j == k) {
      best = k;
    } else {
      best = (std::abs(distances[j - 1] - target) <= std::abs(distances[j] - target)) ? j - 1 : j;
    }
    const double err = std::abs(distances[best] - target);
    while (best > k && std::abs(distances[best - 1] - target) == err) --best;
    if (err < tolerance_m) ends[k] = static_cast<long>(best);
  }
  return ends;
}

std::vector<RpeSegment> computeRpe(const std::vector<core::Pose>& gt,
                                   const std::vector<core::Pose>& est_aligned,
                                   const RpeOptions& options) {
  if (const std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("RpeOptions." + e);
  if (gt.size() != est_aligned.size())
    throw std::invalid_argument("computeRpe: trajectories differ in size");
  const std::vector<double> d = accumulatedDistances(gt);
  std::vector<RpeSegment> out;
  for (double L : options.segments_m) {
    RpeSegment seg;
    seg.length_m = L;
    const std::vector<long> ends = segmentEndIndices(d, L, segmentTolerance(options, L));
    for (std::size_t k = 0; k < ends.size(); ++k) {
      if (ends[k] < 0) continue;
      const std::size_t j = static_cast<std::size_t>(ends[k]);
      const core::Pose dT_gt = gt[k].inverse() * gt[j];
      const core::Pose dT_est = est_aligned[k].inverse() * est_aligned[j];
      const core::Pose T_err = dT_gt.inverse() * dT_est;
      seg.start_index.push_back(k);
      seg.end_index.push_back(j);
      seg.trans_err_m.push_back(T_err.p.norm());
      seg.rot_err_deg.push_back(rotationAngleDeg(T_err.R()));
    }
    seg.trans = computeStats(seg.trans_err_m);
    seg.rot = computeStats(seg.rot_err_deg);
    out.push_back(std::move(seg));
  }
  return out;
}

std::vector<double> defaultSegments(double path_length_m) {
  if (path_length_m >= 80.0) return {8.0, 16.0, 24.0, 32.0, 40.0};
  const double target = path_length_m / 10.0;
  double base = 0.0;
  if (target > 0.0 && std::isfinite(target)) {
    const double decade = std::pow(10.0, std::floor(std::log10(target)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
      if (m * decade <= target * (1.0 + 1e-12)) base = m * decade;
  }
  if (base <= 0.0) base = 1.0;
  return {base, 2 * base, 3 * base, 4 * base, 5 * base};
}

}  // namespace esvio::eval
