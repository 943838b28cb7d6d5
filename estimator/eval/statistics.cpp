#include "estimator/eval/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimator/core/order_statistics.h"

namespace esvio::eval {

ErrorStats computeStats(const std::vector<double>& errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.rmse = s.mean = s.median = s.std = s.min = s.max = s.sse = nan;
    return s;
  }
  const double n = static_cast<double>(errors.size());
  double sum = 0.0;
  double sum_sq = 0.0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.mean = sum / n;
  s.sse = sum_sq;
  s.rmse = std::sqrt(sum_sq / n);
  // Two-pass variance (numpy computes the mean first, then the mean squared deviation).
  double dev_sq = 0.0;
  for (double e : errors) dev_sq += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(dev_sq / n);

  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  s.median = core::median(std::move(sorted));
  return s;
}

}  // namespace esvio::eval
