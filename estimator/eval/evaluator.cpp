#include "estimator/eval/evaluator.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace esvio::eval {

std::string EvalOptions::validate() const {
  if (const std::string e = association.validate(); !e.empty()) return "association." + e;
  if (const std::string e = rpe.validate(); !e.empty()) return "rpe." + e;
  if (min_matches < 3) return "min_matches: must be >= 3 (alignment needs 3 points)";
  return "";
}

namespace {

void checkFinite(const core::Trajectory& traj, const char* name) {
  for (std::size_t i = 0; i < traj.size(); ++i) {
    const auto& s = traj[i];
    if (!std::isfinite(s.t) || !s.T.p.allFinite() || !s.T.q.coeffs().allFinite()) {
      std::ostringstream os;
      os << name << " pose " << i << " is not finite";
      throw EvalError(os.str());
    }
  }
}

}  // namespace

EvalResult evaluate(const core::Trajectory& gt, const core::Trajectory& est,
                    const EvalOptions& options) {
  if (const std::string e = options.validate(); !e.empty())
    throw std::invalid_argument("EvalOptions." + e);
  if (gt.empty()) throw EvalError("ground truth is empty");
  if (est.empty()) throw EvalError("estimate is empty");
  checkFinite(gt, "ground truth");
  checkFinite(est, "estimate");

  EvalResult r;
  r.n_gt = gt.size();
  r.n_est = est.size();
  r.association = associate(gt, est, options.association);
  const std::size_t n = r.association.size();
  if (n < options.min_matches) {
    std::ostringstream os;
    os.precision(12);
    os << (n == 0 ? "no matching timestamps" : "only " + std::to_string(n) + " matching timestamps")
       << " (need " << options.min_matches << ") between ground truth [" << gt.front().t << ", "
       << gt.back().t << "] s and estimate [" << est.front().t << ", " << est.back().t
       << "] s with max_diff " << options.association.max_diff << " s and offset "
       << options.association.offset << " s";
    throw EvalError(os.str());
  }

  std::vector<core::Vec3> p_E, p_G;
  p_E.reserve(n);
  p_G.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& g = gt[r.association.gt_index[k]];
    const auto& e = est[r.association.est_index[k]];
    r.t_gt.push_back(g.t);
    r.t_est.push_back(e.t);
    r.gt.push_back(g.T);
    r.est.push_back(e.T);
    p_G.push_back(g.T.p);
    p_E.push_back(e.T.p);
  }

  r.align_method = options.align;
  try {
    r.alignment = align(options.align, p_E, p_G);
  } catch (const std::runtime_error& e) {
    throw EvalError(std::string("alignment ") + toString(options.align) + ": " + e.what());
  }
  r.est_aligned.reserve(n);
  for (const auto& T : r.est) r.est_aligned.push_back(r.alignment.apply(T));

  const std::vector<double> d = accumulatedDistances(r.gt);
  r.gt_path_length_m = d.back();
  r.ate = computeAte(r.gt, r.est_aligned);
  RpeOptions rpe = options.rpe;
  if (options.auto_segments) rpe.segments_m = defaultSegments(r.gt_path_length_m);
  r.rpe = computeRpe(r.gt, r.est_aligned, rpe);
  return r;
}

}  // namespace esvio::eval
