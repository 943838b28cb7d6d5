#include "estimator/eval/association.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace esvio::eval {

std::string AssociationOptions::validate() const {
  if (!std::isfinite(max_diff) || max_diff < 0.0) return "max_diff: must be finite and >= 0";
  if (!std::isfinite(offset)) return "offset: must be finite";
  return "";
}

namespace {

// numpy argmin of |shifted - x| (first index of the minimum) over a non-decreasing `shifted`.
// fl(s - x) is monotone in s, so |s - x| falls then rises: the minimum is at the last element
// below x or the first one at/above it; equal differences further left are walked back to.
std::size_t argminSorted(const std::vector<double>& shifted, double x) {
  const auto it = std::lower_bound(shifted.begin(), shifted.end(), x);
  std::size_t j = static_cast<std::size_t>(it - shifted.begin());
  std::size_t best;
  if (j == shifted.size()) {
    best = j - 1;
  } else if (j == 0) {
    best = 0;
  } else {
    const double d_right = std::abs(shifted[j] - x);
    const double d_left = std::abs(shifted[j - 1] - x);
    best = (d_left <= d_right) ? j - 1 : j;  // tie -> lower index, as argmin
  }
  const double d_best = std::abs(shifted[best] - x);
  while (best > 0 && std::abs(shifted[best - 1] - x) == d_best) --best;
  return best;
}

std::size_t argminBrute(const std::vector<double>& shifted, double x) {
  std::size_t best = 0;
  double d_best = std::abs(shifted[0] - x);
  for (std::size_t j = 1; j < shifted.size(); ++j) {
    const double d = std::abs(shifted[j] - x);
    if (d < d_best) {
      d_best = d;
      best = j;
    }
  }
  return best;
}

}  // namespace

Association associateStamps(const std::vector<double>& t_gt, const std::vector<double>& t_est,
                            const AssociationOptions& options) {
  if (const std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("AssociationOptions." + e);
  Association out;
  if (t_gt.empty() || t_est.empty()) return out;

  // evo: snd_longer = len(traj_2) > len(traj_1), traj_1 = reference, traj_2 = estimate.
  const bool est_longer = t_est.size() > t_gt.size();
  out.est_is_short = !est_longer;
  const std::vector<double>& t_short = est_longer ? t_gt : t_est;
  const std::vector<double>& t_long = est_longer ? t_est : t_gt;
  const double offset_long = est_longer ? options.offset : -options.offset;

  std::vector<double> shifted(t_long.size());
  for (std::size_t j = 0; j < t_long.size(); ++j) shifted[j] = t_long[j] + offset_long;
  const bool sorted = std::is_sorted(shifted.begin(), shifted.end());

  for (std::size_t i = 0; i < t_short.size(); ++i) {
    const double x = t_short[i];
    const std::size_t j = sorted ? argminSorted(shifted, x) : argminBrute(shifted, x);
    if (std::abs(shifted[j] - x) <= options.max_diff) {
      out.gt_index.push_back(est_longer ? i : j);
      out.est_index.push_back(est_longer ? j : i);
    }
  }
  return out;
}

Association associate(const core::Trajectory& gt, const core::Trajectory& est,
                      const AssociationOptions& options) {
  std::vector<double> t_gt(gt.size()), t_est(est.size());
  for (std::size_t i = 0; i < gt.size(); ++i) t_gt[i] = gt[i].t;
  for (std::size_t i = 0; i < est.size(); ++i) t_est[i] = est[i].t;
  return associateStamps(t_gt, t_est, options);
}

}  // namespace esvio::eval
