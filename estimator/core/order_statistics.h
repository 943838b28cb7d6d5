#pragma once
// Order statistics of a sample: the one implementation of the medians and quantiles that the
// estimator, the tools and the simulator report.
//
// With the n samples sorted, x_(0) <= x_(1) <= ... <= x_(n-1), and q in [0, 1]:
//
//   median(v)             numpy.median: x_(n/2) for odd n, (x_(n/2-1) + x_(n/2)) / 2 for even n.
//   quantileLinear(v, q)  Hyndman & Fan type 7 (numpy.percentile's default "linear", R's
//                         default): h = q (n - 1), i = floor(h), f = h - i,
//                         x_(i) (1 - f) + x_(i+1) f   (x_(n-1) when i = n - 1).
//                         Used for timing percentiles (p90, p99), where the value between two
//                         samples is as good as either.
//   quantileUpper(v, q)   the upper empirical quantile inf{x : F_n(x) > q} = x_(min(n-1,
//                         floor(q n))): a sample, never an average. quantileUpper(v, 0.5) is the
//                         upper median x_(n/2), the robust scale of the tracker's gates and the
//                         IMU rate check, where a sample value (of a float vector, too) is wanted.
//   quantileNearest(v, q) the sample nearest to type 7's position, halves rounded up:
//                         x_(min(n-1, floor(q (n - 1) + 1/2))) (numpy "nearest" rounds halves to
//                         even instead; both are the same except at exact halves).
//
// Every function takes its vector by value (the selection reorders the copy, O(n) with
// std::nth_element) and returns NaN for an empty sample; callers that report 0 for "no samples"
// say so where they call. Non-finite samples are ordered as std::less orders them (+inf last);
// NaN samples have no order: callers drop them first.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace esvio::core {

inline double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = v.size(), h = n / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (n % 2 == 1) return v[h];
  const double hi = v[h];
  const double lo = *std::max_element(v.begin(), v.begin() + h);  // x_(h-1): the largest below
  return 0.5 * (lo + hi);
}

inline double quantileLinear(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(pos));
  const double f = pos - static_cast<double>(i);
  std::nth_element(v.begin(), v.begin() + i, v.end());
  if (i + 1 >= v.size()) return v[i];
  const double next = *std::min_element(v.begin() + i + 1, v.end());  // x_(i+1)
  return v[i] * (1 - f) + next * f;
}

template <class T>
T quantileUpper(std::vector<T> v, double q) {
  if (v.empty()) return std::numeric_limits<T>::quiet_NaN();
  const std::size_t k =
      std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

inline double quantileNearest(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k =
      std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace esvio::core
