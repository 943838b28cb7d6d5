#include "estimator/eval/ate.h"

#include <stdexcept>

namespace esvio::eval {

double rotationAngleDeg(const core::Mat3& R) {
  return core::logSO3(R).norm() * (180.0 / M_PI);
}

AteResult computeAte(const std::vector<core::Pose>& gt,
                     const std::vector<core::Pose>& est_aligned) {
  if (gt.size() != est_aligned.size())
    throw std::invalid_argument("computeAte: trajectories differ in size");
  AteResult r;
  r.trans_err_m.reserve(gt.size());
  r.rot_err_deg.reserve(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    r.trans_err_m.push_back((est_aligned[i].p - gt[i].p).norm());
    r.rot_err_deg.push_back(rotationAngleDeg(est_aligned[i].R().transpose() * gt[i].R()));
  }
  r.trans = computeStats(r.trans_err_m);
  r.rot = computeStats(r.rot_err_deg);
  return r;
}

}  // namespace esvio::eval
