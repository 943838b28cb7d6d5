#include "estimator/frontend/gyro_integrator.h"

#include <algorithm>
#include <cmath>

#include "estimator/core/imu_interpolation.h"

namespace esvio::frontend {

bool GyroIntegrator::add(double t, const core::Vec3& w) {
  if (!std::isfinite(t) || !w.allFinite()) return false;
  if (!s_.empty() && !(t > s_.back().t)) return false;
  core::ImuSample m;
  m.t = t;
  m.w = w;
  s_.push_back(m);
  return true;
}

core::Vec3 GyroIntegrator::rateAt(size_t k, double t) const {
  return core::interpolateImu(s_[k], s_[k + 1], t).w;
}

bool GyroIntegrator::rotation(double t0, double t1, core::Mat3* R_I1toI0) const {
  if (!(t1 >= t0) || s_.size() < 2 || t0 < s_.front().t || t1 > s_.back().t) return false;
  if (t1 > t0 && core::largestImuGap(s_, t0, t1) > max_gap) return false;
  // First sample interval [s_k, s_k+1] that contains t0.
  auto it = std::upper_bound(s_.begin(), s_.end(), t0,
                             [](double t, const core::ImuSample& m) { return t < m.t; });
  size_t k = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - s_.begin()) - 1));
  core::Mat3 R = core::Mat3::Identity();
  double t = t0;
  while (t < t1) {
    if (k + 1 >= s_.size()) return false;
    const double te = std::min(t1, s_[k + 1].t);
    if (te > t) {
      const core::Vec3 w =
          rateAt(k, 0.5 * (t + te)) - bg_;  // midpoint of a linear rate: exact mean
      R = R * core::expSO3(w * (te - t));
    }
    t = te;
    ++k;
  }
  *R_I1toI0 = R;
  return true;
}

void GyroIntegrator::discardBefore(double t) {
  while (s_.size() >= 2 && s_[1].t <= t) s_.pop_front();
}

}  // namespace esvio::frontend
