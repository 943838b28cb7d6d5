#include "estimator/core/imu_interpolation.h"

#include <algorithm>
#include <iterator>

namespace esvio::core {

ImuSample interpolateImu(const ImuSample& a, const ImuSample& b, double t) {
  const double u = (t - a.t) / (b.t - a.t);
  ImuSample m;
  m.t = t;
  m.w = (1.0 - u) * a.w + u * b.w;
  m.a = (1.0 - u) * a.a + u * b.a;
  return m;
}

bool imuAt(const std::deque<ImuSample>& buf, double t, double max_hold, ImuSample* out) {
  if (buf.empty()) return false;
  if (t <= buf.front().t) {
    if (buf.front().t - t > max_hold) return false;
    *out = buf.front();
    out->t = t;
    return true;
  }
  if (t >= buf.back().t) {
    if (t - buf.back().t > max_hold) return false;
    *out = buf.back();
    out->t = t;
    return true;
  }
  // First sample at or after t; the one before it is strictly before t.
  const auto hi = std::lower_bound(buf.begin(), buf.end(), t,
                                   [](const ImuSample& s, double v) { return s.t < v; });
  *out = interpolateImu(*std::prev(hi), *hi, t);
  return true;
}

double largestImuGap(const std::deque<ImuSample>& buf, double t0, double t1) {
  if (buf.size() < 2) return 0.0;
  auto it = std::upper_bound(buf.begin(), buf.end(), t0,
                             [](double t, const ImuSample& s) { return t < s.t; });
  if (it != buf.begin()) --it;
  double gap = 0.0;
  for (auto nx = std::next(it); nx != buf.end(); it = nx++) {
    gap = std::max(gap, nx->t - it->t);
    if (nx->t >= t1) break;
  }
  return gap;
}

ImuSpan collectImu(const std::deque<ImuSample>& buf, double t0, double t1, double max_hold,
                   double max_gap, std::vector<ImuSample>* seq) {
  seq->clear();
  if (largestImuGap(buf, t0, t1) > max_gap) return ImuSpan::kGap;
  ImuSample m;
  if (!imuAt(buf, t0, max_hold, &m)) return ImuSpan::kNotCovered;
  seq->push_back(m);
  auto it = std::upper_bound(buf.begin(), buf.end(), t0,
                             [](double t, const ImuSample& s) { return t < s.t; });
  for (; it != buf.end() && it->t < t1; ++it) seq->push_back(*it);
  if (t1 > t0) {
    if (!imuAt(buf, t1, max_hold, &m)) {
      seq->clear();
      return ImuSpan::kNotCovered;
    }
    seq->push_back(m);
  }
  return ImuSpan::kOk;
}

}  // namespace esvio::core
